"""The paper's heat-tracing line (Sec. 2, Tab. 1) and the vacuum permeability.

Numbers only: every model module takes these as defaults. Where each comes
from, and what the paper leaves open about them, is in docs/paper.md.
"""

from scipy.constants import mu_0

#: Vacuum permeability [H/m] (CODATA, scipy.constants).
MU0_H_PER_M = mu_0

#: Relative permeability of the 20# steel pipe [-].
PIPE_RELATIVE_PERMEABILITY = 760.0
#: Conductivity of the 20# steel pipe [S/m].
PIPE_CONDUCTIVITY_S_PER_M = 6.29e6
#: Pipe bore radius [m] (outer 62 mm, wall 4.5 mm).
PIPE_INNER_RADIUS_M = 0.0265
#: Pipe outer radius [m].
PIPE_OUTER_RADIUS_M = 0.031
#: Copper-alloy heating cable conductor radius [m] (diameter 6.2 mm).
CABLE_RADIUS_M = 0.0031
#: Cable conductivity [S/m].
CABLE_CONDUCTIVITY_S_PER_M = 58e6
#: Cable relative permeability [-].
CABLE_RELATIVE_PERMEABILITY = 1.0
#: Polyurethane foam insulation thickness [m] (end of the Fig. 2 path).
INSULATION_THICKNESS_M = 0.020
#: Heated length [m].
LINE_LENGTH_M = 1000.0
#: Current of the paper's FEM case [A rms].
PAPER_CURRENT_A = 100.0
#: Frequency of the paper's FEM case [Hz].
PAPER_FREQUENCY_HZ = 200.0
#: Supply current of the ``physical`` preset [A rms]; see :class:`PhysicalPreset`.
PHYSICAL_PRESET_CURRENT_A = 100.0

__all__ = ['MU0_H_PER_M', 'PIPE_RELATIVE_PERMEABILITY', 'PIPE_CONDUCTIVITY_S_PER_M',
           'PIPE_INNER_RADIUS_M', 'PIPE_OUTER_RADIUS_M', 'CABLE_RADIUS_M',
           'CABLE_CONDUCTIVITY_S_PER_M', 'CABLE_RELATIVE_PERMEABILITY', 'INSULATION_THICKNESS_M',
           'LINE_LENGTH_M', 'PAPER_CURRENT_A', 'PAPER_FREQUENCY_HZ', 'PHYSICAL_PRESET_CURRENT_A']
