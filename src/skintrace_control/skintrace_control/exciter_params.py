"""Parameters of ``exciter`` (the commissioning experiment), declared once.

Pure (no rclpy): the node declares from :data:`EXCITER`.
"""

from skintrace_infra.params import Envelope, NodeSchema, ParamSpec, Rule
from skintrace_plant.plant_params import F_MAX_HZ, SAMPLE_PERIOD_S

from .experiment import EXPERIMENTS

def _limit_above_setpoint(v):
    sp, limit = float(v['setpoint_c']), float(v['max_temperature_c'])
    if not limit > sp:
        return (f'max_temperature_c ({limit:g} C) must lie above setpoint_c ({sp:g} C): the '
                'experiment would abort at its operating temperature')
    return None


#: The exciter's safety envelope (see :class:`skintrace_infra.params.Envelope`).
EXCITER_ENVELOPE = Envelope((
    Rule('limit_above_setpoint', 'setpoint_c < max_temperature_c', _limit_above_setpoint,
         ('setpoint_c', 'max_temperature_c')),
))

EXCITER = NodeSchema('exciter', 'exciter', (
    ParamSpec('experiment', 'str', 'open_loop',
              'Open loop (multi-level signal) or closed loop (conservative PI with a PRBS '
              'dither)', choices=EXPERIMENTS, read_only=True),
    SAMPLE_PERIOD_S,
    F_MAX_HZ.but(description='Converter frequency limit'),
    ParamSpec('setpoint_c', 'float', 80.0, 'Operating temperature the model is wanted for',
              'degC', -20.0, 200.0, read_only=True),
    ParamSpec('max_temperature_c', 'float', 90.0,
              'Limit: a measured temperature at or above it aborts the experiment (0 Hz)',
              'degC', -20.0, 250.0, read_only=True),
    ParamSpec('max_samples', 'int', 150, 'Length of the experiment', 'samples', 30, 100000,
              read_only=True),
    ParamSpec('seed', 'int', 0, 'Seed of the level order and the dither', '', 0, 2**31 - 1,
              read_only=True),
    ParamSpec('status_file', 'str', '', 'Where the status JSON is written at the end',
              read_only=True),
), summary='Commissioning experiment: /pipe/temperature in, /heating/frequency out, in the '
           "controller's and commander's place.", envelope=EXCITER_ENVELOPE)
