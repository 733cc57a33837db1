"""Skin-effect electromagnetics of the built-in heat-tracing line: one import for all of it.

This module holds no code of its own; it gathers the public names of the
modules that each do one job, so that ``from skintrace_plant import
electromagnetics as em`` keeps working:

- :mod:`.line_data`: the paper's line (Tab. 1) and mu0;
- :mod:`.paper_equations`: the paper's Eqs. 3, 5, 9-10, 13-14 and 16 as
  printed, with the readings chosen (``bessel_argument='paper' | 'exact'``);
- :mod:`.conductors`: textbook round-conductor and tube physics;
- :mod:`.circuit`: the Fig. 3 equivalent circuit (:class:`HeatTracingCircuit`);
- :mod:`.physical_power`: ``P = I^2 R_ac(f)`` (:class:`PhysicalPower`);
- :mod:`.physical_preset`: the ``physical`` plant preset;
- :mod:`.em_summary`: :func:`power_comparison` and :func:`em_summary`.

The paper's numbers, the readings chosen and the contradictions found are
written down in docs/paper.md.
"""

from .circuit import PIPE_MODELS, HeatTracingCircuit, OperatingPoint
from .conductors import (asymptotic_resistance_ratio, dc_resistance_ohm_per_m,
                         external_inductance_h_per_m, solid_conductor_impedance_ohm_per_m,
                         thick_wall_resistance_ohm, tube_impedance_ohm_per_m,
                         wire_ac_resistance_ratio, wire_resistance_ratio)
from .em_summary import em_summary, power_comparison
from .line_data import (CABLE_CONDUCTIVITY_S_PER_M, CABLE_RADIUS_M, CABLE_RELATIVE_PERMEABILITY,
                        INSULATION_THICKNESS_M, LINE_LENGTH_M, MU0_H_PER_M, PAPER_CURRENT_A,
                        PAPER_FREQUENCY_HZ, PHYSICAL_PRESET_CURRENT_A, PIPE_CONDUCTIVITY_S_PER_M,
                        PIPE_INNER_RADIUS_M, PIPE_OUTER_RADIUS_M, PIPE_RELATIVE_PERMEABILITY)
from .paper_equations import (BESSEL_ARGUMENTS, eq5_magnetic_field_a_per_m,
                              eq13_14_impedance_ohm, flux_coefficients, k0_eq16, kelvin_argument,
                              kelvin_functions, skin_depth_m, total_flux_wb)
from .physical_power import PhysicalPower
from .physical_preset import PhysicalPreset

__all__ = [
    'MU0_H_PER_M', 'BESSEL_ARGUMENTS', 'skin_depth_m', 'kelvin_argument', 'kelvin_functions',
    'flux_coefficients', 'eq5_magnetic_field_a_per_m', 'total_flux_wb',
    'eq13_14_impedance_ohm', 'k0_eq16', 'dc_resistance_ohm_per_m',
    'solid_conductor_impedance_ohm_per_m', 'wire_resistance_ratio', 'wire_ac_resistance_ratio',
    'asymptotic_resistance_ratio', 'thick_wall_resistance_ohm', 'tube_impedance_ohm_per_m',
    'external_inductance_h_per_m', 'HeatTracingCircuit', 'OperatingPoint', 'PhysicalPower',
    'PhysicalPreset', 'power_comparison', 'em_summary', 'PHYSICAL_PRESET_CURRENT_A',
    'PIPE_MODELS', 'PIPE_RELATIVE_PERMEABILITY', 'PIPE_CONDUCTIVITY_S_PER_M',
    'PIPE_INNER_RADIUS_M', 'PIPE_OUTER_RADIUS_M', 'CABLE_RADIUS_M', 'CABLE_CONDUCTIVITY_S_PER_M',
    'CABLE_RELATIVE_PERMEABILITY', 'INSULATION_THICKNESS_M', 'LINE_LENGTH_M', 'PAPER_CURRENT_A',
    'PAPER_FREQUENCY_HZ',
]
