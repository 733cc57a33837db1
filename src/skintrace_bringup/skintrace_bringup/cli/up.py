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

from ..launch_file import LaunchError, load, resolve_launch_path
from ..parameters import check_specs
from ..runner import ProcessGroup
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
                        help='run N copies of the graph under /circuit_<i>')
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
                        help='run every node of every circuit in one process on one executor '
                             '(node_container; same names, topics, parameters and services; '
                             'a fault stops only its own circuit)')
    parser.add_argument('--json', action='store_true', help='summary as a JSON line')
    parser.add_argument('--csv', metavar='FILE', default=None,
                        help='per-sample ground truth of circuit 1 (from /pipe/state) as CSV')


def parse_launch_args(items):
    out = {}
    for item in items:
        if ':=' not in item:
            raise ValueError(f'--arg takes NAME:=VALUE, got {item!r}')
        k, v = item.split(':=', 1)
        out[k.strip()] = v
    return out


def circuit_namespaces(n):
    if n < 1 or n > 64:
        raise ValueError(f'--circuits must be between 1 and 64, got {n}')
    return [''] if n == 1 else [f'/circuit_{i}' for i in range(1, n + 1)]


def build_specs(launch_path, launch_args, circuits, record_dir):
    """Node specs for every circuit; returns (specs, per-circuit info)."""
    specs, info = [], []
    for i, ns in enumerate(circuit_namespaces(circuits)):
        args = dict(launch_args)
        args['start_paused'] = 'true'
        if 'foxglove_port' in args:
            args['foxglove_port'] = str(int(args['foxglove_port']) + i)
        if record_dir:
            args['record'] = 'true'
            args['record_dir'] = os.path.abspath(
                record_dir if not ns else os.path.join(record_dir, ns.strip('/')))
        nodes, resolved = load(launch_path, args)
        check_specs(nodes)   # loop-wide values agree (one line, before any node starts)
        for spec in nodes:
            if ns:
                spec.namespace = ns + spec.namespace
                spec.remaps.append(('/clock', ns + '/clock'))
            specs.append(spec)
        info.append({'namespace': ns, 'args': resolved,
                     'bag': args.get('record_dir') if record_dir else None,
                     'recording': any(s.executable == 'bag_recorder' for s in nodes)})
    return specs, info


class Monitor:
    """The runner's own node: readiness, start gate, data for the summary and status."""

    def __init__(self, circuits_info, watch_commands=False):
        import rclpy
        from skintrace_msgs.msg import ControllerState, FrequencyCommand, PlantState
        from skintrace_infra.qos import COMMAND_QOS
        from ..graph import STATE_READER_QOS as STATE_QOS
        self.rclpy = rclpy
        from rclpy.signals import SignalHandlerOptions
        self.ctx = rclpy.Context()
        # the runner handles SIGINT itself (KeyboardInterrupt: stop the nodes in order)
        rclpy.init(args=[], context=self.ctx, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(f'skintrace_up_{os.getpid()}', context=self.ctx)
        # the nodes' lean executor: the monitor takes two messages per sample and
        # circuit, on the CPUs the loop runs on (rclpy's executor cost it a multiple)
        # (SampleExecutor whatever SKINTRACE_EXECUTOR says for the nodes: during the run
        # the monitor takes what has arrived every RUN_PERIOD_S (:meth:`drain`), all of
        # it at once, instead of waking for every message: take_all)
        from skintrace_infra.executor import SampleExecutor
        self.ex = SampleExecutor(context=self.ctx, take_all=True)
        self.ex.add_node(self.node)
        self.circuits = []
        for c in circuits_info:
            ns = c['namespace']
            data = {'ns': ns, 'states': {}, 'ctrl': {}, 'last_freq': None, 'powers': 0,
                    'recording': c['recording']}

            def on_state(m, info, d=data):
                # the plant's publish time (DDS source timestamp, system clock): the
                # loop's own pace, whatever the monitor's delay in taking the message
                sent = info['source_timestamp'] * 1e-9
                d['first_state_wall'] = min(d.get('first_state_wall', sent), sent)
                d['last_state_wall'] = max(d.get('last_state_wall', sent), sent)
                d['states'][m.step] = (m.header.stamp.sec * 1e9 + m.header.stamp.nanosec,
                                       m.true_temperature_c, m.measured_temperature_c,
                                       m.frequency_hz, m.applied_power_w, m.command_timeout)

            def on_ctrl(m, d=data):
                t = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
                d['ctrl'][t] = (m.setpoint_c, m.mode)
                d['powers'] += 1   # the controller publishes its state with every request

            self.node.create_subscription(PlantState, f'{ns}/pipe/state', on_state, STATE_QOS)
            self.node.create_subscription(ControllerState, f'{ns}/ladrc_controller/state',
                                          on_ctrl, STATE_QOS)
            if watch_commands:
                # no plant (what-if replay): no PlantState, so the frequency answers are
                # watched directly. With a plant, PlantState carries frequency and power
                # and the monitor stays off the command topics (each reliable reader
                # costs the loop's publishers a delivery per sample).
                self.node.create_subscription(FrequencyCommand, f'{ns}/heating/frequency',
                                              lambda m, d=data: d.__setitem__('last_freq', m),
                                              COMMAND_QOS)
            self.circuits.append(data)

    def spin(self, timeout_s=0.05):
        self.ex.spin_once(timeout_sec=timeout_s)

    #: The monitor's pace while the loop runs [s]: it is a fourth process on the CPUs
    #: the loop's three run on, and woken per message (two per sample and circuit) it
    #: cost the loop more than its messages (BENCHMARKS.md, "Lockstep throughput").
    RUN_PERIOD_S = 0.01

    def drain(self):
        """Take every message that has arrived (the readers keep a deep history), then
        sleep until the next RUN_PERIOD_S."""
        t0 = time.monotonic()
        self.ex.spin_once(timeout_sec=0)
        time.sleep(max(0.0, self.RUN_PERIOD_S - (time.monotonic() - t0)))

    def ready(self):
        from ..graph import circuit_expectations, graph_ready
        return all(graph_ready(self.node, self._expect(c), c['ns'] or '/') for c in self.circuits)

    def missing(self):
        from ..graph import missing_endpoints
        out = []
        for c in self.circuits:
            out += missing_endpoints(self.node, self._expect(c), c['ns'] or '/')
        return out

    @staticmethod
    def _expect(c):
        from ..graph import circuit_expectations
        exp = circuit_expectations(recording=c['recording'])
        # the monitor itself subscribes to the plant's state
        for topic in ('pipe/state', 'ladrc_controller/state'):
            pubs, subs = exp[topic]
            exp[topic] = (pubs, subs + 1)
        return exp

    def param_client(self, target):
        from ..graph import ParamClient
        return ParamClient(self.node, self.ex, target, timeout_s=20.0)

    def close(self):
        self.ex.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.ctx)


def summarise(data, h):
    """Metrics of one circuit from the monitor's PlantState/ControllerState records."""
    import numpy as np
    from skintrace_control import metrics as m
    steps = sorted(data['states'])
    if not steps:
        last = data['last_freq']
        return {'steps': 0, 'power_commands': data['powers'],
                'final_frequency_hz': last.frequency_hz if last is not None else None}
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
        print_table([
            ('final temperature', first.get('final_temperature_c'), 'degC'),
            ('settling time (2%)', first.get('settling_time_s'), 's'),
            ('overshoot', first.get('overshoot_pct'), '%'),
            ('IAE', first.get('iae'), 'K s'),
            ('final frequency', first.get('final_frequency_hz'), 'Hz'),
            ('energy', first.get('energy_kwh'), 'kWh'),
            ('steps', summary['steps'], ''),
            ('steps per wall second', summary['steps_per_s'], '1/s'),
            ('bag', summary['bag'], ''),
            ('logs', summary['logs'], ''),
        ])
        for k, v in summary['exit_codes'].items():
            print(f'exit code {k}: {v}')
    if summary['error']:
        print(f"skintrace up: {summary['error']}", file=sys.stderr)
    if interrupted:
        return 130
    return 0 if summary['ok'] else 1


def _respawn_notice(proc):
    """True (and one line on stderr) when ``proc`` died and is due to be respawned."""
    if not proc.respawning:
        return False
    print(f'skintrace up: {proc.spec.label} exited with code {proc.returncode}; '
          f'respawning in {proc.spec.respawn_delay_s:g} s (respawn: true)',
          file=sys.stderr, flush=True)
    return True


def execute(args):
    """Run the graph; returns (summary dict, per-circuit metrics, interrupted)."""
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
    if args.foxglove is not None:
        if not 0 < args.foxglove < 65536:
            raise ValueError(f'--foxglove takes a port 1..65535, got {args.foxglove}')
        largs['foxglove'] = 'true'
        largs['foxglove_port'] = str(args.foxglove)
    specs, info = build_specs(launch_path, largs, args.circuits, args.record)
    if args.record and os.path.exists(args.record) and os.listdir(args.record):
        raise ValueError(f'--record {args.record!r} exists and is not empty; choose a new directory')
    if args.record:
        os.makedirs(os.path.dirname(os.path.abspath(args.record)) or '.', exist_ok=True)
    env = dict(os.environ)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.setdefault('FASTDDS_BUILTIN_TRANSPORTS', 'UDPv4')   # as scripts/env.sh
    _default_dds_profile(env)
    env['PYTHONUNBUFFERED'] = '1'
    log_dir = args.log_dir or os.path.join('runs', 'logs', time.strftime('%Y%m%d-%H%M%S'))
    container = None
    if getattr(args, 'container', False):
        from ..containerize import containerize
        specs, container = containerize(specs, log_dir)
    group = ProcessGroup(specs, env, log_dir)
    tty = sys.stderr.isatty()
    marks = {'cli_start': _CLI_T0}
    marks['specs'] = time.monotonic()
    mon = None
    t0 = time.monotonic()
    failure = None
    interrupted = False
    h = 10.0
    expected = None
    old_handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}

    # SIGINT and SIGTERM handled explicitly, as ros2 launch does: a runner started with
    # SIGINT ignored (a background job of a non-interactive shell inherits SIG_IGN, and
    # Python then installs no handler of its own) still stops its nodes on SIGINT.
    # The first signal ends the run; any later one is noted, and does not break off the
    # orderly stop (whose own escalation bounds it), as a second Ctrl-C under ros2 launch
    signals = {'stopping': False}

    def on_signal(signum, frame):
        if signals['stopping']:
            print(f'skintrace: {signal.Signals(signum).name} again while stopping: the '
                  'nodes are being stopped (SIGINT, then SIGTERM, then SIGKILL)',
                  file=sys.stderr, flush=True)
            return
        signals['stopping'] = True
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    try:
        group.start()
        marks['spawned'] = time.monotonic()
        # the monitor's rclpy start-up overlaps the nodes' (they start paused: it
        # misses nothing)
        mon = Monitor(info, watch_commands=not any(sp.executable == 'pipe_plant'
                                                   for sp in _all_specs(specs, container)))
        marks['monitor'] = time.monotonic()
        plants = [p for p in group.procs if p.spec.executable == 'pipe_plant'
                  or (container is not None and p.spec is container.spec
                      and container.has_plants)]
        # the processes whose exit ends the run: those marked on_exit: shutdown (as
        # under ros2 launch); in a file without any, the plants (duration reached) or,
        # in a graph without a plant (what-if replay), the bag players
        finite = [p for p in group.procs if getattr(p.spec, 'on_exit', None) == 'shutdown']
        finite = finite or plants or [p for p in group.procs if p.spec.executable == 'bag_player']
        if not finite:
            raise RuntimeError('the launch file has no node with on_exit: shutdown, no '
                               'pipe_plant and no bag_player: nothing would end the run')
        plant_names = [f"{c['namespace']}/pipe_plant" for c in info] if plants else []
        deadline = time.monotonic() + args.ready_timeout_s
        while plants and not mon.ready():
            if time.monotonic() > deadline:
                raise TimeoutError('graph not discovered within --ready-timeout-s: '
                                   + '; '.join(mon.missing()))
            dead = [p for p in group.poll() if not _respawn_notice(p)]
            if dead:
                p = dead[0]
                raise RuntimeError(f'{p.spec.label} exited with code {p.returncode} during start-up:\n'
                                   + group.tail(p))
            mon.spin()
        t_ready = time.monotonic() - t0
        marks['discovered'] = time.monotonic()
        for name in plant_names:
            client = mon.param_client(name)
            got = client.get(['sample_period_s', 'duration_s'])
            h = float(got['sample_period_s'])
            expected = int(round(float(got['duration_s']) / h)) if got['duration_s'] else None
            temp_subs = 1 + (1 if info[plant_names.index(name)]['recording'] else 0)
            # one request, applied in this order (set_parameters, not atomic): the
            # subscriber count first, then the release
            res = client.set({'min_temperature_subscribers': temp_subs, 'paused': False})
            if not res['min_temperature_subscribers'][0]:
                raise RuntimeError(f'{name}: {res["min_temperature_subscribers"][1]}')
            if not res['paused'][0]:
                raise RuntimeError(f'{name} refused paused:=false: {res["paused"][1]}')
        t_start = time.monotonic()
        marks['released'] = t_start
        last_status = 0.0
        while True:
            mon.drain()
            for p in group.poll():
                if p in finite and p.returncode == 0:
                    continue
                if _respawn_notice(p):
                    continue
                failure = (f'{p.spec.label} exited with code {p.returncode}; stopping the rest\n'
                           + group.tail(p))
                break
            if failure:
                break
            if all(p.returncode is not None for p in finite):
                break
            if args.timeout_s and time.monotonic() - t0 > args.timeout_s:
                failure = f'wall-clock timeout of {args.timeout_s:g} s reached'
                break
            if tty and time.monotonic() - last_status > 0.2:
                sys.stderr.write(_status_line(mon, t0))
                sys.stderr.flush()
                last_status = time.monotonic()
        t_run = time.monotonic() - t_start
        marks['finished'] = time.monotonic()
        # let the monitor drain what is in flight (deadline, not a fixed sleep)
        drain = time.monotonic() + (10.0 if plants else 1.0)
        while time.monotonic() < drain:
            mon.spin(0.02)
            if plants and all(c['states'] and len(c['states']) == max(c['states']) + 1 and
                   (expected is None or len(c['states']) >= expected) and
                   len(c['ctrl']) >= len(c['states']) for c in mon.circuits):
                break
    except KeyboardInterrupt:
        interrupted = True
        t_ready = t_run = None
    except (TimeoutError, RuntimeError) as exc:
        failure = str(exc)
        t_ready = t_run = None
    finally:
        signals['stopping'] = True
        if tty:
            sys.stderr.write('\n')
        marks['drained'] = time.monotonic()
        codes = group.stop()
        marks['stopped'] = time.monotonic()
        for s, hnd in old_handlers.items():
            signal.signal(s, hnd)
    if container is not None:
        codes = container.exit_codes(codes)
    try:
        circuits = [summarise(c, h) for c in mon.circuits] if mon is not None else []
    finally:
        if mon is not None:
            mon.close()
    marks['summarised'] = time.monotonic()
    bad = {k: v for k, v in codes.items() if v not in (0, None)}
    first = circuits[0] if circuits else {}
    steps = sum(c.get('steps', 0) for c in circuits)
    summary = {
        'final_temperature_c': first.get('final_temperature_c'),
        'settling_time_s': first.get('settling_time_s'),
        'overshoot_pct': first.get('overshoot_pct'),
        'iae': first.get('iae'),
        'energy_kwh': first.get('energy_kwh'),
        'final_frequency_hz': first.get('final_frequency_hz'),
        'steady_state_frequency_hz': first.get('steady_state_frequency_hz'),
        'command_timeouts': first.get('command_timeouts'),
        'setpoint_unknown': first.get('setpoint_unknown'),
        'bag': os.path.abspath(args.record) if args.record else None,
        'launch': launch_path,
        'config': (info[0]['args'].get('config') if info else None),
        'circuits': len(circuits),
        'steps': steps,
        'power_commands': sum(c['powers'] for c in mon.circuits) if mon else 0,
        'ready_s': t_ready,
        'run_wall_s': t_run,
        'steps_per_s': (steps / t_run) if t_run else None,
        # the loop alone: first to last PlantState as published (no start-up, no
        # shutdown), circuit 1
        'loop_steps_per_s': _loop_rate(mon.circuits[0]) if mon and mon.circuits else None,
        # all circuits: first PlantState of any to the last of any, as published
        'loop_wall_s': _loop_wall(mon.circuits) if mon else None,
        'container': container is not None,
        'exit_codes': codes,
        # wall time of each start-up/shutdown phase [s] (bench/bench_startup.py): from
        # the CLI module's import to each mark, in order
        'phases_s': _phases(marks),
        # {label: times started again} of the nodes that died and were respawned
        'restarts': group.restarts(),
        'logs': os.path.abspath(log_dir),
        'ok': not failure and not bad and not interrupted,
        'error': failure,
    }
    if len(circuits) > 1:
        summary['per_circuit'] = [{'namespace': c['namespace'], **s} for c, s in zip(info, circuits)]
    if args.csv and mon and mon.circuits:
        write_csv(args.csv, mon.circuits[0])
        summary['csv'] = os.path.abspath(args.csv)
    if args.record and summary['ok']:
        summary['plot'] = _plot_bag(args.record, info)
    return summary, circuits, interrupted


def _all_specs(specs, container):
    return list(specs) + (list(container.members) if container is not None else [])


def _default_dds_profile(env):
    """FASTRTPS_DEFAULT_PROFILES_FILE -> the installed config/fastdds.xml (a 50 ms
    heartbeat, see that file), unless set."""
    if 'FASTRTPS_DEFAULT_PROFILES_FILE' in env:
        return
    try:
        from ament_index_python.packages import get_package_share_directory
        path = os.path.join(get_package_share_directory('skintrace_bringup'), 'config',
                            'fastdds.xml')
    except Exception:  # noqa: BLE001 - without the profile Fast DDS keeps its defaults
        return
    if os.path.exists(path):
        env['FASTRTPS_DEFAULT_PROFILES_FILE'] = path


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
