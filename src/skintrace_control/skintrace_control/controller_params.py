"""Parameters of ``ladrc_controller`` (both control laws), declared once.

Pure (no rclpy): the node declares from :data:`LADRC_CONTROLLER`; the docs
generator and the parameter-file checks read it. The LADRC parameters exist in
variant ``'ladrc'`` (``controller_type`` ladrc or ladrc-paper), the PID gains in
variant ``'pid'``. Defaults that depend on the tuning and the design model are
derived by the node from :func:`skintrace_control.closed_loop.build`;
:func:`derived_defaults` computes them for the shipped configuration.
"""

from skintrace_infra.params import NodeSchema, ParamSpec
from skintrace_plant.plant_params import F_MAX_HZ, PRESET, SAMPLE_PERIOD_S

from .closed_loop import CONTROLLERS
from .ladrc import DEAD_TIME_HANDLING, TUNINGS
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
    ParamSpec('applied_power_timeout_s', 'float', 2.0,
              'Wall time a sample waits for the applied power of the previous sample (the '
              "converter's report, or the commander's echo without a converter) before the "
              "converter's newest report (else the request) is taken as applied", 's', 0.0,
              60.0),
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
          'valid_min_c < low_alarm_c < high_alarm_c < trip_c <= valid_max_c.',
          'power_max_w must stay greater than power_min_w (a set that breaks this is '
          'rejected).'))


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
