"""Parameters of ``pipe_plant``, and the loop-wide ones every node of a circuit shares.

Pure (no rclpy): the node declares from :data:`PIPE_PLANT`, the documentation
generator and the parameter-file checks read it. The loop-wide specs
(:data:`SAMPLE_PERIOD_S`, :data:`F_MAX_HZ`, :data:`PRESET`) are written here
once; the controller and the commander take them with their own descriptions.
"""

from skintrace_infra.params import NodeSchema, ParamSpec

from .simulator import DISTURBANCES

#: Time modes of the plant.
MODES = ('lockstep', 'realtime')

#: Sample period h: one value for the plant, the controller and the commander.
SAMPLE_PERIOD_S = ParamSpec(
    'sample_period_s', 'float', 10.0, 'Sample period h', 's', 0.001, 3600.0, read_only=True,
    loop_key='sample_period_s')
#: Converter frequency limit: one value for the circuit.
F_MAX_HZ = ParamSpec(
    'f_max_hz', 'float', 300.0, 'Converter frequency limit; commands are clipped', 'Hz',
    1.0, 10000.0, read_only=True, loop_key='f_max_hz')
#: The plant model. The plant's ``preset`` is the simulated truth (the stand-in
#: for a real pipe) and may differ on purpose from the design model; the
#: controller's and the commander's ``plant_preset`` (their design model) must
#: agree with each other: that is the loop-wide key ``design_model``.
PRESET = ParamSpec(
    'preset', 'str', 'paper',
    'Plant model: a preset name, the path of an identified model YAML file, or such a '
    'model inline as one YAML flow mapping ({type: hammerstein, k0_w_per_hz2: ...})',
    read_only=True)

PIPE_PLANT = NodeSchema('pipe_plant', 'pipe_plant', (
    PRESET,
    SAMPLE_PERIOD_S,
    ParamSpec('flow_velocity_m_s', 'float', None,
              'Oil flow velocity (changeable at run time; the temperature state is kept); '
              '0 (a shutdown) for a plant that holds at zero flow, at least 0.05 for the '
              'others (the plant refuses less, with the reason)',
              'm/s', 0.0, 5.0, default_doc="the preset's nominal velocity"),
    ParamSpec('velocity_step_times_s', 'float[]', [0.0],
              'Sim times of scheduled flow steps (with velocity_step_values_m_s; '
              'a value <= 0 means no step)', 's', read_only=True),
    ParamSpec('velocity_step_values_m_s', 'float[]', [0.0],
              'Flow velocities of the scheduled steps (<= 0: unused entry)', 'm/s',
              read_only=True),
    ParamSpec('scenario', 'str', '',
              'Operating scenario (a YAML path, or a name in config/scenarios/): its flow '
              'profile (zero flow included, for a plant that holds at it) and initial '
              "temperature replace flow_velocity_m_s and the velocity steps; '' none",
              read_only=True),
    ParamSpec('disturbance', 'str', 'none',
              "Reading of the paper's D(z) = 1 + 0.5 z^-1: 'input' at the plant input, "
              "'output_noise' colouring the measurement noise", choices=DISTURBANCES,
              read_only=True),
    ParamSpec('noise_std_c', 'float', 0.0, 'Standard deviation of the white measurement noise',
              'K', 0.0, 50.0, read_only=True),
    ParamSpec('resolution_c', 'float', 0.0,
              'Resolution of the simulated transmitter: the reading (noise included) is '
              'rounded to a multiple of it; 0: not quantised', 'K', 0.0, 10.0, read_only=True),
    ParamSpec('noise_seed', 'int', 0, 'Seed of the measurement-noise generator', '',
              0, 2**31 - 1, read_only=True),
    ParamSpec('sensor_delay_samples', 'int', 0,
              'Extra sensor dead time on top of the process dead time', 'samples', 0, 1000,
              read_only=True),
    ParamSpec('ambient_c', 'float', None,
              'Ambient (seawater) temperature; the rise is added to it', 'degC', -50.0, 200.0,
              read_only=True, default_doc="the preset's ambient"),
    F_MAX_HZ,
    ParamSpec('mode', 'str', 'lockstep', 'Time mode', choices=MODES, read_only=True),
    ParamSpec('real_time_factor', 'float', 1.0, 'Sim seconds per wall second in realtime mode',
              '-', 0.01, 100000.0),
    ParamSpec('command_timeout_s', 'float', 5.0,
              'Lockstep: wall time without the command for the current sample before a '
              'warning is logged (the loop keeps holding)', 's', 0.01, 3600.0),
    ParamSpec('republish_period_s', 'float', 0.5,
              'Lockstep: wall period at which a sample still waiting for its command is '
              'published again', 's', 0.01, 60.0),
    ParamSpec('duration_s', 'float', 0.0,
              'Sim time after which the plant stops stepping and the node exits with code 0 '
              '(0: run until stopped)', 's', 0.0, 1e9, read_only=True),
    ParamSpec('publish_clock', 'bool', True, 'Publish /clock (sim time)', read_only=True),
    ParamSpec('min_temperature_subscribers', 'int', 0,
              'Start only when this many subscribers have matched the (best-effort) '
              'temperature publisher, so none misses the first samples (the runner sets it)',
              'subscribers', 0, 1000),
    ParamSpec('command_watchdog_periods', 'float', 2.0,
              'Real-time mode: sample periods without a new frequency command after which the '
              'converter falls back to 0 Hz (its own safe state)', 'periods', 1.0, 1000.0),
    ParamSpec('sensor_nan_samples', 'int', 0,
              'Fault injection: the next this many samples carry a NaN measurement (a failed '
              'sensor); counts down to 0', 'samples', 0, 1000000),
    ParamSpec('resume_step', 'int', -1,
              'Restart beside a live loop: continue at this sample index with the pipe at '
              'resume_temperature_c and resume_power_w in the dead-time history (-1: start '
              'at sample 0)', 'samples', -1, 2**40, read_only=True),
    ParamSpec('resume_temperature_c', 'float', 0.0,
              'Pipe temperature to resume from (with resume_step >= 0)', 'degC', -50.0, 1000.0,
              read_only=True),
    ParamSpec('resume_power_w', 'float', 0.0,
              'Power of the intervals in flight to resume with (with resume_step >= 0)', 'W',
              0.0, 1e9, read_only=True),
    ParamSpec('resume_powers_w', 'float[]', [],
              'Powers applied over the intervals before resume_step, oldest first (the '
              "converter's reports; with resume_step >= 0): the intervals in flight are "
              'resumed from them instead of resume_power_w; empty: resume_power_w', 'W',
              read_only=True),
    ParamSpec('enable_lease_beats', 'int', 0,
              'Heat only under the temperature limiter\'s enable lease (heating/enable): 0 W '
              'once this many beats are missed (0: no limiter attached, no lease)', 'beats',
              0, 1000, read_only=True),
    ParamSpec('enable_wait_s', 'float', 1.0,
              'Lockstep with an enable lease: wall time the converter waits for the limiter\'s '
              'beat of a sample before it counts the beat as missed', 's', 0.01, 3600.0),
    ParamSpec('element_resistance_ohm', 'float', 1.0,
              'Heating element resistance: the heater current and voltage it reports are '
              'sqrt(P / R) and sqrt(P R)', 'ohm', 1e-6, 1e6, read_only=True),
    ParamSpec('leakage_ma', 'float', 2.0,
              'Earth leakage current of the healthy circuit it reports (changeable at run '
              'time: a test raises it to the alarm or trip level)', 'mA', 0.0, 10000.0),
    ParamSpec('ground_fault', 'bool', False,
              'Fault injection: a ground fault adds ground_fault_ma to the leakage', ''),
    ParamSpec('ground_fault_ma', 'float', 60.0, 'Leakage a ground fault adds', 'mA',
              0.0, 10000.0),
    ParamSpec('current_while_off', 'bool', False,
              'Fault injection: the output switches off (0 Hz) and a switch stuck closed keeps '
              'stuck_current_a flowing (reported; its heat is not modelled)', ''),
    ParamSpec('stuck_current_a', 'float', 5.0, 'Current a stuck switch passes', 'A',
              0.0, 10000.0),
    ParamSpec('limiter_sensor_open', 'bool', False,
              "Fault injection: the limiter's own sensor circuit is open (it reads full scale)",
              ''),
    ParamSpec('start_delay_s', 'float', 0.0,
              'Real-time mode: the first sample comes this much wall time after paused is set '
              'false, and the sample clock runs from it (the runner spreads many circuits\' '
              'first samples over one period, after the last release); 0: at once', 's', 0.0,
              3600.0),
    ParamSpec('paused', 'bool', False,
              'Hold the plant: no samples are published and sim time stands still (lockstep, '
              'once started: the limiter\'s readings of the held sample are re-published, so '
              'that a pause does not trip its stale watchdog). Start with paused:=true and set '
              'it false once the graph is discovered, so that no subscriber misses the first '
              'samples'),
), summary='The simulated pipe: publishes /clock, /pipe/temperature, /pipe/flow, /pipe/state '
           "and the limiter's inputs, applies /heating/frequency under the limiter's enable "
           'lease.')


def derived_defaults():
    """Derived defaults of the shipped configuration (preset ``paper``), for the docs."""
    from .presets import get_preset
    p = get_preset(PRESET.default)
    return {'flow_velocity_m_s': float(p.nominal_velocity_m_s), 'ambient_c': float(p.ambient_c)}
