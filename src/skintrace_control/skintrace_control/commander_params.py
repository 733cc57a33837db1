"""Parameters of ``frequency_commander``, declared once.

Pure (no rclpy): the node declares from :data:`FREQUENCY_COMMANDER`; the docs
generator and the parameter-file checks read it.
"""

from skintrace_infra.params import NodeSchema, ParamSpec
from skintrace_plant.plant_params import F_MAX_HZ, PRESET, SAMPLE_PERIOD_S

from .commander import INVERSES


def _inactive(values):
    """With its own k0 the commander does not use the preset's model."""
    k0 = values.get('k0_w_per_hz2', 0.0)
    return ('plant_preset',) if isinstance(k0, (int, float)) and k0 > 0 else ()


FREQUENCY_COMMANDER = NodeSchema('frequency_commander', 'frequency_commander', (
    PRESET.but(name='plant_preset', loop_key='design_model',
               description='Nonlinearity P = F(f): plant preset name or identified model YAML '
                           'path (ignored when k0_w_per_hz2 > 0)'),
    ParamSpec('k0_w_per_hz2', 'float', 0.0,
              'Use P = k0 f^2 with this k0 instead of the preset model (0: preset)',
              'W/Hz^2', 0.0, 1e6, read_only=True),
    F_MAX_HZ.but(description='Converter frequency limit'),
    SAMPLE_PERIOD_S,
    ParamSpec('inverse', 'str', 'model',
              "Inverse used: 'model' (exact F^-1; 1.2217 sqrt(P) for k0 = 0.67) or "
              "'paper_printed' (the paper's 1.49 sqrt(P))", choices=INVERSES, read_only=True),
    ParamSpec('slew_rate_hz_per_s', 'float', 0.0,
              'Largest frequency change (soft start); 0: no limit', 'Hz/s', 0.0, 1e6),
    ParamSpec('watchdog_periods', 'float', 1.5,
              'Sample periods without a power request before f = 0 (a timer restarted by '
              'every request)', 'periods', 1.0, 1000.0),
), summary='Power request to supply frequency: /heating/power in, /heating/frequency out.',
   inactive=_inactive)
