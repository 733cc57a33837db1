"""``skintrace up``: run a launch description as separate node processes,
supervise them, and summarise the run.

Each node runs as its own process (``--ros-args`` for parameters and remaps);
with ``--container`` (or ``--arg container:=true``) every node of every circuit
runs in one ``node_container`` process instead (:mod:`skintrace_bringup.container`).
The plants start paused; once the whole graph is discovered (every expected
publisher and subscriber seen) the runner sets ``paused:=false`` through the
standard parameter service, so no subscriber (recorder included) misses the
first sample. The run ends when every process marked ``on_exit: shutdown`` (the
plants; the player of a what-if replay) has ended (exit 0 when they reached
``duration_s``), when a node not marked ``respawn`` dies (the rest are stopped,
exit 1), or on Ctrl-C; a node marked ``respawn`` (controller, commander, recorder)
that dies is started again after its ``respawn_delay``, as ``ros2 launch`` does, and
the run goes on. With
``--json`` the last line is a summary (keys: ``final_temperature_c``,
``settling_time_s``, ``final_frequency_hz``, ``bag``, ...).
"""

import math
import os
import signal
import sys
import time

from ..field_run import FieldExtension
from ..graph_session import (GraphSession, build_specs, default_dds_profile, graph_env,
                             respawn_notice)
from ..launch_file import resolve_launch_path
from ..opcua_up import OpcUaExtension
from ..scenario_up import ScenarioExtension
from .output import print_json, print_table

_CLI_T0 = time.monotonic()   # when the verb's module was imported (the phases' origin)


def add_arguments(parser):
    parser.add_argument('--launch', default='paper.launch.yaml',
                        help='YAML launch file (path, or name in skintrace_bringup/launch)')
    parser.add_argument('--duration-s', type=float, default=None,
                        help='sim time to run [s] (launch argument duration_s; 0 or 0.0: '
                             'until stopped with Ctrl-C)')
    parser.add_argument('--record', metavar='DIR', default=None,
                        help='record a rosbag2 MCAP bag into DIR')
    parser.add_argument('--circuits', type=int, default=1,
                        help='run N copies of the graph under /circuit_<i> (as node '
                             'processes, 4 or more a circuit: at most 64 DDS participants '
                             'discover each other on one host; many circuits: --container)')
    parser.add_argument('--mode', choices=('lockstep', 'realtime'), default=None,
                        help='lockstep: the plant waits for each command and runs flat out '
                             '(deterministic, the default of paper.launch.yaml); realtime: the '
                             'plant steps on a wall-clock timer (launch argument mode)')
    parser.add_argument('--real-time-factor', type=float, default=None, metavar='X',
                        help='sim seconds per wall second in realtime mode (launch argument '
                             'real_time_factor); implies --mode realtime, refused with '
                             '--mode lockstep')
    parser.add_argument('--arg', action='append', default=[], metavar='NAME:=VALUE',
                        help='launch argument (repeatable)')
    parser.add_argument('--log-dir', default=None, help='node logs (default: runs/logs/<time>)')
    parser.add_argument('--timeout-s', type=float, default=None,
                        help='wall-clock deadline for the whole run [s]')
    parser.add_argument('--ready-timeout-s', type=float, default=60.0,
                        help='wall-clock deadline for graph discovery [s]')
    parser.add_argument('--foxglove', nargs='?', type=int, const=8765, default=None,
                        metavar='PORT',
                        help='live view and tuning from the Foxglove app or Lichtblick on '
                             'ws://127.0.0.1:PORT (default 8765; circuit i of --circuits N on '
                             'PORT + i - 1); needs websockets')
    parser.add_argument('--container', action='store_true',
                        help='run every node of every circuit in one process, each circuit '
                             'on an executor (thread) of its own (node_container; same names, '
                             'topics, parameters and services; a fault stops only its own '
                             'circuit)')
    parser.add_argument('--json', action='store_true', help='summary as a JSON line')
    parser.add_argument('--csv', metavar='FILE', default=None,
                        help='per-sample ground truth of circuit 1 (from /pipe/state) as CSV')
    for ext in EXTENSIONS:
        ext.add_arguments(parser)


def parse_launch_args(items):
    out = {}
    for item in items:
        if ':=' not in item:
            raise ValueError(f'--arg takes NAME:=VALUE, got {item!r}')
        k, v = item.split(':=', 1)
        out[k.strip()] = v
    return out


def summarise(data, h):
    """Metrics of one circuit from the monitor's PlantState/ControllerState records."""
    import numpy as np
    from skintrace_control import metrics as m
    steps = sorted(data['states'])
    if not steps:
        # no plant (the what-if replay): the samples the controller answered are the
        # run's steps (its ControllerState per answered sample)
        last = data['last_freq']
        out = {'steps': len(data['ctrl']), 'power_commands': data['powers'],
               'final_frequency_hz': last.frequency_hz if last is not None else None}
        out.update(outcome(data))
        return out
    st = np.array([data['states'][k][:5] for k in steps], dtype=float)
    t = st[:, 0] * 1e-9
    true_c, freq, power = st[:, 1], st[:, 3], st[:, 4]
    sp = np.array([data['ctrl'].get(int(round(x)), (math.nan, ''))[0] for x in st[:, 0]])
    if np.all(np.isnan(sp)):
        # no ControllerState arrived: there is no setpoint to score against, so the
        # setpoint-relative numbers are absent (null) and the summary says why
        out = m.step_metrics(t, true_c, float(true_c[-1]), power_w=power, frequency_hz=freq)
        for key in ('settling_time_s', 'overshoot_pct', 'final_error_c'):
            if key in out:
                out[key] = None
        out['iae'] = out['itae'] = None
        out['setpoint_unknown'] = ('no ControllerState received: settling time, overshoot, '
                                   'final error, IAE and ITAE need the setpoint and are null')
    else:
        # samples whose ControllerState is missing take the mean of the known setpoints
        sp = np.where(np.isnan(sp), np.nanmean(sp), sp)
        out = m.step_metrics(t, true_c, float(sp[0]), power_w=power, frequency_hz=freq)
        out['iae'] = m.iae(t, true_c, sp)
        out['itae'] = m.itae(t, true_c, sp)
    known = sp[~np.isnan(sp)]
    out.update(outcome(data))
    out.update({
        'steps': len(steps),
        'complete': steps == list(range(steps[0], steps[0] + len(steps))),
        'final_temperature_c': float(true_c[-1]),
        'final_measured_c': float(st[-1, 2]),
        'final_frequency_hz': float(freq[-1]),
        'setpoint_c': float(known[-1]) if known.size else None,
        'command_timeouts': int(sum(1 for k in steps if data['states'][k][5])),
        'sim_time_s': float(t[-1] + h),
    })
    return out


#: The alarms of ControllerState, by the index of its flag in the monitor's records.
ALARMS = (('low_temperature', 2), ('high_temperature', 3), ('sensor_failure', 4))


def outcome(data):
    """What the supervision did in one circuit, from the monitor's records (stamp order).

    Returns
    -------
    dict
        ``trips`` (times the trip latched), ``limiter_trips`` (times the independent
        limiter tripped, as the controller saw it) and ``limiter_causes`` (their
        causes), ``alarms`` (alarm -> times it was raised),
        ``max_temperature_c`` (highest true pipe temperature, None without PlantState),
        ``lost_samples`` (steps missing between the first and the last PlantState) and
        ``last_sample_answered`` (the controller answered the run's last sample: it is
        in the loop at the end, also after a restart; None without PlantState).
    """
    ctrl = [data['ctrl'][t] for t in sorted(data['ctrl'])]
    trips = 0
    raised = {name: 0 for name, _ in ALARMS}
    before = None
    limiter_trips, causes, limiter_was = 0, [], False
    for rec in ctrl:
        limiter = bool(rec[6]) if len(rec) > 6 else False
        if limiter and not limiter_was:
            limiter_trips += 1
            causes.append(str(rec[7]) if len(rec) > 7 else '')
        limiter_was = limiter
        flags = tuple(bool(rec[i]) if len(rec) > i else False for i in range(2, 6))
        was = before or (False,) * 4
        trips += flags[3] and not was[3]
        for name, i in ALARMS:
            raised[name] += flags[i - 2] and not was[i - 2]
        before = flags
    steps = sorted(data['states'])
    states = data['states']
    out = {'trips': int(trips), 'limiter_trips': limiter_trips, 'limiter_causes': causes,
           'alarms': {k: int(v) for k, v in raised.items()},
           'max_temperature_c': (float(max(states[k][1] for k in steps)) if steps else None),
           'lost_samples': (int(steps[-1] - steps[0] + 1 - len(steps)) if steps else 0),
           'last_sample_answered': None}
    if steps:
        out['last_sample_answered'] = int(round(states[steps[-1]][0])) in data['ctrl']
    return out


def _loop_rate(data):
    n, span = len(data['states']), _loop_wall([data])
    return (n - 1) / span if n > 1 and span else None


def _loop_wall(circuits):
    firsts = [c['first_state_wall'] for c in circuits if 'first_state_wall' in c]
    lasts = [c['last_state_wall'] for c in circuits if 'last_state_wall' in c]
    return (max(lasts) - min(firsts)) if firsts and lasts else None


def write_csv(path, data):
    """Per-sample PlantState (and the controller's setpoint) of one circuit."""
    import csv
    with open(path, 'w', newline='', encoding='utf-8') as fh:
        w = csv.writer(fh)
        w.writerow(['step', 'time_s', 'true_c', 'measured_c', 'frequency_hz', 'applied_power_w',
                    'setpoint_c', 'command_timeout'])
        for k in sorted(data['states']):
            t_ns, true_c, meas, f, p, timeout = data['states'][k]
            sp = data['ctrl'].get(int(t_ns), (math.nan, ''))[0]
            w.writerow([k, repr(t_ns * 1e-9), repr(true_c), repr(meas), repr(f), repr(p),
                        repr(sp), int(timeout)])


def _status_line(mon, t0):
    parts = []
    for c in mon.circuits[:3]:
        if not c['states']:
            continue
        k = max(c['states'])
        s = c['states'][k]
        mode = next(reversed(c['ctrl'].values()))[1] if c['ctrl'] else '-'
        parts.append(f"{c['ns'] or '/'} t={s[0] * 1e-9:7.0f}s T={s[1]:6.2f}C "
                     f"P={s[4] / 1000:6.2f}kW f={s[3]:6.1f}Hz {mode}")
    return f'\r[{time.monotonic() - t0:6.1f}s] ' + ' | '.join(parts) + '   '


def run(args):
    summary, circuits, interrupted = execute(args)
    first = circuits[0] if circuits else {}
    if args.json:
        print_json(summary)
    else:
        rows = [
            ('final temperature', first.get('final_temperature_c'), 'degC'),
            ('settling time (2%)', first.get('settling_time_s'), 's'),
            ('overshoot', first.get('overshoot_pct'), '%'),
            ('IAE', first.get('iae'), 'K s'),
            ('final frequency', first.get('final_frequency_hz'), 'Hz'),
            ('energy', first.get('energy_kwh'), 'kWh'),
            ('highest temperature', summary['max_temperature_c'], 'degC'),
            ('trips', summary['trips'], ''),
            ('limiter trips', summary['limiter_trips'], ''),
            ('alarms raised', ', '.join(f'{k} {v}' for k, v in summary['alarms'].items()
                                        if v) or 'none', ''),
            ('restarts', ', '.join(f'{k} {v}' for k, v in summary['restarts'].items())
             or 'none', ''),
            ('steps', summary['steps'], ''),
            ('steps per wall second', summary['steps_per_s'], '1/s'),
            ('bag', summary['bag'], ''),
            ('logs', summary['logs'], ''),
        ]
        for ext in EXTENSIONS:
            rows += list(ext.table_rows(summary))
        print_table(rows)
        for k, v in summary['exit_codes'].items():
            print(f'exit code {k}: {v}')
    if summary['error']:
        print(f"skintrace up: {summary['error']}", file=sys.stderr)
    for problem in summary['problems']:
        print(f'skintrace up: not ok: {problem}', file=sys.stderr)
    code = 130 if interrupted else (0 if summary['ok'] else 1)
    if summary['teardown_overran']:
        # the monitor's DDS teardown still blocks in its thread; the interpreter's own
        # rclpy shutdown at exit would wait for it: end here, the summary written
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    return code


class UpExtension:
    """A hook into ``up``: more arguments, more processes, a summary section.

    Subclass it and add an instance to :data:`EXTENSIONS`; every method is optional.
    """

    def add_arguments(self, parser):
        """Add this extension's command-line arguments."""

    def launch_args(self, args, launch_path, largs):
        """Change the launch arguments ``largs`` (name -> text) in place before the
        launch file is read."""

    def configure_specs(self, args, specs, info):
        """Change the launch file's node specs in place (parameters) before any starts;
        ValueError (one line) refuses the run."""

    def extra_specs(self, args, info):
        """More processes (NodeSpec) to start beside the launch file's nodes."""
        return []

    def attach(self, args, session):
        """Before the graph starts: add ``session.tick_hooks`` / ``exit_hooks``."""

    def summary(self, args, session):
        """After the stop: keys merged into the summary (e.g. ``{'field': {...}}``)."""
        return {}

    def table_rows(self, summary):
        """Rows ``(name, value, unit)`` for the summary table (without ``--json``)."""
        return []


#: The extensions ``up`` runs with, in order.
EXTENSIONS = [FieldExtension(), OpcUaExtension(), ScenarioExtension()]


def _launch_args(args):
    """The launch file and its arguments from ``up``'s flags (ValueError on a bad one)."""
    launch_path = resolve_launch_path(args.launch)
    largs = parse_launch_args(args.arg)
    if 'container' in largs:
        # the launch argument container:=true|false is --container (the runner's own:
        # it decides how the launch file's nodes are started, not which)
        value = largs.pop('container').strip().lower()
        if value not in ('true', 'false', '1', '0'):
            raise ValueError(f'container takes true or false, got {value!r}')
        args.container = getattr(args, 'container', False) or value in ('true', '1')
    if args.duration_s is not None:
        if not (math.isfinite(args.duration_s) and args.duration_s >= 0):
            raise ValueError(f'--duration-s must be >= 0 (0: until stopped), got {args.duration_s}')
        largs['duration_s'] = repr(float(args.duration_s))
    if args.real_time_factor is not None:
        if args.mode == 'lockstep':
            raise ValueError('--real-time-factor applies to --mode realtime; lockstep runs '
                             'flat out (drop one of them)')
        if not (math.isfinite(args.real_time_factor) and args.real_time_factor > 0):
            raise ValueError(f'--real-time-factor must be > 0, got {args.real_time_factor}')
        args.mode = 'realtime'
        largs['real_time_factor'] = repr(float(args.real_time_factor))
    if args.mode:
        largs['mode'] = args.mode
    for ext in EXTENSIONS:
        adjust = getattr(ext, 'launch_args', None)
        if adjust is not None:
            adjust(args, launch_path, largs)
    if args.foxglove is not None:
        if not 0 < args.foxglove < 65536:
            raise ValueError(f'--foxglove takes a port 1..65535, got {args.foxglove}')
        largs['foxglove'] = 'true'
        largs['foxglove_port'] = str(args.foxglove)
    return launch_path, largs


def _prepare_record_dir(record):
    if record and os.path.exists(record) and os.listdir(record):
        raise ValueError(f'--record {record!r} exists and is not empty; choose a new directory')
    if record:
        os.makedirs(os.path.dirname(os.path.abspath(record)) or '.', exist_ok=True)


def _session(args, specs, info, log_dir):
    """The graph session of this run (the container of ``--container`` included)."""
    for ext in EXTENSIONS:
        configure = getattr(ext, 'configure_specs', None)
        if configure is not None:
            configure(args, specs, info)
    for ext in EXTENSIONS:
        specs = specs + list(ext.extra_specs(args, info))
    container = None
    if getattr(args, 'container', False):
        from ..containerize import containerize
        specs, container = containerize(specs, log_dir)
    env = graph_env()
    default_dds_profile(env)
    session = GraphSession(specs, info, log_dir, env=env, container=container,
                           on_respawn=respawn_notice)
    session.failed_circuits = {}
    if container is None and len(info) > 1:
        # process mode isolates circuits as the container does: a node that dies (and
        # is not respawned) stops its own circuit, the others run on
        session.exit_hooks.append(isolate_circuit)
    for ext in EXTENSIONS:
        ext.attach(args, session)
    return session


def isolate_circuit(session, proc):
    """Exit hook of a multi-circuit run in process mode: a died node of circuit NS (not
    respawning, not a plant's normal end) stops every other node of NS (SIGINT, no
    respawn) and is booked in ``session.failed_circuits``; True: the exit is taken and
    the other circuits run on. A node outside any circuit is not taken."""
    ns = proc.spec.namespace.strip('/')
    if not ns or proc.respawning or 'released' not in session.marks:
        return False           # outside a circuit, respawning, or still starting: as before
    if ns in session.failed_circuits:
        return True            # the rest of a circuit already being stopped
    if proc in session.finite and proc.returncode == 0:
        return False           # the plant's normal end
    session.failed_circuits[ns] = session.describe_exit(proc)
    print(f'skintrace up: circuit {ns} stopped: {proc.spec.label} exited with code '
          f'{proc.returncode}; the other circuits run on', file=sys.stderr, flush=True)
    for p in session.group.procs:
        if p.spec.namespace.strip('/') == ns and p is not proc:
            p.spec.respawn = False
            p.respawn_at = None
            if p.popen.poll() is None:
                p.popen.send_signal(signal.SIGINT)
    return True


class _StopSignals:
    """SIGINT and SIGTERM handled explicitly, as ros2 launch does: a runner started with
    SIGINT ignored (a background job of a non-interactive shell inherits SIG_IGN, and
    Python then installs no handler of its own) still stops its nodes on SIGINT.
    The first signal ends the run (KeyboardInterrupt); any later one is noted, and
    does not break off the orderly stop (whose own escalation bounds it), as a second
    Ctrl-C under ros2 launch."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self):
        self.stopping = False
        self.old = {}

    def _on_signal(self, signum, frame):
        if self.stopping:
            print(f'skintrace: {signal.Signals(signum).name} again while stopping: the '
                  'nodes are being stopped (SIGINT, then SIGTERM, then SIGKILL)',
                  file=sys.stderr, flush=True)
            return
        self.stopping = True
        raise KeyboardInterrupt

    def __enter__(self):
        self.old = {s: signal.getsignal(s) for s in self.SIGNALS}
        for s in self.SIGNALS:
            signal.signal(s, self._on_signal)
        return self

    def __exit__(self, *exc):
        for s, hnd in self.old.items():
            signal.signal(s, hnd)
        return False


def _status_hook(t0):
    """A tick hook that rewrites the status line on a terminal every 0.2 s."""
    last = [0.0]

    def tick(session):
        if time.monotonic() - last[0] > 0.2:
            sys.stderr.write(_status_line(session.monitor, t0))
            sys.stderr.flush()
            last[0] = time.monotonic()
    return tick


def _run_graph(args, session):
    """Start, wait until ready, release, run until done, drain, stop. Returns
    (failure text or None, interrupted, ready wall time [s], run wall time [s])."""
    tty = sys.stderr.isatty()
    failure, interrupted, t_ready, t_run = None, False, None, None
    with _StopSignals() as signals:
        try:
            session.start()
            session.wait_ready(args.ready_timeout_s, what='--ready-timeout-s')
            t_ready = session.marks['discovered'] - session.marks['start']
            session.release()
            if tty:
                session.tick_hooks.append(_status_hook(session.marks['start']))
            failure = session.run_until_done(args.timeout_s)
            t_run = session.marks['finished'] - session.marks['released']
            session.drain_in_flight()
        except KeyboardInterrupt:
            interrupted = True
            t_ready = t_run = None
        except (TimeoutError, RuntimeError) as exc:
            t_ready = t_run = None
            if signals.stopping:
                # the signal's KeyboardInterrupt, raised while rclpy's C++ layer was
                # calling back into Python, arrives as pybind11's RuntimeError ("Unable
                # to convert call argument"): an interruption all the same
                interrupted = True
            else:
                failure = str(exc)
        finally:
            signals.stopping = True
            if tty:
                sys.stderr.write('\n')
            session.stop()
    return failure, interrupted, t_ready, t_run


#: The nodes with parameters an operator sets at run time: each keeps them in a store
#: (parameter_store) that a respawn restores.
RUN_TIME_TUNED = ('pipe_plant', 'ladrc_controller', 'frequency_commander')


def give_parameter_stores(specs, log_dir):
    """Give every run-time tuned node without one a ``parameter_store`` in
    ``LOG_DIR/parameters/`` (emptied first: a new run starts from its parameter files;
    only a respawn within the run restores)."""
    folder = os.path.abspath(os.path.join(log_dir, 'parameters'))
    for spec in specs:
        if spec.executable not in RUN_TIME_TUNED or 'parameter_store' in spec.params:
            continue
        path = os.path.join(folder, spec.label.replace('/', '__') + '.yaml')
        if os.path.exists(path):
            os.remove(path)
        spec.params['parameter_store'] = path


def execute(args):
    """Run the graph; returns (summary dict, per-circuit metrics, interrupted)."""
    launch_path, largs = _launch_args(args)
    specs, info = build_specs(launch_path, largs, args.circuits, args.record)
    _prepare_record_dir(args.record)
    log_dir = args.log_dir or os.path.join('runs', 'logs', time.strftime('%Y%m%d-%H%M%S'))
    give_parameter_stores(specs, log_dir)
    session = _session(args, specs, info, log_dir)
    failure, interrupted, t_ready, t_run = _run_graph(args, session)
    try:
        circuits = [summarise(c, session.sample_period_s) for c in session.circuits]
    finally:
        session.close()
    marks = {'cli_start': _CLI_T0, 'specs': session.marks.get('start')}
    marks.update((k, v) for k, v in session.marks.items() if k != 'start')
    marks['summarised'] = time.monotonic()
    timing = {'ready_s': t_ready, 'run_wall_s': t_run, 'phases_s': _phases(marks)}
    summary = _summary(args, launch_path, info, session, circuits, timing,
                       failure, interrupted, log_dir)
    for ext in EXTENSIONS:
        summary.update(ext.summary(args, session))
    return summary, circuits, interrupted


def _summary(args, launch_path, info, session, circuits, timing, failure, interrupted,
             log_dir):
    """The run's summary (the ``--json`` line) from the per-circuit metrics."""
    codes = session.codes
    mon = session.circuits
    bad = {k: v for k, v in codes.items() if v not in (0, None)}
    first = circuits[0] if circuits else {}
    steps = sum(c.get('steps', 0) for c in circuits)
    t_run = timing['run_wall_s']
    summary = {key: first.get(key) for key in (
        'final_temperature_c', 'settling_time_s', 'overshoot_pct', 'iae', 'energy_kwh',
        'final_frequency_hz', 'steady_state_frequency_hz', 'command_timeouts',
        'setpoint_unknown')}
    trips = sum(c.get('trips', 0) for c in circuits)
    limiter_trips = sum(c.get('limiter_trips', 0) for c in circuits)
    limiter_causes = sorted({x for c in circuits for x in c.get('limiter_causes', [])})
    lost = sum(c.get('lost_samples', 0) for c in circuits)
    alarms = {}
    for c in circuits:
        for k, v in (c.get('alarms') or {}).items():
            alarms[k] = alarms.get(k, 0) + v
    peaks = [c['max_temperature_c'] for c in circuits if c.get('max_temperature_c') is not None]
    # a node that died and was started again must be back in the loop at the end: the
    # controller answered the last sample (a restart on purpose, a fault campaign, is
    # reported in 'restarts' and is no failure by itself)
    restarted = session.group.restarts()
    unanswered = [info[i]['namespace'] or '/' for i, c in enumerate(circuits)
                  if restarted and not failure and c.get('last_sample_answered') is False]
    problems = []
    if trips:
        problems.append(f'{trips} over-temperature trip(s) latched')
    if limiter_trips:
        problems.append(f'{limiter_trips} trip(s) of the independent temperature limiter ('
                        + (', '.join(limiter_causes) or 'cause unknown') + ')')
    if lost:
        problems.append(f'{lost} sample(s) lost')
    if unanswered:
        problems.append('the controller did not answer the last sample in '
                        + ', '.join(unanswered) + ' (not back in the loop)')
    for ns, text in sorted(getattr(session, 'failed_circuits', {}).items()):
        problems.append(f'circuit {ns} stopped: ' + text.splitlines()[0])
    summary.update({
        'trips': trips,
        'limiter_trips': limiter_trips,
        'max_temperature_c': max(peaks) if peaks else None,
        'alarms': alarms,
        'lost_samples': lost,
        'problems': problems,
    })
    summary.update({
        'bag': os.path.abspath(args.record) if args.record else None,
        # every part of the recording: a respawned recorder goes on in DIR.1, DIR.2 ...
        'bag_parts': bag_parts(info) if args.record else [],
        'launch': launch_path,
        'config': (info[0]['args'].get('config') if info else None),
        'circuits': len(circuits),
        'steps': steps,
        'power_commands': sum(c['powers'] for c in mon),
        'ready_s': timing['ready_s'],
        'run_wall_s': t_run,
        'steps_per_s': (steps / t_run) if t_run else None,
        # the loop alone: first to last PlantState as published (no start-up, no
        # shutdown), circuit 1
        'loop_steps_per_s': _loop_rate(mon[0]) if mon else None,
        # all circuits: first PlantState of any to the last of any, as published
        'loop_wall_s': _loop_wall(mon) if mon else None,
        'container': session.container is not None,
        # the monitor's DDS teardown overran GraphSession.CLOSE_TIMEOUT_S (up then exits
        # without waiting for it)
        'teardown_overran': session.close_overran,
        # a staggered real-time release ended after the first plant's first sample was due
        'release_overlap': session.release_overlap,
        'exit_codes': codes,
        # wall time of each start-up/shutdown phase [s] (bench/bench_startup.py): from
        # the CLI module's import to each mark, in order
        'phases_s': timing['phases_s'],
        # {label: times started again} of the nodes that died and were respawned
        'restarts': session.group.restarts(),
        # {label: failed starts in a row} of the nodes whose starts kept failing before
        # they acted on a sample (respawned with a growing delay)
        'crash_looping': session.crash_looping(),
        'logs': os.path.abspath(log_dir),
        'ok': not failure and not bad and not interrupted and not problems,
        'error': failure,
    })
    if len(circuits) > 1:
        summary['per_circuit'] = [{'namespace': c['namespace'], **s} for c, s in zip(info, circuits)]
    if args.csv and mon:
        write_csv(args.csv, mon[0])
        summary['csv'] = os.path.abspath(args.csv)
    if args.record and summary['ok']:
        summary['plot'] = _plot_bag(args.record, info)
    return summary


def bag_parts(info):
    """The bag directories a run recorded into, per circuit in order: each circuit's
    record dir and the ``.1``, ``.2`` ... a respawned recorder went on in."""
    out = []
    for c in info:
        d = c.get('bag')
        if not d:
            continue
        d = os.path.abspath(d.rstrip('/'))
        if os.path.isdir(d):
            out.append(d)
        n = 1
        while os.path.isdir(f'{d}.{n}'):
            out.append(f'{d}.{n}')
            n += 1
    return out


def _phases(marks):
    """Durations [s] between consecutive marks ``{name: monotonic time}`` (insertion
    order), each under the name of the mark that ends it."""
    out, prev = {}, None
    for name, t in marks.items():
        if prev is not None:
            out[name] = t - prev
        prev = t
    return out


def _plot_bag(bag_dir, info):
    """The bag's plot (temperature, power, frequency), drawn from the bag itself."""
    import argparse
    import contextlib
    import io
    from . import bag as bag_cli
    out = []
    for c in info:
        d = c['bag']
        if d and os.path.isdir(d):
            png = os.path.join(os.path.dirname(d.rstrip('/')) or '.',
                               os.path.basename(d.rstrip('/')) + '.png')
            try:
                with contextlib.redirect_stdout(io.StringIO()):
                    bag_cli.run(argparse.Namespace(action='plot', bag=d, out=png))
                out.append(png)
            except Exception as exc:  # noqa: BLE001 - a plot never fails the run
                print(f'skintrace up: could not plot {d}: {exc}', file=sys.stderr)
    return out[0] if len(out) == 1 else (out or None)
