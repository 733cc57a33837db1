"""Parameters of ``exciter`` (the commissioning experiment), declared once.

Pure (no rclpy): the node declares from :data:`EXCITER`.
"""

from skintrace_infra.params import NodeSchema, ParamSpec
from skintrace_plant.plant_params import F_MAX_HZ, SAMPLE_PERIOD_S

from .experiment import EXPERIMENTS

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
           "controller's and commander's place.")
