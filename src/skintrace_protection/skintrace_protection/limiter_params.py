"""Parameters of ``temperature_limiter`` (pure: the node declares from :data:`TEMPERATURE_LIMITER`).

Every setting of the limiter is read-only: it comes from its configuration file
at start-up and a run-time change is refused, so neither the controller nor an
operator's parameter tool can raise its limit or loosen its checks while it
runs. :func:`config_from_values` builds the :class:`~.limiter.LimiterConfig`
from the values; :func:`load_limiter_config` reads one from a parameter file.
"""

import yaml

from skintrace_field.field_params import connection_specs
from skintrace_infra.params import NodeSchema, ParamSpec

from .limiter import LimiterConfig

IO_MODES = ('topic', 'modbus')

_D = LimiterConfig()

TEMPERATURE_LIMITER = NodeSchema('temperature_limiter', 'temperature_limiter', (
    ParamSpec('limit_c', 'float', _D.limit_c,
              "Trip limit of the limiter's own temperature (above the controller's trip_c)",
              'degC', -50.0, 1000.0, read_only=True),
    ParamSpec('hysteresis_k', 'float', _D.hysteresis_k,
              'A reset needs the temperature below limit_c - hysteresis_k', 'K', 0.1, 500.0,
              read_only=True),
    ParamSpec('valid_min_c', 'float', _D.valid_min_c, 'Lowest plausible reading', 'degC',
              -273.0, 1000.0, read_only=True),
    ParamSpec('valid_max_c', 'float', _D.valid_max_c, 'Highest plausible reading', 'degC',
              -273.0, 2000.0, read_only=True),
    ParamSpec('open_circuit_c', 'float', _D.open_circuit_c,
              'A reading at or above it is an open sensor circuit (the transmitter at full '
              'scale)', 'degC', -273.0, 100000.0, read_only=True),
    ParamSpec('stale_timeout_s', 'float', _D.stale_timeout_s,
              'Wall time without a reading before the limiter trips (sensor_stale)', 's',
              0.01, 3600.0, read_only=True),
    ParamSpec('ground_fault_alarm_ma', 'float', _D.ground_fault_alarm_ma,
              'Earth-leakage alarm level (set at commissioning above the normal leakage)', 'mA',
              0.01, 10000.0, read_only=True),
    ParamSpec('ground_fault_trip_ma', 'float', _D.ground_fault_trip_ma,
              'Earth-leakage trip level (30 mA: the usual equipment protection level)', 'mA',
              0.01, 10000.0, read_only=True),
    ParamSpec('test_leakage_ma', 'float', _D.test_leakage_ma,
              "Leakage the test button injects (above the trip level)", 'mA', 0.01, 10000.0,
              read_only=True),
    ParamSpec('current_off_alarm_a', 'float', _D.current_off_alarm_a,
              'Heater current above which an output that is off raises current_while_off', 'A',
              0.001, 10000.0, read_only=True),
    ParamSpec('min_current_a', 'float', _D.min_current_a,
              'Least current an interval needs for the resistance trend', 'A', 0.001, 10000.0,
              read_only=True),
    ParamSpec('resistance_drift_pct', 'float', _D.resistance_drift_pct,
              'Element resistance drift from its reference that raises resistance_drift', '%',
              0.1, 1000.0, read_only=True),
    ParamSpec('credential_hash', 'str', '',
              "Salted scrypt hash of the reset credential, 'scrypt$N$R$P$SALT$HASH' ('': the "
              'limiter cannot be reset)', read_only=True),
    ParamSpec('reset_lockout_attempts', 'int', _D.reset_lockout_attempts,
              'Wrong reset credentials in a row that lock the reset out', '', 1, 1000,
              read_only=True),
    ParamSpec('reset_lockout_s', 'float', _D.reset_lockout_s,
              'First lockout after reset_lockout_attempts wrong credentials; each further '
              'lockout lasts twice as long, up to reset_lockout_max_s', 's', 0.001, 86400.0,
              read_only=True),
    ParamSpec('reset_lockout_max_s', 'float', _D.reset_lockout_max_s,
              'Longest reset lockout', 's', 0.001, 86400.0, read_only=True),
    ParamSpec('state_file', 'str', '',
              'File that keeps the latch across a restart of the limiter process (a kill '
              "while armed comes back latched with cause 'restart'); '': none", read_only=True),
    ParamSpec('state_period_s', 'float', 1.0,
              'Wall period of the watchdog that checks for a silent sensor and re-sends the '
              'newest beat', 's', 0.01, 60.0, read_only=True),
    ParamSpec('io', 'str', 'topic',
              "Where its inputs come from and its enable goes: 'topic' (limiter/inputs in, "
              "heating/enable out: the simulated plant) or 'modbus' (its own Modbus TCP "
              "connection: the profile's limiter_temperature, earth_leakage, output_current "
              'and status_word read every io_period_s, the heartbeat written to '
              'limiter_enable)', choices=IO_MODES, read_only=True),
) + tuple(connection_specs()) + (
    ParamSpec('io_period_s', 'float', 0.5,
              "io modbus: wall period of its reads and beats, its own sample clock (keep it "
              "well below the profile's limiter_lease_timeout_s)", 's', 0.01, 60.0,
              read_only=True),
    ParamSpec('real_time_factor', 'float', 1.0,
              'io modbus: device seconds per wall second, for the stamps of its samples only '
              '(R x wall time since its first read); its reads keep the wall period',
              '-', 0.01, 10000.0, read_only=True),
), summary="The independent temperature limiter: reads /limiter/inputs, gives the converter "
           'its enable lease on /heating/enable (io modbus: reads its own input over its own '
           'Modbus TCP connection and writes the lease to the drive), reports on '
           '/limiter/state and /diagnostics.')

#: the LimiterConfig fields among the parameters
CONFIG_KEYS = tuple(k for k in LimiterConfig.__dataclass_fields__)


def config_from_values(values):
    """LimiterConfig from parameter values (name -> value); ValueError with the reason."""
    return LimiterConfig(**{k: values[k] for k in CONFIG_KEYS if k in values})


def load_limiter_config(path):
    """LimiterConfig from a ROS 2 parameter file's ``temperature_limiter: ros__parameters:``
    section (a ``/**/temperature_limiter`` key too); ValueError with the reason."""
    try:
        with open(path, encoding='utf-8') as fh:
            doc = yaml.safe_load(fh) or {}
    except OSError as exc:
        raise ValueError(f'cannot read {path}: {exc.strerror}') from None
    for key, sec in doc.items():
        if str(key).split('/')[-1] == 'temperature_limiter' and isinstance(sec, dict):
            values = sec.get('ros__parameters') or {}
            unknown = set(values) - {s.name for s in TEMPERATURE_LIMITER.specs} - {
                'realtime_priority', 'use_sim_time'}
            if unknown:
                raise ValueError(f'{path}: unknown temperature_limiter parameters: '
                                 f'{", ".join(sorted(unknown))}')
            return config_from_values(values)
    raise ValueError(f'{path} has no temperature_limiter: ros__parameters: section')


__all__ = ['TEMPERATURE_LIMITER', 'CONFIG_KEYS', 'config_from_values', 'load_limiter_config']
