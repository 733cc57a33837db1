"""``skintrace simulate``: one in-process closed-loop run (LADRC or PID on a plant preset).

The loop is :func:`skintrace_control.closed_loop.simulate` with the
(controller, commander) pair from :func:`skintrace_control.closed_loop.build`,
the same factory the ROS nodes use. Metrics are computed on the noise-free
true temperature (docs/control.md). ``--json`` prints one JSON object as the
last line; its keys are a contract: ``settling_time_s`` (null if the run never
stays in the 2 % band), ``overshoot_pct``, ``iae``, ``itae``,
``final_temperature_c``, ``final_frequency_hz``, ``steady_state_frequency_hz``,
``energy_kwh``, ``total_variation``, ``peak_power_w``, ``saturated_samples``,
``mode_changes`` (list of ``{t_s, mode, reason}``), ``trips`` (count),
``max_temperature_c`` (highest true pipe temperature), ``faults``,
``limiter_trips`` (list of ``{t_s, cause}``), ``limiter_limit_c``,
``limiter_alarms`` (list of ``{t_s, alarm}`` at each alarm's onset) and
``final_applied_power_w`` (what the converter applied over the last
interval), plus the run's settings.

The independent temperature limiter (:mod:`skintrace_protection.limiter`)
runs beside the supervised loop on its own sensor and the converter's enable
(``--limiter-config FILE`` reads its settings from a parameter file, default
:class:`~skintrace_protection.limiter.LimiterConfig`); its trips also appear
in ``mode_changes`` (mode ``limiter_tripped``). The protection faults
``controller_runaway``, ``limiter_sensor_open``, ``ground_fault`` and
``current_while_off`` exercise it.

The loop runs supervised, as the ``ladrc_controller`` node does (validity,
stale data, alarms relative to the setpoint, latched trip at 110 C, safe mode
'hold'): ``--fault KIND@START_S[:DURATION_S]`` (repeatable) injects
``sensor_nan``, ``sensor_stuck``, ``link_cut`` or ``over_temperature``
(:mod:`skintrace_plant.faults`) and the summary says what the supervision did.

``--scenario FILE|NAME`` runs an operating scenario (flow profile and
operating modes, :mod:`skintrace_control.operating_scenario`) on a plant that
holds at zero flow (``pipeline``); the JSON then adds ``coldest_min_c`` (the
coldest sensed point's lowest value from the shutdown on), ``protection_c``,
``margin_k``, ``energy_balance_error_pct`` (the line model's heat book),
``no_touch_time_s`` (predicted when the flow reaches 0) and
``no_touch_time_model_s`` (the model run with the heating off from that
state), ``preheat_ready_s``, ``operating_modes`` (the switches) and, unless
``--operating-mode maintain`` replaces the scenario's modes, ``energy_maintain_kwh``
and ``energy_saving_pct`` (against holding the setpoint through the same
shutdown). ``energy_kwh`` keeps its meaning.
"""

from skintrace_control.closed_loop import CONTROLLERS, build, design_model, needs_model, simulate
from skintrace_control.commander import INVERSES
from skintrace_control.ladrc import DEAD_TIME_HANDLING, TUNINGS
from skintrace_control.operating_modes import OPERATING_MODES
from skintrace_control.supervision import SupervisionConfig
from skintrace_plant.faults import FAULT_KINDS, parse_fault
from skintrace_plant.presets import get_preset
from skintrace_plant.simulator import PlantConfig
from skintrace_protection.limiter import LimiterConfig
from skintrace_protection.limiter_params import load_limiter_config

from . import CliError
from .output import print_json, print_table

#: --disturbance name -> PlantConfig.disturbance ('paper' and 'input' are one disturbance:
#: D(z) at the input port; 'input' is the name `commission --disturbance` uses).
DISTURBANCES = {'none': 'none', 'paper': 'input', 'input': 'input',
                'output_noise': 'output_noise'}


def add_arguments(parser):
    parser.add_argument('--controller', choices=CONTROLLERS, default='ladrc',
                        help="'ladrc' (default), 'ladrc-paper' (the paper's Sec. 5 numbers "
                             "taken literally; it does not settle), or 'pid' (SIMC)")
    parser.add_argument('--tuning', choices=sorted(TUNINGS), default='robust',
                        help="LADRC tuning: 'robust' (default; one setting for every flow, with "
                             "and without D(z)) or 'fast' (nominal plant only)")
    parser.add_argument('--disturbance', choices=sorted(DISTURBANCES), default='none',
                        help="'paper' or 'input' (the same: D(z) = 1 + 0.5 z^-1 at the plant "
                             "input, as `commission --disturbance input`); 'output_noise' = "
                             "D(z) colouring the measurement noise (give --noise-c); default none")
    parser.add_argument('--velocity-m-s', type=float, default=0.5, help='oil velocity [m/s] (0.5)')
    parser.add_argument('--setpoint-c', type=float, default=80.0, help='setpoint [degC] (80)')
    parser.add_argument('--duration-s', type=float, default=2000.0, help='run length [s] (2000)')
    parser.add_argument('--noise-c', type=float, default=0.0,
                        help='measurement noise standard deviation [K] (0)')
    parser.add_argument('--seed', type=int, default=0, help='noise seed (0)')
    parser.add_argument('--resolution-c', type=float, default=0.0,
                        help='resolution of the temperature transmitter [K]: the reading '
                             '(noise included) is rounded to a multiple of it; 0 (default): '
                             'not quantised')
    parser.add_argument('--plant', default='paper',
                        help="plant preset: 'paper' (default), 'physical', or a model .yaml")
    parser.add_argument('--inverse', choices=INVERSES, default='model',
                        help="power -> frequency: 'model' (1.2217 sqrt(P) for the paper plant) or "
                             "'paper_printed' (the paper's 1.49 sqrt(P))")
    parser.add_argument('--dead-time-handling', choices=DEAD_TIME_HANDLING, default=None,
                        help="override the LADRC's dead-time handling (default: the tuning's)")
    parser.add_argument('--slew-hz-per-s', type=float, default=None,
                        help='frequency slew limit (soft start) [Hz/s]; default none')
    parser.add_argument('--f-max-hz', type=float, default=300.0, help='converter limit [Hz] (300)')
    parser.add_argument('--sample-period-s', type=float, default=10.0, help='h [s] (10)')
    parser.add_argument('--design-model', metavar='FILE|PRESET', default=None,
                        help='design the controller (and the commander inverse) on this model '
                             'instead of --plant, and run it on --plant')
    parser.add_argument('--controller-params', metavar='FILE', default=None,
                        help='build the controller (and commander) from a ROS 2 parameter file '
                             '(/**/ladrc_controller: ros__parameters:), e.g. what '
                             '`skintrace commission` writes')
    parser.add_argument('--fault', action='append', default=[], metavar='KIND@START_S[:DURATION_S]',
                        help='inject a fault (repeatable): KIND one of ' + ', '.join(FAULT_KINDS)
                             + '; without DURATION_S it lasts to the end, e.g. '
                               'link_cut@600:100')
    parser.add_argument('--supervision', choices=('node', 'none'), default='node',
                        help="'node' (default): supervised as the ladrc_controller node is "
                             "(alarms, trip at 110 C, safe modes); 'none': the bare control "
                             "loop (no trip; not allowed with --fault)")
    parser.add_argument('--limiter-config', metavar='FILE', default=None,
                        help='settings of the independent temperature limiter from a parameter '
                             'file (temperature_limiter: ros__parameters:); default: its defaults '
                             '(limit 120 C)')
    parser.add_argument('--scenario', metavar='FILE|NAME', default=None,
                        help='an operating scenario (flow profile, operating modes, protection '
                             'temperature): a YAML path or a name in config/scenarios/, e.g. '
                             'shutdown.yaml; it sets the plant, period, duration and setpoint')
    parser.add_argument('--operating-mode', choices=OPERATING_MODES, default=None,
                        help="with --scenario: this mode throughout instead of the scenario's "
                             "(e.g. 'maintain' to compare the energy of holding the setpoint)")
    parser.add_argument('--json', action='store_true', help='print one JSON object (last line)')
    parser.add_argument('--csv', metavar='FILE', help='write the per-sample trajectory as CSV')
    parser.add_argument('--plot', metavar='FILE.png', help='plot temperature, frequency and power')


def load_plant(name):
    """The preset for ``--plant``, with a clear error when it is not available."""
    try:
        return get_preset(name)
    except ValueError as exc:
        if name == 'physical':
            raise CliError("the 'physical' plant preset is not available in this build "
                           "(skintrace_plant.electromagnetics registers it); use --plant paper "
                           f"or a model .yaml ({exc})") from None
        raise


def run_once(args):
    """Run the scenario described by parsed ``args``; returns (trajectory, summary dict)."""
    scenario = _scenario_of(args)
    preset = load_plant(args.plant)
    if args.velocity_m_s == 0.0 and not preset.supports_zero_flow:
        raise CliError(f'--velocity-m-s must be > 0 with --plant {args.plant} (its model does '
                       'not hold at zero flow); --plant pipeline models it')
    pc = _plant_config(args, scenario)
    design = getattr(args, 'design_model', None)
    params_file = getattr(args, 'controller_params', None)
    if design and params_file:
        raise CliError('give --design-model or --controller-params, not both')
    try:
        faults = [parse_fault(f) for f in getattr(args, 'fault', None) or []]
    except ValueError as exc:
        raise CliError(f'--fault: {exc}') from None
    supervised = getattr(args, 'supervision', 'node') != 'none'
    if faults and not supervised:
        raise CliError('--fault needs the supervision (--supervision node): faults are what '
                       'it is there for')
    ctl, cmd = _controller(args, pc, preset, design, params_file)
    if supervised:
        from ..parameters import check_flags
        check_flags('ladrc_controller', {'setpoint_c': float(args.setpoint_c)},
                    {'setpoint_c': '--setpoint-c'})
    # the supervision expects the noise and the resolution the run's reading has (its
    # noise flatline check)
    sup = (SupervisionConfig(sample_period_s=pc.sample_period_s,
                             expected_noise_c=max(float(args.noise_c), 0.0),
                             sensor_resolution_c=max(float(getattr(args, 'resolution_c', 0.0)),
                                                     0.0))
           if supervised else None)
    lim = _limiter_of(args) if supervised else None
    extra = {}
    if scenario is not None:
        if faults:
            raise CliError('--fault is not combined with --scenario')
        tr, extra = _run_scenario(args, scenario, ctl, cmd, pc, preset, sup, design,
                                  params_file)
    else:
        try:
            tr = simulate(pc, ctl, cmd, args.setpoint_c, args.duration_s, preset=preset,
                          faults=faults, supervision=sup, limiter=lim)
        except ValueError as exc:
            if lim is None or 'limit_c' not in str(exc):
                raise
            raise CliError(f'--limiter-config: {exc}') from None
        if tr.meta.get('line'):
            extra['energy_balance_error_pct'] = tr.meta['line']['energy_balance_error_pct']
    return tr, _summary(args, tr, ctl, pc, design, params_file, supervised, faults, extra)


def _scenario_of(args):
    """The --scenario's OperatingScenario (its plant, period, duration, setpoint and initial
    velocity written into ``args``), or None."""
    scenario = None
    if getattr(args, 'scenario', None):
        from skintrace_control.operating_scenario import load_scenario
        scenario = load_scenario(args.scenario)
        args.plant, args.sample_period_s = scenario.plant, scenario.sample_period_s
        args.duration_s, args.setpoint_c = scenario.duration_s, scenario.setpoint_c
        args.velocity_m_s = scenario.velocity_m_s(0.0)
    elif getattr(args, 'operating_mode', None):
        raise CliError('--operating-mode needs --scenario')
    return scenario


def _plant_config(args, scenario):
    """The run's PlantConfig from the flags (and the scenario's flow profile)."""
    pc = PlantConfig(preset=args.plant, sample_period_s=args.sample_period_s,
                     flow_velocity_m_s=args.velocity_m_s,
                     disturbance=DISTURBANCES[args.disturbance], noise_std_c=args.noise_c,
                     seed=args.seed, f_max_hz=args.f_max_hz,
                     resolution_c=getattr(args, 'resolution_c', 0.0))
    if scenario is not None:
        from skintrace_control.scenario_run import plant_config_for
        pc = plant_config_for(scenario, pc)
    return pc


def _controller(args, pc, preset, design, params_file):
    """(controller, commander): from --controller-params, or built from the flags."""
    if params_file:
        return controller_from_params(params_file, pc, args)
    dpre = load_plant(design) if design else preset
    return build(args.controller, args.tuning, pc, inverse=args.inverse,
                 slew_rate_hz_per_s=args.slew_hz_per_s,
                 dead_time_handling=args.dead_time_handling, preset=dpre)


def _limiter_of(args):
    """The --limiter-config's LimiterConfig (the defaults without the flag)."""
    path = getattr(args, 'limiter_config', None)
    try:
        return load_limiter_config(path) if path else LimiterConfig()
    except ValueError as exc:
        raise CliError(f'--limiter-config: {exc}') from None


def _run_scenario(args, scenario, ctl, cmd, pc, preset, sup, design, params_file):
    """The operating scenario's run; with a mode other than maintain, also the energy the
    modes save against the same shutdown with the setpoint held throughout."""
    from skintrace_control.scenario_run import run_scenario
    tr, extra = run_scenario(scenario, ctl, cmd, pc, preset, supervision=sup,
                             mode_override=args.operating_mode)
    if args.operating_mode != 'maintain':
        ctl2, cmd2 = _controller(args, pc, preset, design, params_file)
        tr2, _ = run_scenario(scenario, ctl2, cmd2, pc, preset, supervision=sup,
                              mode_override='maintain')
        e2 = tr2.metrics()['energy_kwh']
        e1 = tr.metrics()['energy_kwh']
        extra['energy_maintain_kwh'] = e2
        extra['energy_saving_pct'] = 100.0 * (e2 - e1) / e2 if e2 > 0 else None
    return tr, extra


def _summary(args, tr, ctl, pc, design, params_file, supervised, faults, extra):
    """The run's summary dict (the JSON keys of ``simulate --json``)."""
    summary = {
        'controller': args.controller,
        'tuning': args.tuning if args.controller == 'ladrc' else None,
        'dead_time_handling': getattr(ctl.config, 'dead_time_handling', None),
        'plant': args.plant,
        'disturbance': args.disturbance,
        'velocity_m_s': args.velocity_m_s,
        'setpoint_c': args.setpoint_c,
        'duration_s': float(tr.time_s[-1] + pc.sample_period_s),
        'noise_c': args.noise_c,
        'seed': args.seed,
        'resolution_c': getattr(args, 'resolution_c', 0.0),
        'inverse': args.inverse,
        'slew_hz_per_s': args.slew_hz_per_s,
        'initial_temperature_c': float(tr.true_c[0]),
        'design_model': design,
        'controller_params': params_file,
    }
    summary.update(tr.metrics())
    from skintrace_control.commission_tuning import undershoot_pct
    summary['undershoot_pct'] = undershoot_pct(tr.true_c, args.setpoint_c, float(tr.true_c[0]))
    summary.update({
        'supervision': 'node' if supervised else 'none',
        'faults': [f.describe() for f in faults],
        'mode_changes': tr.mode_changes,
        'trips': tr.trips,
        'max_temperature_c': float(tr.true_c.max()),
        'final_applied_power_w': float(tr.applied_power_w[-1]),
    })
    summary.update(extra)
    summary.update(getattr(tr, 'limiter', None) or {'limiter_trips': [], 'limiter_limit_c': None,
                                                     'limiter_alarms': []})
    return summary


def controller_from_params(path, pc, args):
    """(controller, commander) from a parameter file the way the two nodes build them."""
    from dataclasses import replace
    import yaml
    try:
        with open(path, encoding='utf-8') as fh:
            doc = yaml.safe_load(fh)
    except OSError as exc:
        raise CliError(f'--controller-params: cannot read {path}: {exc.strerror}') from None
    sections = {k.split('/')[-1]: (v or {}).get('ros__parameters', {})
                for k, v in (doc or {}).items() if isinstance(v, dict)}
    c = sections.get('ladrc_controller')
    if c is None:
        raise CliError(f'--controller-params: {path} has no ladrc_controller: ros__parameters: '
                       'section')
    cp = sections.get('frequency_commander', {})
    dpre = load_plant(c.get('plant_preset', 'paper'))
    cpc = replace(pc, sample_period_s=float(c.get('sample_period_s', pc.sample_period_s)),
                  f_max_hz=float(c.get('f_max_hz', pc.f_max_hz)))
    ctl, _ = build(c.get('controller_type', 'ladrc'), c.get('tuning', 'robust'), cpc,
                   preset=dpre)
    cfg = ctl.config
    keys = ('order', 'dead_time_handling', 'delay_samples', 'omega_c', 'omega_o', 'b0', 'kp',
            'ki', 'kd', 'power_min_w', 'power_max_w', 'setpoint_lead', 'setpoint_filter_s',
            'reference_tau1_s', 'reference_tau2_s', 'reference_partial_fraction',
            'reference_check_samples', 'reference_peak_ratio', 'reference_ambient_c')
    over = {k: c[k] for k in keys if k in c and hasattr(cfg, k)}
    if cfg.__class__.__name__ == 'LadrcConfig' and cfg.model is None and needs_model(c):
        # the file gives the structure itself (no named tuning with a model, as the
        # controller node does): plant_preset's design model
        over['model'] = design_model(cpc, dpre)
    cfg = replace(cfg, **over)
    ctl = type(ctl)(cfg)
    cpre = load_plant(cp.get('plant_preset', c.get('plant_preset', 'paper')))
    _, cmd = build('ladrc', 'robust', cpc, inverse=cp.get('inverse', args.inverse),
                   slew_rate_hz_per_s=(cp.get('slew_rate_hz_per_s') or args.slew_hz_per_s),
                   preset=cpre)
    return ctl, cmd


def plot_trajectory(tr, path, title):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    a1.plot(tr.time_s, tr.true_c, label='temperature')
    if (tr.measured_c != tr.true_c).any():
        a1.plot(tr.time_s, tr.measured_c, lw=0.6, alpha=0.6, label='measured')
    a1.plot(tr.time_s, tr.setpoint_c, 'k--', lw=0.8, label='setpoint')
    a1.set_ylabel('T [degC]')
    a1.legend(loc='lower right')
    a1.set_title(title)
    a2.plot(tr.time_s, tr.frequency_hz, label='f [Hz]')
    a2.set_ylabel('f [Hz]')
    ax = a2.twinx()
    ax.plot(tr.time_s, tr.applied_power_w / 1000.0, 'C1', lw=0.8, label='P [kW]')
    ax.set_ylabel('P [kW]')
    a2.set_xlabel('t [s]')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run(args):
    if args.duration_s <= 0:
        raise CliError(f'--duration-s must be > 0, got {args.duration_s}')
    tr, summary = run_once(args)
    if args.csv:
        tr.to_csv(args.csv)
    if args.plot:
        plot_trajectory(tr, args.plot, f"{args.controller} {summary['tuning'] or ''} "
                        f"{args.plant} v={args.velocity_m_s} m/s disturbance={args.disturbance}")
    if args.json:
        print_json(summary)
        return 0
    ts = summary['settling_time_s']
    print(f"{args.controller} ({summary['tuning'] or 'SIMC'}, dead time: "
          f"{summary['dead_time_handling'] or '-'}) on '{args.plant}', v = {args.velocity_m_s} m/s, "
          f"disturbance {args.disturbance}, setpoint {args.setpoint_c:g} C")
    print_table([
        ('settling time (2 %)', 'never' if ts is None else ts, 's'),
        ('overshoot', summary['overshoot_pct'], '%'),
        ('IAE', summary['iae'], 'K s'),
        ('ITAE', summary['itae'], 'K s^2'),
        ('final temperature', summary['final_temperature_c'], 'degC'),
        ('final frequency', summary['final_frequency_hz'], 'Hz'),
        ('energy', summary['energy_kwh'], 'kWh'),
        ('power total variation', summary['total_variation'], 'W'),
        ('samples at a limit', summary['saturated_samples'], ''),
        ('highest temperature', summary['max_temperature_c'], 'degC'),
        ('trips', summary['trips'], ''),
        ('limiter trips', len(summary['limiter_trips']), ''),
    ])
    if summary.get('scenario'):
        def num(v, fmt='{:.1f}'):
            return 'none' if v is None else fmt.format(v)
        print(f"scenario {summary['scenario']}: operating modes "
              + ', '.join(f"{m['operating_mode']} at {m['t_s']:g} s"
                          for m in summary['operating_modes']))
        print_table([
            ('coldest sensed point after the shutdown began', num(summary['coldest_min_c'], '{:.2f}'),
             'degC'),
            ('protection + margin', f"{summary['protection_c']:g} + {summary['margin_k']:g}",
             'degC + K'),
            ('no-touch time when the flow reached 0', num(summary['no_touch_time_s'], '{:.0f}'),
             's'),
            ('  the model with the heating off', num(summary['no_touch_time_model_s'], '{:.0f}'),
             's'),
            ('preheat ready at', num(summary['preheat_ready_s'], '{:.0f}'), 's'),
            ('energy holding the setpoint throughout', num(summary.get('energy_maintain_kwh')),
             'kWh'),
            ('energy balance error of the line model',
             num(summary['energy_balance_error_pct'], '{:.2g}'), '%'),
        ])
    for ch in summary['mode_changes']:
        print(f"t = {ch['t_s']:8.1f} s  mode {ch['mode']:<10} {ch['reason']}")
    return 0
