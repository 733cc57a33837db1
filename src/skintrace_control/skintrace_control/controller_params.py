"""Parameters of ``ladrc_controller`` (both control laws), declared once.

Pure (no rclpy): the node declares from :data:`LADRC_CONTROLLER`; the docs
generator and the parameter-file checks read it. The LADRC parameters exist in
variant ``'ladrc'`` (``controller_type`` ladrc or ladrc-paper), the PID gains in
variant ``'pid'``. Defaults that depend on the tuning and the design model are
derived by the node from :func:`skintrace_control.closed_loop.build`;
:func:`derived_defaults` computes them for the shipped configuration.
"""

from skintrace_infra.params import Envelope, NodeSchema, ParamSpec, Rule
from skintrace_plant.plant_params import F_MAX_HZ, PRESET, SAMPLE_PERIOD_S

from .closed_loop import CONTROLLERS
from .ladrc import DEAD_TIME_HANDLING, TUNINGS
from .operating_modes import OPERATING_MODES
from .supervision import SAFE_MODES, SupervisionConfig

_SUP = SupervisionConfig()
_ABS = 'absolute'
_BUILT = 'from the tuning and the design model'

LADRC_TUNABLE = ('omega_c', 'omega_o', 'b0', 'setpoint_lead', 'setpoint_filter_s')
PID_TUNABLE = ('kp', 'ki', 'kd')
LIMITS = ('power_min_w', 'power_max_w', 'ramp_limit_w_per_s')
#: the model reference's parameters (read-only: its plan lives as long as the controller)
REFERENCE = ('reference_tau1_s', 'reference_tau2_s', 'reference_partial_fraction',
             'reference_check_samples', 'reference_peak_ratio', 'reference_ambient_c')


def variant_of(controller_type):
    """The schema variant of a controller type: 'ladrc' or 'pid'."""
    return 'pid' if controller_type == 'pid' else 'ladrc'


def _t(name, doc):
    """A supervision threshold: an absolute temperature, default from SupervisionConfig."""
    return ParamSpec(name, 'float', getattr(_SUP, name), doc, 'degC', -273.15, 1000.0,
                     read_only=True, reference=_ABS)


def alarm_limits(v):
    """``(low_c, low_text, high_c, high_text)``: the alarm limits in effect for the
    values ``v`` (relative to ``setpoint_c`` when the relative limit is > 0, as
    :class:`~skintrace_control.supervision.Supervisor` applies them), each with the
    words that say where it comes from."""
    sp = float(v['setpoint_c'])
    low_k, high_k = float(v['low_alarm_below_setpoint_k']), float(v['high_alarm_above_setpoint_k'])
    if low_k > 0.0:
        low, low_t = sp - low_k, f'setpoint_c - low_alarm_below_setpoint_k ({sp:g} - {low_k:g})'
    else:
        low, low_t = float(v['low_alarm_c']), 'low_alarm_c'
    if high_k > 0.0:
        high, high_t = sp + high_k, (f'setpoint_c + high_alarm_above_setpoint_k '
                                     f'({sp:g} + {high_k:g})')
    else:
        high, high_t = float(v['high_alarm_c']), 'high_alarm_c'
    return low, low_t, high, high_t


_ALARMS = ('setpoint_c', 'low_alarm_below_setpoint_k', 'high_alarm_above_setpoint_k',
           'low_alarm_c', 'high_alarm_c')


def _band_below_trip(v):
    _, _, high, high_t = alarm_limits(v)
    trip = float(v['trip_c'])
    if not high < trip:
        return (f'the high alarm {high_t} = {high:g} C must lie below trip_c ({trip:g} C): '
                'the setpoint and its alarm band stay below the trip')
    return None


def _band_above_valid_min(v):
    low, low_t, _, _ = alarm_limits(v)
    vmin = float(v['valid_min_c'])
    if not low > vmin:
        return (f'the low alarm {low_t} = {low:g} C must lie above valid_min_c ({vmin:g} C): '
                'a low alarm at or below it could never be seen')
    return None


def _setpoint_in_band(v):
    low, low_t, high, high_t = alarm_limits(v)
    sp = float(v['setpoint_c'])
    if not low < sp < high:
        return (f'setpoint_c ({sp:g} C) must lie between the low alarm {low_t} = {low:g} C and '
                f'the high alarm {high_t} = {high:g} C: at the setpoint no alarm is raised')
    return None


def _trip_within_valid(v):
    trip, vmax = float(v['trip_c']), float(v['valid_max_c'])
    if not trip <= vmax:
        return (f'trip_c ({trip:g} C) must not exceed valid_max_c ({vmax:g} C): a trip above '
                'the plausible range could never be seen')
    if not float(v['valid_min_c']) < vmax:
        return f"valid_min_c ({float(v['valid_min_c']):g} C) must be below valid_max_c ({vmax:g} C)"
    return None


def _hysteresis_in_band(v):
    low, _, high, _ = alarm_limits(v)
    hyst = float(v['alarm_hysteresis_c'])
    if not hyst < high - low:
        return (f'alarm_hysteresis_c ({hyst:g} K) must be smaller than the alarm band '
                f'({high:g} - {low:g} = {high - low:g} K), else the low and high alarms overlap')
    return None


def _power_ordered(v):
    if not float(v['power_max_w']) > float(v['power_min_w']):
        return (f"power_max_w ({float(v['power_max_w']):g} W) must be greater than "
                f"power_min_w ({float(v['power_min_w']):g} W)")
    return None


def _mode_band_k(v):
    """The high alarm's distance above an operating mode's setpoint [K] (the supervision's
    setpoint-relative one; 0 with absolute alarms)."""
    return max(0.0, float(v['high_alarm_above_setpoint_k']))


def _hold_below_trip(v):
    prot, margin, offset = float(v['protection_c']), float(v['margin_k']), float(v['hold_offset_k'])
    hold, band, trip = prot + margin + offset, _mode_band_k(v), float(v['trip_c'])
    if not hold + band < trip:
        return (f'the shutdown_hold setpoint protection_c + margin_k + hold_offset_k '
                f'({prot:g} + {margin:g} + {offset:g} = {hold:g} C) plus the alarm band '
                f'high_alarm_above_setpoint_k ({band:g} K) = {hold + band:g} C must lie below '
                f'trip_c ({trip:g} C)')
    vmin = float(v['valid_min_c'])
    if not prot + margin > vmin:
        return (f'the shutdown_hold low alarm protection_c + margin_k ({prot:g} + {margin:g} = '
                f'{prot + margin:g} C) must lie above valid_min_c ({vmin:g} C): a low alarm at '
                'or below it could never be seen')
    return None


def preheat_target_c(v):
    """The preheat target [degC]: ``restart_c``, or ``setpoint_c`` when that is <= -273.15."""
    restart = float(v['restart_c'])
    return float(v['setpoint_c']) if restart <= -273.15 else restart


def _preheat_below_trip(v):
    if not float(v['restart_c']) > -273.15:
        return None       # the target is setpoint_c: alarm_band_below_trip judges it
    target, band, trip = preheat_target_c(v), _mode_band_k(v), float(v['trip_c'])
    if not target + band < trip:
        return (f'the preheat target restart_c ({target:g} C) plus the alarm band '
                f'high_alarm_above_setpoint_k ({band:g} K) = {target + band:g} C must lie below '
                f'trip_c ({trip:g} C): the preheat would heat to the trip before any alarm')
    if not target > float(v['protection_c']) + float(v['margin_k']):
        return (f"the preheat target ({target:g} C) must lie above protection_c + margin_k "
                f"({float(v['protection_c']) + float(v['margin_k']):g} C): a restart needs the "
                'line warmer than the shutdown_hold keeps it')
    return None


_MODES = ('protection_c', 'margin_k', 'high_alarm_above_setpoint_k', 'trip_c')


#: The controller's safety envelope: every rule judged at start-up, on every parameter set
#: (ros2 param, Foxglove, ./skintrace param set), by ``param check`` / ``up`` on parameter
#: files and on the flags of ``simulate`` and ``commission``. Other modules add rules by name
#: (``CONTROLLER_ENVELOPE.add(Rule(...))``).
CONTROLLER_ENVELOPE = Envelope((
    Rule('alarm_band_below_trip',
         'the high alarm in effect (setpoint_c + high_alarm_above_setpoint_k, or high_alarm_c '
         'when that is 0) lies below trip_c: the setpoint and its alarm band stay below the '
         'trip', _band_below_trip, _ALARMS + ('trip_c',)),
    Rule('alarm_band_above_valid_min',
         'the low alarm in effect (setpoint_c - low_alarm_below_setpoint_k, or low_alarm_c '
         'when that is 0) lies above valid_min_c', _band_above_valid_min,
         _ALARMS + ('valid_min_c',)),
    Rule('setpoint_inside_alarm_band',
         'low alarm < setpoint_c < high alarm (the limits in effect)', _setpoint_in_band,
         _ALARMS),
    Rule('trip_within_valid_range',
         'valid_min_c < valid_max_c and trip_c <= valid_max_c', _trip_within_valid,
         ('trip_c', 'valid_min_c', 'valid_max_c')),
    Rule('hysteresis_inside_alarm_band',
         'alarm_hysteresis_c is smaller than high alarm - low alarm (the limits in effect)',
         _hysteresis_in_band, _ALARMS + ('alarm_hysteresis_c',)),
    Rule('power_limits_ordered', 'power_min_w < power_max_w', _power_ordered,
         ('power_min_w', 'power_max_w')),
    Rule('shutdown_hold_below_trip',
         'protection_c + margin_k + hold_offset_k (the shutdown_hold setpoint) + '
         'high_alarm_above_setpoint_k lies below trip_c, and its low alarm protection_c + '
         'margin_k above valid_min_c', _hold_below_trip,
         _MODES + ('hold_offset_k', 'valid_min_c')),
    Rule('preheat_target_below_trip',
         'a restart_c given (above -273.15; otherwise the target is setpoint_c, which '
         'alarm_band_below_trip judges) + high_alarm_above_setpoint_k lies below trip_c, '
         'and above protection_c + margin_k',
         _preheat_below_trip, _MODES + ('restart_c', 'setpoint_c')),
))


LADRC_CONTROLLER = NodeSchema('ladrc_controller', 'ladrc_controller', (
    ParamSpec('controller_type', 'str', 'ladrc',
              'Control law: LADRC with a named tuning, the paper-literal LADRC, or the SIMC '
              'PID baseline', choices=CONTROLLERS, read_only=True),
    ParamSpec('tuning', 'str', 'robust', 'LADRC tuning (controller_type ladrc)',
              choices=tuple(TUNINGS), read_only=True),
    PRESET.but(name='plant_preset', loop_key='design_model',
               description='Design model: plant preset name or identified model YAML path'),
    SAMPLE_PERIOD_S,
    F_MAX_HZ.but(description='Converter frequency limit (sets the default power_max_w = '
                             'P(f_max))'),
    ParamSpec('setpoint_c', 'float', 80.0, 'Temperature setpoint', 'degC', -20.0, 200.0),
    ParamSpec('operating_mode', 'str', 'maintain',
              "Operating mode, switched bumplessly: 'maintain' (hold setpoint_c), "
              "'shutdown_hold' (the coldest sensed point at protection_c + margin_k + "
              "hold_offset_k with the least energy; the low alarm at protection_c + margin_k), "
              "'preheat' (ramp to restart_c at <= preheat_rate_k_per_h, then report ready)",
              choices=OPERATING_MODES),
    ParamSpec('scenario', 'str', '',
              'Operating scenario (a YAML path, or a name in config/scenarios/): its '
              'operating_modes switch operating_mode at their sim times and its mode '
              "settings replace the parameters below; '' none", read_only=True),
    ParamSpec('protection_c', 'float', 25.0,
              'Protection temperature (wax appearance or hydrate formation) of shutdown_hold '
              'and of the no-touch time', 'degC', -50.0, 200.0, read_only=True,
              reference=_ABS),
    ParamSpec('margin_k', 'float', 5.0,
              'shutdown_hold keeps the coldest sensed point at least this above protection_c',
              'K', 0.0, 100.0, read_only=True),
    ParamSpec('hold_offset_k', 'float', 1.0,
              'shutdown_hold regulates this above protection_c + margin_k (room for the '
              "loop's undershoot)", 'K', 0.0, 50.0, read_only=True),
    ParamSpec('restart_c', 'float', -300.0,
              'Preheat target (<= -273.15: setpoint_c)', 'degC', -300.0, 200.0,
              read_only=True, reference=_ABS),
    ParamSpec('preheat_rate_k_per_h', 'float', 15.0,
              'Highest rise rate of the preheat setpoint ramp', 'K/h', 0.1, 1000.0,
              read_only=True),
    ParamSpec('ready_band_k', 'float', 2.0,
              'Preheat reports ready when the coldest sensed point is within this of the '
              'target', 'K', 0.01, 50.0, read_only=True),
    ParamSpec('hottest_limit_k', 'float', 10.0,
              'With several sensors: the hottest sensed point is held at most this above '
              'setpoint_c (or restart_c, the higher) while the coldest is tracked', 'K',
              0.1, 100.0, read_only=True),
    ParamSpec('applied_power_timeout_s', 'float', 2.0,
              'Wall time a sample waits for the applied power of the previous sample (the '
              "converter's report, or the commander's echo without a converter) before the "
              "converter's newest report (else the request) is taken as applied", 's', 0.0,
              60.0),
    ParamSpec('time_mode', 'str', 'lockstep',
              "How the loop runs: 'lockstep' (the plant waits for every answer) or "
              "'realtime' (it does not: answers can be late); in 'realtime' the commander's "
              "echo alone is refused as the applied power (converter_feedback 'commander' "
              "stops the node, 'auto' waits for the converter)",
              choices=('lockstep', 'realtime'), read_only=True),
    ParamSpec('converter_feedback', 'str', 'auto',
              "Source of the applied power for the observer and every restart: 'converter' "
              "(wait for /heating/applied), 'auto' (the converter when one publishes, else the "
              "commander's echo), 'commander' (the echo only)",
              choices=('auto', 'converter', 'commander'), read_only=True),
    # --- LADRC ---
    ParamSpec('order', 'int', None, 'ESO order (1 or 2)', '', 1, 2, read_only=True,
              default_doc='from the tuning', variant='ladrc'),
    ParamSpec('dead_time_handling', 'str', None, 'Dead-time handling around the observer',
              choices=DEAD_TIME_HANDLING, read_only=True, default_doc='from the tuning',
              variant='ladrc'),
    ParamSpec('delay_samples', 'int', None, 'Known process dead time', 'samples', 0, 1000,
              read_only=True, default_doc=_BUILT, variant='ladrc'),
    ParamSpec('omega_c', 'float', None, 'Controller bandwidth', 'rad/s', 1e-6, 100.0,
              default_doc=_BUILT, variant='ladrc'),
    ParamSpec('omega_o', 'float', None, 'Observer bandwidth', 'rad/s', 1e-6, 1000.0,
              default_doc=_BUILT, variant='ladrc'),
    ParamSpec('b0', 'float', None, 'ESO input gain', 'K/(W s^order)', 1e-12, 1e3,
              default_doc=_BUILT, variant='ladrc'),
    ParamSpec('setpoint_lead', 'float', 1.0,
              'Setpoint prefilter (two degrees of freedom): share of a setpoint step the law '
              'sees at once, the rest over setpoint_filter_s; 1: no prefilter', '', 1e-3, 100.0,
              variant='ladrc'),
    ParamSpec('setpoint_filter_s', 'float', 0.0,
              'Time constant of the setpoint prefilter; 0: no prefilter', 's', 0.0, 1e5,
              variant='ladrc'),
    ParamSpec('reference_tau1_s', 'float', 0.0,
              'Model reference (two degrees of freedom, needs a design model; excludes the '
              'setpoint prefilter): time constant of the first lag of the planned '
              'trajectory; the law acts on the deviation from the plan and the planned '
              'power is fed forward; 0: no model reference', 's', 0.0, 1e5, read_only=True,
              variant='ladrc'),
    ParamSpec('reference_tau2_s', 'float', 0.0,
              'Time constant of the second lag of the planned trajectory; 0: equal to '
              'reference_tau1_s', 's', 0.0, 1e5, read_only=True, variant='ladrc'),
    ParamSpec('reference_partial_fraction', 'float', 1.0,
              'Share of a setpoint step the plan aims at until it has been checked against '
              'the first response (reference_check_samples)', '', 0.01, 1.0, read_only=True,
              variant='ladrc'),
    ParamSpec('reference_check_samples', 'int', 0,
              'Samples of response after the design dead time at which the plan is checked: '
              'the gain and the delay (+-1 sample) of the plan model are refitted to the '
              'measured rise; 0: no check', 'samples', 0, 1000, read_only=True,
              variant='ladrc'),
    ParamSpec('reference_peak_ratio', 'float', 0.0,
              'The planned power stays within (ratio - 1) x the power that holds the '
              'target of it (2: between 0 and twice it for a rise); 0: only the power '
              'limits', '', 0.0, 1000.0, read_only=True, variant='ladrc'),
    ParamSpec('reference_ambient_c', 'float', -300.0,
              "The pipe's rest temperature without heating on the design model: a fresh "
              "start plans from the model's power for the start temperature instead of the "
              "converter's report (at a cold start its floor, which never heated the pipe); "
              'below -273.15: not given (the reported power)', 'degC', -300.0, 1000.0,
              read_only=True, variant='ladrc'),
    # --- PID ---
    ParamSpec('kp', 'float', None, 'Proportional gain', 'W/K', 0.0, 1e9,
              default_doc='SIMC on the design model', variant='pid'),
    ParamSpec('ki', 'float', None, 'Integral gain', 'W/(K s)', 0.0, 1e9,
              default_doc='SIMC on the design model', variant='pid'),
    ParamSpec('kd', 'float', None, 'Derivative gain (on measurement)', 'W s/K', 0.0, 1e9,
              default_doc='SIMC on the design model', variant='pid'),
    # --- limits (both) ---
    ParamSpec('power_min_w', 'float', None, 'Lowest power request', 'W', 0.0, 1e9,
              default_doc='P(0) of the design model'),
    ParamSpec('power_max_w', 'float', None, 'Highest power request', 'W', 0.0, 1e9,
              default_doc='P(f_max_hz) of the design model'),
    ParamSpec('ramp_limit_w_per_s', 'float', None,
              'Largest change of the power request (0: none)', 'W/s', 0.0, 1e9,
              default_doc='from the tuning (0: none)'),
    # --- supervision ---
    _t('valid_min_c', 'Lowest plausible measurement; below: sensor failure'),
    _t('valid_max_c', 'Highest plausible measurement; above: sensor failure'),
    ParamSpec('stale_periods', 'int', _SUP.stale_periods,
              'Sample periods without a valid sample before sensor failure', 'periods',
              1, 1000, read_only=True),
    _t('low_alarm_c', 'Low-temperature alarm (self-clearing); used only when '
                      'low_alarm_below_setpoint_k is 0'),
    _t('high_alarm_c', 'High-temperature alarm (self-clearing); used only when '
                       'high_alarm_above_setpoint_k is 0'),
    ParamSpec('low_alarm_below_setpoint_k', 'float', _SUP.low_alarm_below_setpoint_k,
              'Low-temperature alarm this far below the setpoint (follows setpoint changes); '
              '0: the absolute low_alarm_c applies', 'K', 0.0, 1000.0, read_only=True,
              reference='relative to setpoint_c'),
    ParamSpec('high_alarm_above_setpoint_k', 'float', _SUP.high_alarm_above_setpoint_k,
              'High-temperature alarm this far above the setpoint (follows setpoint changes); '
              '0: the absolute high_alarm_c applies', 'K', 0.0, 1000.0, read_only=True,
              reference='relative to setpoint_c'),
    ParamSpec('alarm_hysteresis_c', 'float', _SUP.hysteresis_c,
              'Hysteresis of alarms and of the trip reset', 'K', 0.0, 100.0, read_only=True),
    _t('trip_c', 'Over-temperature trip: power 0, latched until ~/reset_trip'),
    ParamSpec('safe_mode', 'str', _SUP.safe_mode,
              'Power while the sensor has failed: hold the last good power or 0',
              choices=SAFE_MODES, read_only=True),
    ParamSpec('recovery_samples', 'int', _SUP.recovery_samples,
              'Good samples before leaving safe mode', 'samples', 1, 1000, read_only=True),
    ParamSpec('stuck_samples', 'int', _SUP.stuck_samples,
              'Stuck-sensor (flatline) check: this many consecutive samples within '
              'stuck_band_c of the first while the power sent over the first half of them '
              'spanned stuck_power_change_w raise the sensor failure; 0: off',
              'samples', 0, 100000, read_only=True),
    ParamSpec('stuck_band_c', 'float', _SUP.stuck_band_c,
              'Band of the flatline check (0: the value repeats exactly)', 'K', 0.0, 10.0,
              read_only=True),
    ParamSpec('stuck_power_change_w', 'float', _SUP.stuck_power_change_w,
              'Heating change that must show in the measurement within half the flatline '
              'window', 'W', 1.0, 1.0e7, read_only=True),
    ParamSpec('expected_noise_c', 'float', _SUP.expected_noise_c,
              'Standard deviation of the noise the temperature reading is expected to show; '
              'with sensor_resolution_c it sets the noise flatline check (a reading that '
              'stops varying is a stuck sensor); 0: that check is off', 'K', 0.0, 10.0,
              read_only=True),
    ParamSpec('sensor_resolution_c', 'float', _SUP.sensor_resolution_c,
              "The transmitter's resolution: readings closer than half of it are equal; the "
              'noise flatline check is off where expected_noise_c is below it', 'K', 0.0, 10.0,
              read_only=True),
    ParamSpec('stale_wall_s', 'float', 10.0,
              'Wall time without any temperature sample after which the sensor counts as '
              'failed even if sim time stands still (a cut link also stops /clock); 0: off',
              's', 0.0, 3600.0),
), summary='The heating controller: /pipe/temperature and /heating/frequency in, '
           '/heating/power and ~/state out, ~/reset_trip service.',
   variants={'ladrc': 'LADRC (controller_type ladrc or ladrc-paper)',
             'pid': 'PID baseline (controller_type pid)'},
   notes=('The low and high alarms follow the setpoint: low at setpoint_c - '
          'low_alarm_below_setpoint_k (20 K), high at setpoint_c + high_alarm_above_setpoint_k '
          '(15 K), i.e. 60 C and 95 C at 80 C; a relative limit of 0 selects the absolute '
          'low_alarm_c / high_alarm_c. The trip (trip_c) and the plausibility range '
          '(valid_*) are always absolute temperatures; the supervisor requires '
          'valid_min_c < low_alarm_c < high_alarm_c < trip_c <= valid_max_c.',),
   envelope=CONTROLLER_ENVELOPE)


def derived_defaults(variant):
    """The derived defaults of the shipped configuration (paper design model, h = 10 s,
    f_max = 300 Hz; LADRC tuning ``robust`` or the SIMC PID), for the docs."""
    from skintrace_plant.simulator import PlantConfig

    from .closed_loop import build
    kind = 'pid' if variant == 'pid' else 'ladrc'
    ctl, _ = build(kind, 'robust', PlantConfig(preset=PRESET.default,
                                               sample_period_s=SAMPLE_PERIOD_S.default,
                                               f_max_hz=F_MAX_HZ.default))
    c = ctl.config
    names = (('order', 'dead_time_handling', 'delay_samples') + LADRC_TUNABLE
             if kind == 'ladrc' else PID_TUNABLE) + LIMITS
    out = {n: getattr(c, n) for n in names}
    out['ramp_limit_w_per_s'] = out['ramp_limit_w_per_s'] or 0.0
    return out
