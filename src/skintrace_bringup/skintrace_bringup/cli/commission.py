"""``skintrace commission``: commission an unknown pipe in one command.

1. **Experiment through the graph** (``commission.launch.yaml``): the plant
   node (the stand-in for the pipe: ``--plant-model``, ``--disturbance``,
   ``--noise-c``, ``--seed`` configure it and nothing else), the ``exciter``
   node in the controller's and commander's place
   (:mod:`skintrace_control.experiment`: a first step, then a multi-level
   signal or a conservative PI with a dither, the temperature kept below
   ``--max-temperature-c``), the bag recorder.
2. **Identification from that bag** (read with :mod:`skintrace_bringup.bag`):
   y from ``/pipe/temperature``, the frequency and power really delivered
   from ``/pipe/state`` (the converter's meter); the static curve is the square
   law ``k0 f^2`` when it fits the measured power to 1 %, else the parametric
   family ``p0 + c f^alpha`` (the JSON says which); the linear part (a1, b1,
   d) by the auxiliary-model criterion against the measured power, d
   enumerated explicitly.
3. **Tuning** (:mod:`skintrace_control.commission_tuning`): the LADRC search on
   the identified model, robust over gain x0.8..x1.25 and d +-1; the SIMC PI,
   the IMC Smith-predictor PI and a PID searched with the same objective and
   budget, for comparison.
4. **Verification through the graph** (``paper.launch.yaml`` with the
   commissioned parameters): a setpoint step, then a flow step 0.5 -> 0.8 m/s
   (0.8 -> 0.5 when the pipe already runs at 0.8), metrics from the recorded
   ``/pipe/state`` next to the identified model's prediction.

With ``--field PROFILE`` the experiment and the verification run through the field
bridges instead of the plant node (:mod:`skintrace_bringup.commission_field`:
``commission_field.launch.yaml``, then ``field.launch.yaml``), against the simulated
field device or the device at ``--host``; the delivered power is the drive's, from
``/heating/applied``; ``params.yaml`` is then a file ``up --launch field.launch.yaml``
takes alone (docs/commissioning.md, "Commissioning a real pipe").

The stages are :mod:`skintrace_bringup.commissioning`'s (experiment,
identify, tune, verify, report), passing one record; this module turns the
options into its settings, runs the baselines' process, shows the progress and
prints the summary.

Output directory: ``experiment_bag/``, ``model.yaml``, ``params.yaml`` (the
``/**/ladrc_controller:`` and ``/**/frequency_commander:`` sections, for
``./skintrace up --arg config:=params.yaml`` or ``ros2 param load``),
``verify_bag/``, ``report.json``, ``logs/``. The model and the parameter
file are written (temporary name, then renamed) only when every stage
succeeded; a failed run leaves the bag and the logs and exits 2 with one line
naming the problem.
"""

import os
import sys
import time

from . import CliError
from ..commission_field import DEFAULT_REAL_TIME_FACTOR
from ..commissioning import CommissionSettings, run_stages, start
from .output import print_json, print_table


def add_arguments(parser):
    parser.add_argument('--plant-model', default=None,
                        help="the simulated pipe: preset ('paper', 'physical') or model .yaml "
                             '(paper)')
    parser.add_argument('--disturbance', choices=('none', 'input'), default=None,
                        help="D(z) = 1 + 0.5 z^-1 at the plant input ('input': the same as "
                             "`simulate --disturbance paper` or `input`) or none (none)")
    parser.add_argument('--noise-c', type=float, default=None,
                        help='measurement noise std of the simulated pipe [K] (0; with '
                             "--field: each input's noise of the simulated device, its own "
                             '0.05 K by default)')
    parser.add_argument('--seed', type=int, default=0, help='noise and experiment seed')
    parser.add_argument('--velocity-m-s', type=float, default=None,
                        help='oil velocity of the simulated pipe [m/s] (preset nominal)')
    parser.add_argument('--setpoint-c', type=float, default=80.0, help='setpoint [degC] (80)')
    parser.add_argument('--max-temperature-c', type=float, default=None,
                        help='temperature limit of the experiment [degC] (setpoint + 10)')
    parser.add_argument('--experiment', choices=('open_loop', 'closed_loop'), default='open_loop')
    parser.add_argument('--max-samples', type=int, default=150,
                        help='length of the experiment [samples] (150)')
    parser.add_argument('--out', default=None, help='output directory (runs/commission-<time>)')
    parser.add_argument('--timeout-s', type=float, default=120.0,
                        help='wall-clock limit of each graph run [s]')
    parser.add_argument('--apply-live', metavar='NODE', default=None,
                        help='after verification, set the commissioned omega_c, omega_o, b0 '
                             '(and the setpoint prefilter) on '
                             'the running controller NODE (e.g. /ladrc_controller) on this '
                             'ROS_DOMAIN_ID; its retune is bumpless. Refused (nothing changed) '
                             'when its dead-time handling or delay differ')
    parser.add_argument('--no-baselines', action='store_true',
                        help='skip the baselines (SIMC PI, IMC Smith PI, the searched PID) '
                             'scored next to the commissioned LADRC: the PID search is half '
                             "of the tuning's CPU; the JSON's baselines then holds the "
                             'LADRC alone')
    parser.add_argument('--field', metavar='PROFILE', default=None,
                        help='commission through the field bridges (converter_bridge, '
                             'temperature_bridge) with this register profile (a shipped name: '
                             'generic, abb_drives; or a file): against the simulated field '
                             'device, or the device at --host')
    parser.add_argument('--host', default=None,
                        help='with --field: the Modbus TCP address of the real converter and '
                             'input module (default: the simulated device on 127.0.0.1); the '
                             'plant options are then refused')
    parser.add_argument('--port', type=int, default=None,
                        help='with --field: its TCP port (default: a free port for the '
                             'simulated device, 502 with --host)')
    parser.add_argument('--real-time-factor', type=float, default=None, metavar='R',
                        help='with --field: sim s per wall s of the simulated device (20); '
                             'with --host only 1 (a real pipe runs at 1x)')
    parser.add_argument('--field-config', metavar='FILE', default=None,
                        help="with --field: the parameter file whose converter_bridge, "
                             'temperature_bridge, frequency_commander and bag_recorder sections '
                             'the field graphs and the written params.yaml start from '
                             '(config/field.yaml)')
    parser.add_argument('--json', action='store_true', help='summary as a JSON line (last line)')


#: The options that configure the simulated pipe only (refused with --host).
PLANT_OPTIONS = (('plant_model', '--plant-model'), ('disturbance', '--disturbance'),
                 ('noise_c', '--noise-c'), ('velocity_m_s', '--velocity-m-s'))


def settings_from_args(args):
    """The run's :class:`~skintrace_bringup.commissioning.CommissionSettings`."""
    setpoint = float(args.setpoint_c)
    tmax = float(args.max_temperature_c) if args.max_temperature_c is not None else setpoint + 10.0
    out = os.path.abspath(args.out or os.path.join('runs', time.strftime('commission-%Y%m%d-%H%M%S')))
    field = getattr(args, 'field', None)
    host = getattr(args, 'host', None)
    if field is None:
        for name in ('host', 'port', 'real_time_factor', 'field_config'):
            if getattr(args, name, None) is not None:
                raise CliError(f"--{name.replace('_', '-')} applies to --field only")
    elif host is not None:
        given = [flag for key, flag in PLANT_OPTIONS if getattr(args, key) is not None]
        if given:
            raise CliError(f"{', '.join(given)}: the plant options configure the simulated "
                           'pipe, and --host names a real one: drop them')
    r = getattr(args, 'real_time_factor', None)
    if r is None:
        r = 1.0 if host is not None else DEFAULT_REAL_TIME_FACTOR
    noise = args.noise_c if args.noise_c is not None else (None if field else 0.0)
    return CommissionSettings(
        out_dir=out, plant_model=args.plant_model or 'paper',
        disturbance=args.disturbance or 'none',
        noise_c=noise, seed=args.seed, velocity_m_s=args.velocity_m_s,
        setpoint_c=setpoint, max_temperature_c=tmax, experiment=args.experiment,
        max_samples=args.max_samples, timeout_s=args.timeout_s,
        baselines=not args.no_baselines, field_profile=field, field_host=host,
        field_port=getattr(args, 'port', None), real_time_factor=float(r),
        field_config=(os.path.abspath(args.field_config)
                      if getattr(args, 'field_config', None) else None))


def apply_live(node_name, params):
    """Set the commissioned gains on a running controller; returns {name: value} applied."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from ..graph import ParamClient
    ctx = rclpy.Context()
    rclpy.init(args=[], context=ctx)
    node = rclpy.create_node(f'skintrace_commission_{os.getpid()}', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    try:
        client = ParamClient(node, ex, node_name, timeout_s=10.0)
        from skintrace_control.controller_params import LADRC_CONTROLLER, REFERENCE
        fixed = ('controller_type', 'dead_time_handling', 'delay_samples') + REFERENCE
        got = client.get(list(fixed))
        # a file without the model reference's entries means none (the schema's defaults)
        want = {k: params.get(k, LADRC_CONTROLLER.spec(k, 'ladrc').default) for k in fixed}
        for key in fixed:
            if got[key] != want[key]:
                raise CliError(f'--apply-live: {node_name} has {key} = {got[key]!r}, the '
                               f'commissioned controller {want[key]!r} (read-only): start it '
                               f'with the parameter file instead; nothing changed')
        values = {k: params[k] for k in ('b0', 'omega_o', 'omega_c', 'setpoint_lead',
                                         'setpoint_filter_s') if k in params}
        res = client.set(values)
        bad = {k: r for k, (ok, r) in res.items() if not ok}
        if bad:
            raise CliError(f'--apply-live: {node_name} refused {bad}')
        return values
    except TimeoutError as exc:
        raise CliError(f'--apply-live: {exc}') from None
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def _progress(stage, text=''):
    if sys.stderr.isatty():
        sys.stderr.write(f'\rskintrace commission: {stage:<12} {text:<40}')
        sys.stderr.flush()


# --- the command -------------------------------------------------------------------
#: a stage's name in the lines on standard error
STAGE_TITLES = {'experiment': 'experiment', 'identify': 'identification', 'tune': 'tuning',
                'verify': 'verification'}


def run(args):
    """The command under SIGINT and SIGTERM handled alike (as ``up``): either ends the
    run through KeyboardInterrupt, so the graph session in progress stops its nodes
    (within its bounded stop) and the baselines' process is terminated."""
    from .up import _StopSignals
    with _StopSignals():
        return _run(args)


def _run(args):
    from ..commission_verify import StageLog
    record = start(settings_from_args(args))
    # without --json: a line as each stage starts and ends, with its elapsed time
    stages = StageLog(enabled=not args.json)

    def on_stage(name, phase, elapsed_s):
        if name not in STAGE_TITLES:
            return
        if sys.stderr.isatty():
            sys.stderr.write('\r' + ' ' * 66 + '\r')   # the progress line, cleared
        if phase == 'start':
            stages.start(STAGE_TITLES[name])
            _progress(name)
        else:
            stages.end()

    def after_verify(r):
        if args.apply_live:
            r.applied_live = apply_live(
                args.apply_live, r.verification.params['/**/ladrc_controller']['ros__parameters'])

    kw = dict(on_stage=on_stage, progress=lambda name, n: _progress(name, f'{n} samples'),
              after_verify=after_verify)
    if not record.settings.baselines:
        summary = run_stages(record, None, **kw)
    else:
        # the baselines' search runs in a second process; it starts now, so that its
        # interpreter and imports (scipy.optimize) are ready when the tuning begins
        import multiprocessing
        pool = multiprocessing.get_context('spawn').Pool(1)
        try:
            pool.apply_async(_warm_baseline_process)
            summary = run_stages(record, pool, **kw)
        finally:
            pool.terminate()   # done (or failed): no baseline search left running
            pool.join()
    if sys.stderr.isatty():
        sys.stderr.write('\n')
    if args.json:
        print_json(summary)
    else:
        _print_summary(summary)
    return 0


def _warm_baseline_process():
    """The imports of the baselines' search, in the pool's process before it is needed."""
    import scipy.optimize  # noqa: F401
    from skintrace_control import commission_tuning  # noqa: F401


def _print_summary(summary):
    from ..commission_verify import ON_TRUE_PLANT
    m, ver, pred = summary['model'], summary['verification'], summary['predicted']
    vc, vi = summary['verification_clean'], summary['verification_inprocess']
    params = summary['params_file']
    print_table([
        ('model a1 / b1 / d', f"{m['a1']:.4f} / {m['b1']:.4g} / {m['d']}", ''),
        ('static curve', m['static_curve'], ''),
        ('experiment', f"{summary['experiment_s']:.0f} s, max "
                       f"{summary['experiment_max_temperature_c']:.2f} C (limit "
                       f"{summary['max_temperature_c']:g})", ''),
        ('settling (graph / predicted)', f"{ver['settling_time_s']} / "
                                         f"{pred['settling_time_s']}", 's'),
        ('overshoot (graph / predicted)', f"{ver['overshoot_pct']:.2f} / "
                                          f"{pred['overshoot_pct']:.2f}", '%'),
        ('undershoot (graph)', f"{ver['undershoot_pct']:.2f}", '%'),
        (f"in-process, noise 0 / {vi['noise_c']:g} K "
         f"({'true plant' if vc['on'] == ON_TRUE_PLANT else 'model'})",
         f"{vc['settling_time_s']} s, {vc['overshoot_pct']:.2f} % / "
         f"{vi['settling_time_s']} s, {vi['overshoot_pct']:.2f} %", ''),
        ('params file', min(os.path.relpath(params), params, key=len), ''),
    ] + ([('field', f"{summary['field']['profile']}, {summary['field']['device']}; power from "
                    f"{summary['power_source']}; no flow step", '')]
         if summary.get('field') else []) + [
        ('wall time', f"{summary['wall_s']:.1f}", 's'),
    ], width=100)
