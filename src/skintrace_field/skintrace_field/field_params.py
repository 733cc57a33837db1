"""Parameters of ``converter_bridge`` and ``temperature_bridge`` (pure: no rclpy).

The loop-wide values (sample period, frequency limit) carry the same loop keys as
the plant's, the controller's and the commander's, so a field circuit whose nodes
disagree is refused before it starts; ``real_time_factor`` is loop-wide between
the two bridges (one value of R for the circuit, see docs/field.md).
"""

from skintrace_infra.params import NodeSchema, ParamSpec

from .voting import VOTING

SAMPLE_PERIOD_S = ParamSpec('sample_period_s', 'float', 10.0, 'Sample period h', 's', 0.001,
                            3600.0, read_only=True, loop_key='sample_period_s')
REAL_TIME_FACTOR = ParamSpec(
    'real_time_factor', 'float', 1.0,
    'Sim seconds per wall second of the circuit: 1 on a real pipe (wall time); another '
    'value only against the simulated device, which runs its model at the same factor',
    '-', 0.01, 10000.0, read_only=True, loop_key='real_time_factor')


def _link_specs(default_profile='generic'):
    return (
        ParamSpec('profile', 'str', default_profile,
                  'Register profile: a shipped name (generic, abb_drives) or a YAML file',
                  read_only=True),
        ParamSpec('host', 'str', '127.0.0.1', 'Modbus TCP server of the device (IP or name)',
                  read_only=True),
        ParamSpec('port', 'int', 502, 'Its TCP port', '', 1, 65535, read_only=True),
        ParamSpec('unit_id', 'int', -1, "Modbus unit id (-1: the profile's)", '', -1, 255,
                  read_only=True),
        ParamSpec('timeout_s', 'float', 0.25,
                  'Wall time to wait for an answer; a later answer is discarded with the '
                  'connection', 's', 0.005, 30.0, read_only=True),
        ParamSpec('backoff_min_s', 'float', 0.1, 'First wait before a reconnect (doubles after '
                  'each failed attempt)', 's', 0.01, 60.0, read_only=True),
        ParamSpec('backoff_max_s', 'float', 2.0, 'Longest wait between reconnect attempts', 's',
                  0.01, 600.0, read_only=True),
        SAMPLE_PERIOD_S,
        REAL_TIME_FACTOR,
    )


def connection_specs():
    """The parameters of one Modbus TCP connection (profile, host, port, unit id, answer
    timeout, reconnect backoff): the bridges' and the independent limiter's own."""
    return _link_specs()[:7]


CONVERTER_BRIDGE = NodeSchema('converter_bridge', 'converter_bridge', _link_specs() + (
    ParamSpec('f_max_hz', 'float', 300.0,
              'Frequency limit of the circuit: references are clamped to [0, f_max_hz] '
              "before the wire; checked against the profile's reference scaling", 'Hz', 1.0,
              10000.0, read_only=True, loop_key='f_max_hz'),
    ParamSpec('keep_alive_period_s', 'float', 0.2,
              "Wall period of the keep-alive write (the drive's comm-loss timer); keep it "
              "well below the profile's comm_loss_timeout_s", 's', 0.01, 60.0, read_only=True),
    ParamSpec('command_timeout_periods', 'float', 3.0,
              'Sample periods without a frequency command after which the bridge stops the '
              'drive (reference 0, stop sequence): the circuit has stopped', 'periods', 1.0,
              1000.0, read_only=True),
    ParamSpec('command_timeout_min_s', 'float', 3.0,
              'Least wall time without a command before that stop (the controller may wait '
              'its applied_power_timeout_s for a report)', 's', 0.1, 3600.0, read_only=True),
), summary='Modbus TCP client of the frequency converter: writes the reference, reads the '
   'drive each sample, publishes /heating/applied from the measured power, ~/reset_fault.')

TEMPERATURE_BRIDGE = NodeSchema('temperature_bridge', 'temperature_bridge', _link_specs() + (
    ParamSpec('inputs', 'int', 1, 'Temperature inputs read (1..3, at most the profile\'s)', '',
              1, 3, read_only=True),
    ParamSpec('voting', 'str', 'median', 'How two or three inputs make the measurement',
              choices=VOTING, read_only=True),
    ParamSpec('disagreement_band_k', 'float', 2.0,
              'Inputs further apart than this raise the disagreement alarm (2oo3: leave out '
              'the input outside it)', 'K', 0.01, 100.0),
    ParamSpec('publish_clock', 'bool', False,
              'Publish /clock: R times the wall time since the first sample (the circuit\'s '
              'sim time; only with real_time_factor != 1 against the simulated device)',
              read_only=True),
    ParamSpec('paused', 'bool', False,
              'Hold the first sample until set false (the runner releases the graph)'),
    ParamSpec('min_temperature_subscribers', 'int', 0,
              'Hold the first sample until this many subscribers have matched the '
              'temperature publisher (the launch sets it), so none misses the first samples',
              'subscribers', 0, 1000),
    ParamSpec('duration_s', 'float', 0.0,
              'Circuit time after which the bridge stops sampling and exits with code 0 (0: '
              'until stopped)', 's', 0.0, 1e9, read_only=True),
), summary='Modbus TCP client of the temperature input module: reads one to three inputs '
   'each sample, votes, publishes /pipe/temperature (and /clock at a factor R).')
