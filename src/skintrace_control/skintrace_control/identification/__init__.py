"""Hammerstein identification of the heat-tracing plant (paper Sec. 4.1).

Pure numpy/scipy: :mod:`.excitation` (test signals), :mod:`.criterion` (the
auxiliary-model criterion of Eq. 27, vectorised), :mod:`.pso` (standard PSO),
:mod:`.least_squares` (scipy baseline), :mod:`.identify` (top-level API,
results, model files). It works on arrays; reading them from a bag is
:mod:`skintrace_bringup.bag.samples` (control never imports bringup).
"""

from .criterion import AuxiliaryModelCriterion
from .excitation import multilevel, prbs
from .identify import (DEFAULT_K0, METHODS, SCALES, IdentificationResult, SyntheticData,
                       errors_vs_truth, estimate_k0, identify, identify_synthetic,
                       synthetic_data)
from .pso import (PAPER_PSO, PSO_PRESETS, STANDARD_PSO, PSOResult, PSOSettings, pso_minimise,
                  pso_settings)
from .least_squares import LSQResult, lsq_minimise

__all__ = ['AuxiliaryModelCriterion', 'multilevel', 'prbs', 'DEFAULT_K0', 'METHODS', 'SCALES',
           'IdentificationResult', 'SyntheticData', 'errors_vs_truth', 'estimate_k0', 'identify',
           'identify_synthetic', 'synthetic_data', 'PAPER_PSO', 'PSO_PRESETS', 'STANDARD_PSO',
           'PSOResult', 'PSOSettings', 'pso_minimise', 'pso_settings', 'LSQResult',
           'lsq_minimise']
