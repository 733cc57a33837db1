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

Output directory: ``experiment_bag/``, ``model.yaml``, ``params.yaml`` (the
``/**/ladrc_controller:`` and ``/**/frequency_commander:`` sections, for
``./skintrace up --arg config:=params.yaml`` or ``ros2 param load``),
``verify_bag/``, ``report.json``, ``logs/``. The model and the parameter
file are written (temporary name, then renamed) only when every stage
succeeded; a failed run leaves the bag and the logs and exits 2 with one line
naming the problem.
"""

import json
import math
import os
import sys
import time

import numpy as np
import yaml

from . import CliError
from .output import print_json, print_table

STAGES = ('experiment', 'identify', 'tune', 'verify')


def add_arguments(parser):
    parser.add_argument('--plant-model', default='paper',
                        help="the simulated pipe: preset ('paper', 'physical') or model .yaml")
    parser.add_argument('--disturbance', choices=('none', 'input'), default='none',
                        help="D(z) = 1 + 0.5 z^-1 at the plant input ('input') or none")
    parser.add_argument('--noise-c', type=float, default=0.0,
                        help='measurement noise std of the simulated pipe [K]')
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
    parser.add_argument('--json', action='store_true', help='summary as a JSON line (last line)')


# --- graph runs --------------------------------------------------------------------
def run_graph(launch, largs, record_dir, log_dir, expectations, end_execs, timeout_s,
              temperature_subscribers=2, progress=None, timings=None):
    """Start a launch file's nodes, release the plant, wait until one of ``end_execs``
    exits; stop everything (the recorder last). Returns (exit codes, failure or None).
    ``timings`` (a dict), when given, receives the wall time [s] of the start-up (processes
    started until the graph is discovered and the plant released: ``startup_s``), of the
    run (``run_s``) and of the stop (``stop_s``)."""
    from ..graph import graph_ready, missing_endpoints
    from ..launch_file import resolve_launch_path
    from ..runner import ProcessGroup
    from .up import Monitor, build_specs
    specs, info = build_specs(resolve_launch_path(launch), largs, 1, record_dir)
    env = dict(os.environ)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.setdefault('FASTDDS_BUILTIN_TRANSPORTS', 'UDPv4')
    env['PYTHONUNBUFFERED'] = '1'
    group = ProcessGroup(specs, env, log_dir)
    mon = Monitor(info)
    exp = dict(expectations)
    pubs, subs = exp.get('pipe/state', (1, 0))
    exp['pipe/state'] = (pubs, subs + 1)   # the monitor's own subscription
    failure = None
    t0 = time.monotonic()
    t_run = t_found = None
    try:
        group.start()
        deadline = t0 + 60.0
        while not graph_ready(mon.node, exp):
            if time.monotonic() > deadline:
                raise TimeoutError('graph not discovered within 60 s: '
                                   + '; '.join(missing_endpoints(mon.node, exp)))
            dead = group.poll()
            if dead:
                raise RuntimeError(f'{dead[0].spec.label} exited with code {dead[0].returncode} '
                                   f'during start-up: ' + group.tail(dead[0], 3))
            mon.spin()
        t_found = time.monotonic()
        client = mon.param_client('/pipe_plant')
        res = client.set({'min_temperature_subscribers': temperature_subscribers})
        if not res['min_temperature_subscribers'][0]:
            raise RuntimeError(res['min_temperature_subscribers'][1])
        res = client.set({'paused': False})
        if not res['paused'][0]:
            raise RuntimeError(f'pipe_plant refused paused:=false: {res["paused"][1]}')
        t_run = time.monotonic()
        ended = False
        while not ended:
            mon.spin(0.02)
            for p in group.poll():
                if p.spec.executable in end_execs and p.returncode == 0:
                    ended = True
                else:
                    failure = (f'{p.spec.label} exited with code {p.returncode}: '
                               + group.tail(p, 3))
                    ended = True
            if time.monotonic() - t0 > timeout_s:
                failure = f'wall-clock timeout of {timeout_s:g} s reached'
                ended = True
            if progress and mon.circuits[0]['states']:
                progress(len(mon.circuits[0]['states']))
    except (TimeoutError, RuntimeError) as exc:
        failure = str(exc)
    finally:
        t_stop = time.monotonic()
        codes = group.stop(timeout_s=10.0)
        mon.close()
        if timings is not None:
            t_run = t_stop if t_run is None else t_run
            timings.update(startup_s=t_run - t0, run_s=t_stop - t_run,
                           stop_s=time.monotonic() - t_stop)
            if t_found is not None:
                # of the start-up: processes started until the monitor saw every endpoint,
                # then the plant's two parameter calls (min_temperature_subscribers, paused)
                timings.update(discovery_s=t_found - t0, release_s=t_run - t_found)
    return codes, failure


# --- the bag ---------------------------------------------------------------------
def read_samples(bag_dir):
    """The verification bag's arrays through the one bag layer
    (:func:`skintrace_bringup.bag.samples.read_bag`).

    Returns dict with ``y`` (measured temperature at t_k), ``f`` and ``p``
    (frequency and power delivered over [t_k, t_k+h)), ``true`` (the plant's
    ground-truth temperature from /pipe/state, NaN where missing), ``flow``,
    ``h`` and ``t``.
    """
    from ..bag.samples import read_bag
    if not os.path.isdir(bag_dir):
        raise CliError(f'no bag at {bag_dir}')
    try:
        bd = read_bag(bag_dir)
    except ValueError as exc:
        raise CliError(f'cannot read the bag {bag_dir}: {exc}') from None
    n = bd.n_samples
    nan = np.full(n, np.nan)
    if bd.true_temperature_c is None:
        raise CliError(f'the bag {bag_dir} has no plant state (/pipe/state)')
    return {'y': np.asarray(bd.temperature_c, dtype=float),
            'f': np.asarray(bd.frequency_hz, dtype=float),
            'p': nan if bd.power_w is None else np.asarray(bd.power_w, dtype=float),
            'true': bd.true_temperature_c, 'flow': bd.flow_velocity_m_s,
            'h': float(bd.sample_period_s), 't': np.asarray(bd.time_s, dtype=float)}


def identification_samples(bag_dir):
    """The experiment's arrays through the one bag layer (:func:`skintrace_bringup.bag.samples.read_bag`):
    y from /pipe/temperature, f from /heating/frequency (the exciter's command, which the
    converter applies unclipped: the exciter stays inside [0, f_max]), P = the delivered
    power of /pipe/state."""
    from ..bag.samples import read_bag
    try:
        bd = read_bag(bag_dir)
    except ValueError as exc:
        raise CliError(f'cannot read the experiment bag {bag_dir}: {exc}') from None
    if bd.power_w is None:
        raise CliError(f'the experiment bag {bag_dir} has no delivered power (/pipe/state)')
    if bd.held_commands:
        # the bag layer holds the last command over a sample without one: for the
        # identification that would be an input never applied
        raise CliError(f'the experiment bag {bag_dir} lacks {bd.held_commands} of the '
                       'exciter\'s frequency commands (recorder behind): not identified')
    n = bd.n_samples
    f = np.append(np.asarray(bd.frequency_hz, dtype=float)[:n], np.nan)[:n]
    p = np.append(np.asarray(bd.power_w, dtype=float)[:n], np.nan)[:n]
    return {'y': np.asarray(bd.temperature_c, dtype=float), 'f': f, 'p': p,
            'h': float(bd.sample_period_s), 't': np.asarray(bd.time_s, dtype=float)}


# --- identification ----------------------------------------------------------------
def fit_static_curve(f, p, f_max_hz):
    """:func:`skintrace_control.identification.static_curve.fit_static_curve`, errors as CliError."""
    from skintrace_control.identification.static_curve import fit_static_curve as fit
    try:
        return fit(f, p, f_max_hz)
    except ValueError as exc:
        raise CliError(str(exc)) from None


def identify_from_bag(data, f_max_hz, d_max=20):
    """Identify the plant from the experiment's samples; returns (result, k0, curve, note)."""
    from skintrace_control.identification import identify
    y, f, p, h = data['y'], data['f'], data['p'], data['h']
    n = y.size
    if n < 40:
        raise CliError(f'the experiment is too short for identification: {n} samples (< 40)')
    # the last sample's command is not applied yet
    f, p = f[:n - 1], p[:n - 1]
    if not (np.all(np.isfinite(f)) and np.all(np.isfinite(p))):
        raise CliError('the bag lacks the delivered power (/pipe/state) of some samples')
    if np.ptp(y) < 1.0:
        raise CliError(f'the plant does not respond: the temperature moved by {np.ptp(y):.2f} K '
                       'over the experiment (disconnected sensor or heater?)')
    k0, curve, note = fit_static_curve(f, p, f_max_hz)
    d_range = (0, min(d_max, n // 4))
    # 'standard' PSO settings: the paper's (c1 = c2 = 0.15) stalled on a slow plant with D(z)
    # (d = 14 at J = 5424 against d = 10 at J = 51 found by 'standard' and by least squares)
    kwargs = dict(power_w=p, scale='measured-power', power_input='measured', method='pso',
                  pso='standard',
                  window=n - 1, warmup=0, d_range=d_range, sample_period_s=h, seed=0,
                  name='commissioned')
    res = identify(f, y, ambient_c=float(y[0]), **kwargs)
    # the rest temperature: the samples before any input could have acted
    amb = float(np.mean(y[:max(1, min(res.d + 1, 3))]))
    res = identify(f, y, ambient_c=amb, **kwargs)
    if res.d >= d_range[1]:
        raise CliError(f'the identified delay d = {res.d} samples is at the edge of the search '
                       f'range {d_range[0]}..{d_range[1]}: the experiment cannot resolve it')
    gain = res.dc_gain_k_per_w
    if not (gain > 1e-9 and math.isfinite(gain)):
        raise CliError(f'the plant does not respond: identified static gain {gain:.3g} K/W')
    return res, k0, curve, note


def write_model(path, res, k0, curve, note):
    from skintrace_plant.presets import HammersteinPreset
    pre = HammersteinPreset('commissioned', k0, res.a1, res.b1, res.d,
                            sample_period_s=res.sample_period_s, ambient_c=res.ambient_c,
                            source=f'commissioned: {note}', power_curve=curve)
    doc = {'model': pre.to_dict(), 'identification': res.to_dict()}
    doc['identification']['static_curve'] = note
    _atomic_yaml(path, doc)
    return pre


def _atomic_yaml(path, doc):
    tmp = path + '.tmp'
    with open(tmp, 'w', encoding='utf-8') as fh:
        yaml.safe_dump(doc, fh, sort_keys=False)
    os.replace(tmp, path)


def params_doc(cfg, model_path, setpoint_c, f_max_hz, h, ambient_c=None):
    """The commissioned controller and commander as a ROS 2 parameter file (``ambient_c``:
    the identified rest temperature, for the model reference's fresh start)."""
    amb = cfg.reference_ambient_c if ambient_c is None else ambient_c
    return {
        '/**/ladrc_controller': {'ros__parameters': {
            # 'fast' on a model file is the Smith-predictor LADRC with that model as its
            # predictor; the searched gains below replace the named ones
            'use_sim_time': True, 'controller_type': 'ladrc', 'tuning': 'fast',
            # the converter is the authority on the applied power (restarts from its
            # reports); the observer is told the commander's power whenever the converter
            # applied the command as asked (ConverterLink.observer_power_w), so a static
            # curve error is a plant gain error the ESO absorbs, not a power limit (with
            # the metered power the physical pipe at 0.3 m/s held 73.8 C against 80 C).
            # 'converter', not 'auto': this pipe was identified from its converter's
            # reports, so one exists, and the controller waits for it. With 'auto' a
            # controller that had not yet discovered the converter's heating/applied
            # publisher started on the commander's echo; when the publisher then appeared
            # after the first sample the link dropped and the controller restarted one
            # sample into the step, bypassing the setpoint prefilter (bench d8-slow under
            # load: 8.05 % overshoot and a 2.56 % dip against 0.71 % / 0.69 %)
            'converter_feedback': 'converter',
            'plant_preset': model_path, 'sample_period_s': float(h), 'f_max_hz': float(f_max_hz),
            'setpoint_c': float(setpoint_c), 'order': int(cfg.order),
            'dead_time_handling': cfg.dead_time_handling, 'delay_samples': int(cfg.delay_samples),
            'omega_c': float(cfg.omega_c), 'omega_o': float(cfg.omega_o), 'b0': float(cfg.b0),
            'setpoint_lead': float(cfg.setpoint_lead),
            'setpoint_filter_s': float(cfg.setpoint_filter_s),
            # the model reference (planned trajectory, feedforward, check of the plan)
            'reference_tau1_s': float(cfg.reference_tau1_s),
            'reference_tau2_s': float(cfg.reference_tau2_s),
            'reference_partial_fraction': float(cfg.reference_partial_fraction),
            'reference_check_samples': int(cfg.reference_check_samples),
            'reference_peak_ratio': float(cfg.reference_peak_ratio),
            'reference_ambient_c': float(amb) if amb is not None else -300.0,
            'power_min_w': float(cfg.power_min_w), 'power_max_w': float(cfg.power_max_w)}},
        '/**/frequency_commander': {'ros__parameters': {
            'use_sim_time': True, 'plant_preset': model_path, 'sample_period_s': float(h),
            'f_max_hz': float(f_max_hz), 'inverse': 'model', 'slew_rate_hz_per_s': 0.0}},
    }


def plant_params(args, h, f_max_hz, extra=None):
    from skintrace_plant.presets import get_preset
    preset = args.plant_model
    if preset.endswith(('.yaml', '.yml')):
        preset = os.path.abspath(preset)
    pre = get_preset(preset)
    v = args.velocity_m_s if args.velocity_m_s else pre.nominal_velocity_m_s
    p = {'preset': preset, 'sample_period_s': h, 'flow_velocity_m_s': float(v),
         'disturbance': args.disturbance, 'noise_std_c': float(args.noise_c),
         'noise_seed': int(args.seed), 'f_max_hz': f_max_hz, 'mode': 'lockstep',
         'command_timeout_s': 5.0, 'republish_period_s': 0.5}
    p.update(extra or {})
    return p, float(v)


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


# --- metrics -----------------------------------------------------------------------
def step_report(t, y, setpoint_c, y0):
    from skintrace_control import metrics as M
    from skintrace_control.commission_tuning import undershoot_pct
    return {'settling_time_s': M.settling_time_s(t, y, setpoint_c, initial=y0),
            'overshoot_pct': M.overshoot_pct(y, setpoint_c, initial=y0),
            'undershoot_pct': undershoot_pct(y, setpoint_c, y0),
            'iae': M.iae(t, y, setpoint_c),
            'final_temperature_c': float(y[-1])}


def load_report(t, y, setpoint_c, k_load, step_k):
    seg = y[k_load:]
    band = 0.02 * step_k
    out = np.flatnonzero(np.abs(seg - setpoint_c) > band)
    return {'max_deviation_k': float(np.max(np.abs(seg - setpoint_c))),
            'iae': float(np.sum(np.abs(seg - setpoint_c)) * (t[1] - t[0])),
            'recovery_time_s': (float((out[-1] + 1) * (t[1] - t[0])) if out.size else 0.0)
            if not out.size or out[-1] + 1 < seg.size else None}


def _progress(stage, text=''):
    if sys.stderr.isatty():
        sys.stderr.write(f'\rskintrace commission: {stage:<12} {text:<40}')
        sys.stderr.flush()


# --- the command -------------------------------------------------------------------
def run(args):
    t_start = time.monotonic()
    h, f_max = 10.0, 300.0
    setpoint = float(args.setpoint_c)
    tmax = float(args.max_temperature_c) if args.max_temperature_c is not None else setpoint + 10.0
    for name, v in (('--setpoint-c', setpoint), ('--max-temperature-c', tmax),
                    ('--noise-c', args.noise_c)):
        if not math.isfinite(v):
            raise CliError(f'{name} must be finite, got {v}')
    if tmax <= setpoint:
        raise CliError(f'--max-temperature-c ({tmax:g}) must be above --setpoint-c ({setpoint:g})')
    if args.noise_c < 0:
        raise CliError(f'--noise-c must be >= 0, got {args.noise_c}')
    out = os.path.abspath(args.out or os.path.join('runs', time.strftime('commission-%Y%m%d-%H%M%S')))
    if os.path.exists(out) and os.listdir(out):
        raise CliError(f'--out {out} exists and is not empty; choose a new directory')
    os.makedirs(out, exist_ok=True)
    logs = os.path.join(out, 'logs')
    try:
        pp, v0 = plant_params(args, h, f_max)
    except ValueError as exc:
        raise CliError(str(exc)) from None

    # the baselines' search runs in a second process (below); it starts now, so that its
    # interpreter and imports (scipy.optimize) are ready when the tuning begins
    if args.no_baselines:
        return _experiment_and_tuning(args, t_start, h, f_max, setpoint, tmax, out, logs, pp,
                                      v0, None)
    import multiprocessing
    pool = multiprocessing.get_context('spawn').Pool(1)
    try:
        pool.apply_async(_warm_baseline_process)
        return _experiment_and_tuning(args, t_start, h, f_max, setpoint, tmax, out, logs, pp,
                                      v0, pool)
    finally:
        pool.terminate()   # done (or failed): no baseline search left running
        pool.join()


def _warm_baseline_process():
    """The imports of the baselines' search, in the pool's process before it is needed."""
    import scipy.optimize  # noqa: F401
    from skintrace_control import commission_tuning  # noqa: F401


def _experiment_and_tuning(args, t_start, h, f_max, setpoint, tmax, out, logs, pp, v0, pool):
    """Stages 1-3: the experiment graph, the identification, the tuning (then stages 4-5)."""
    # 1. the experiment through the graph
    _progress('experiment')
    exp_bag = os.path.join(out, 'experiment_bag')
    status_file = os.path.join(out, 'experiment_status.json')
    plant_cfg = os.path.join(out, 'experiment_plant.yaml')
    exc_cfg = os.path.join(out, 'experiment_exciter.yaml')
    _atomic_yaml(plant_cfg, {'/**/pipe_plant': {'ros__parameters': pp},
                             '/**/bag_recorder': {'ros__parameters': {'use_sim_time': True}}})
    _atomic_yaml(exc_cfg, {'/**/exciter': {'ros__parameters': {
        'use_sim_time': True, 'experiment': args.experiment, 'sample_period_s': h,
        'f_max_hz': f_max, 'setpoint_c': setpoint, 'max_temperature_c': tmax,
        'max_samples': int(args.max_samples), 'seed': int(args.seed),
        'status_file': status_file}}})
    t_exp = time.monotonic()
    exp_timing = {}
    codes, failure = run_graph(
        'commission.launch.yaml',
        {'plant_config': plant_cfg, 'exciter_config': exc_cfg,
         'duration_s': repr(float(args.max_samples) * h)},
        exp_bag, os.path.join(logs, 'experiment'),
        {'pipe/temperature': (1, 2), 'heating/frequency': (1, 2), 'pipe/state': (1, 1)},
        ('exciter', 'pipe_plant'), args.timeout_s,
        progress=lambda n: _progress('experiment', f'{n} samples'), timings=exp_timing)
    wall_experiment = time.monotonic() - t_exp
    status = None
    if os.path.exists(status_file):
        with open(status_file, encoding='utf-8') as fh:
            status = json.load(fh)
    if failure:
        raise CliError(f'experiment failed: {failure} (bag kept in {exp_bag})')
    if status and status.get('phase') == 'aborted':
        raise CliError(f'experiment aborted: {status["reason"]} (bag kept in {exp_bag})')
    data = identification_samples(exp_bag)
    exp_max = float(np.nanmax(data['y']))

    # 2. identification from the graph's bag
    _progress('identify')
    t_identify = time.monotonic()
    try:
        res, k0, curve, note = identify_from_bag(data, f_max)
    except ValueError as exc:
        raise CliError(f'identification failed: {exc}') from None
    from skintrace_plant.thermal import DiscreteFOPDT
    model = DiscreteFOPDT(res.a1, res.b1, res.d, h)

    # 3. tuning on the identified model
    _progress('tune')
    from skintrace_plant.presets import HammersteinPreset
    pre = HammersteinPreset('commissioned', k0, res.a1, res.b1, res.d, sample_period_s=h,
                            ambient_c=res.ambient_c, power_curve=curve)
    nl = pre.nonlinearity(f_max)
    pmin, pmax = float(nl.power_w(0.0)), float(nl.max_power_w)
    rise = setpoint - res.ambient_c
    if rise <= 0:
        raise CliError(f'the setpoint {setpoint:g} C is not above the rest temperature '
                       f'{res.ambient_c:.2f} C')
    if pmax * model.gain_k_per_w < rise:
        raise CliError(f'the identified pipe cannot reach {setpoint:g} C: at f_max it holds '
                       f'{res.ambient_c + pmax * model.gain_k_per_w:.1f} C')
    from skintrace_control import commission_tuning as ct
    t_tune = time.monotonic()
    wall_identify = t_tune - t_identify
    # the baselines (the PID search) run in the second process beside the LADRC search and
    # the verification graph: only the LADRC is needed before the verification
    fut = None if pool is None else pool.apply_async(ct.baselines,
                                                     (model, rise, pmin, pmax, args.seed))
    cmp_ = ct.commissioned_ladrc(model, rise, pmin, pmax, seed=args.seed)
    wall_tune = time.monotonic() - t_tune
    return _verify_and_report(args, out, logs, h, f_max, setpoint, tmax, data, exp_max, res,
                              k0, curve, note, model, rise, pmin, pmax, v0, ct, cmp_, fut,
                              wall_experiment, wall_tune, status, t_start,
                              dict(experiment=exp_timing, identify_s=wall_identify))


def _verify_and_report(args, out, logs, h, f_max, setpoint, tmax, data, exp_max, res, k0, curve,
                       note, model, rise, pmin, pmax, v0, ct, cmp_, fut, wall_experiment,
                       wall_tune, status, t_start, breakdown):
    """Stages 4 and 5: the verification graph, the files, the summary (after the tuning)."""
    lad = cmp_['ladrc']['config']

    # the model and parameter files (atomic, only now that identification and tuning worked)
    model_path = os.path.join(out, 'model.yaml')
    params_path = os.path.join(out, 'params.yaml')
    write_model(model_path, res, k0, curve, note)
    pdoc = params_doc(lad, model_path, setpoint, f_max, h, ambient_c=res.ambient_c)

    # 4. verification through the graph: setpoint step, then a flow step
    _progress('verify')
    n_sp = max(60, ct.horizon_samples(model))
    n_load = n_sp
    v1 = 0.8 if v0 < 0.8 else 0.5
    vp, _ = plant_params(args, h, f_max, {'velocity_step_times_s': [n_sp * h],
                                          'velocity_step_values_m_s': [v1]})
    vp['noise_seed'] = int(args.seed) + 1
    verify_cfg = os.path.join(out, 'verify_config.yaml')
    _atomic_yaml(verify_cfg, {'/**/pipe_plant': {'ros__parameters': vp}, **pdoc,
                              '/**/bag_recorder': {'ros__parameters': {'use_sim_time': True}}})
    from ..graph import circuit_expectations
    ver_bag = os.path.join(out, 'verify_bag')
    ver_timing = {}
    t_verify = time.monotonic()
    codes, failure = run_graph('paper.launch.yaml',
                               {'config': verify_cfg, 'duration_s': repr((n_sp + n_load) * h)},
                               ver_bag, os.path.join(logs, 'verify'),
                               circuit_expectations(recording=True), ('pipe_plant',),
                               args.timeout_s,
                               progress=lambda n: _progress('verify', f'{n} samples'),
                               timings=ver_timing)
    wall_verify = time.monotonic() - t_verify
    if failure:
        raise CliError(f'verification failed: {failure}')
    vd = read_samples(ver_bag)
    if vd['true'].size < n_sp + 1 or not np.all(np.isfinite(vd['true'][:n_sp])):
        raise CliError(f'verification bag incomplete: {vd["true"].size} samples')
    t = vd['t']
    y_true = vd['true']
    y0 = float(y_true[0])
    verification = step_report(t[:n_sp], y_true[:n_sp], setpoint, y0)
    verification['load'] = load_report(t, y_true, setpoint, n_sp, setpoint - y0)
    verification['load']['flow_step_m_s'] = [v0, v1]
    verification['samples'] = int(y_true.size)
    yp, _ = ct.simulate_model(ct.controller_from_config(lad), model, rise, n_sp, pmin, pmax)
    predicted = step_report(t[:n_sp], yp + res.ambient_c, setpoint, res.ambient_c)

    t_wait = time.monotonic()
    if fut is not None:
        cmp_.update(fut.get())
    wall_baselines_wait = time.monotonic() - t_wait
    _atomic_yaml(params_path, pdoc)
    applied = None
    if args.apply_live:
        applied = apply_live(args.apply_live, pdoc['/**/ladrc_controller']['ros__parameters'])
    baselines = {}
    for name, v in cmp_.items():
        det = v['details']
        baselines[name] = {'objective': v['objective'],
                           'iae_setpoint': det['nominal']['iae'], 'iae_load': det['load_iae'],
                           'settling_time_s': det['nominal']['settling_time_s'],
                           'overshoot_pct': det['nominal']['overshoot_pct'],
                           'undershoot_pct': det['nominal']['undershoot_pct'],
                           'worst_box_settling_time_s': det['worst_settling_time_s'],
                           'worst_box_overshoot_pct': det['worst_overshoot_pct'],
                           'config': v['config'].describe(),
                           'search': v['search']}
    summary = {
        'model': {'k0_w_per_hz2': k0, 'a1': res.a1, 'b1': res.b1, 'd': int(res.d),
                  'product_k0_b1': k0 * res.b1, 'sample_period_s': h,
                  'static_gain_k_per_w': model.gain_k_per_w,
                  'static_gain_k_per_hz2': k0 * model.gain_k_per_w,
                  'ambient_c': res.ambient_c, 'rmse_k': res.rmse, 'static_curve': note,
                  'power_curve': curve or {'type': 'quadratic', 'k0_w_per_hz2': k0}},
        'experiment': args.experiment,
        'experiment_s': float(data['y'].size * h),
        'experiment_samples': int(data['y'].size),
        'experiment_max_temperature_c': exp_max,
        'max_temperature_c': tmax,
        'experiment_design': status,
        'params_file': params_path,
        'model_file': model_path,
        'controller': lad.describe(),
        'tuning_objective': cmp_['ladrc']['objective'],
        'baselines': baselines,
        'verification': verification,
        'predicted': predicted,
        'floor_s': ct.floor_s(model),
        'bag': os.path.join(out, 'experiment_bag'),
        'verify_bag': ver_bag,
        'wall_experiment_s': wall_experiment,
        'wall_tune_s': wall_tune,
        'wall_baselines_wait_s': wall_baselines_wait,
        'wall_verify_s': wall_verify,
        # where the time went: each graph's start-up (processes started until discovered
        # and the plant released), run and stop; identification
        'wall_breakdown_s': dict(breakdown, verify=ver_timing),
        'applied_live': applied,
        'wall_s': time.monotonic() - t_start,
    }
    with open(os.path.join(out, 'report.json'), 'w', encoding='utf-8') as fh:
        json.dump(summary, fh, indent=1, default=str)
    if sys.stderr.isatty():
        sys.stderr.write('\n')
    if args.json:
        print_json(summary)
    else:
        m = summary['model']
        print_table([
            ('model a1 / b1 / d', f"{m['a1']:.4f} / {m['b1']:.4g} / {m['d']}", ''),
            ('static curve', note, ''),
            ('experiment', f"{summary['experiment_s']:.0f} s, max "
                           f"{exp_max:.2f} C (limit {tmax:g})", ''),
            ('settling (graph / predicted)', f"{verification['settling_time_s']} / "
                                             f"{predicted['settling_time_s']}", 's'),
            ('overshoot (graph / predicted)', f"{verification['overshoot_pct']:.2f} / "
                                              f"{predicted['overshoot_pct']:.2f}", '%'),
            ('undershoot (graph)', f"{verification['undershoot_pct']:.2f}", '%'),
            ('params file', params_path, ''),
            ('wall time', f"{summary['wall_s']:.1f}", 's'),
        ])
    return 0
