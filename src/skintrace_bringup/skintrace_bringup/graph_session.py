"""One graph session: start a graph's node processes, wait until the graph is
discovered, release the plants, run until done, stop.

:class:`GraphSession` is the one place that sequence is written; ``skintrace up``,
``skintrace commission``, the fault campaign and the graph tests use it. It is a
context manager::

    with GraphSession(specs, info, log_dir) as s:   # processes and monitor started
        s.wait_ready(60.0)                          # every expected endpoint seen
        s.release()                                 # plants: paused:=false
        s.run_until_done(timeout_s=120.0)           # the finite processes have ended
    codes = s.codes                                 # stopped (the recorder last)

The plants start paused (``start_paused:=true``), so no subscriber misses the
first sample; releasing them through the standard parameter service is the
start gate. The session's own node, the :class:`Monitor`, takes every
``/pipe/state`` and controller state for the summary.

Hooks for what a caller adds: extra node specs are ordinary specs in ``specs``;
``tick_hooks`` (callables taking the session) run on every pass of the run loop;
``exit_hooks`` (callables taking the session and a died :class:`~.runner.Proc`,
returning True when they handled it) see a node's exit before the session
judges it; the :attr:`monitor`'s node can take more subscriptions once started.
"""

import os
import sys
import threading
import time

from .runner import ProcessGroup


#: DDS participants that can discover each other on one host under
#: ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST: the maxInitialPeersRange of the UDPv4
#: transport in config/fastdds.xml (the rmw's own is 32; there is no multicast, so two
#: participants whose host-wide indices are both beyond the range never meet).
LOCALHOST_PARTICIPANTS = 64


class GraphFailure(RuntimeError):
    """The graph could not run: the message is one reason (a node's exit with its
    log's tail, a discovery timeout, a refused release)."""


def circuit_namespaces(n):
    if n < 1 or n > 64:
        raise ValueError(f'--circuits must be between 1 and 64, got {n}')
    return [''] if n == 1 else [f'/circuit_{i}' for i in range(1, n + 1)]


def build_specs(launch_path, launch_args, circuits, record_dir):
    """Node specs for every circuit, the plants paused; returns (specs, per-circuit
    info: ``namespace``, ``args`` (the resolved launch arguments), ``bag``,
    ``recording``)."""
    from .launch_file import load
    from .parameters import check_specs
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


def graph_env(base=None):
    """The environment every node process of a graph gets: discovery on localhost
    only, Fast DDS on UDPv4 (as scripts/env.sh), unbuffered Python output."""
    env = dict(os.environ if base is None else base)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.setdefault('FASTDDS_BUILTIN_TRANSPORTS', 'UDPv4')
    env['PYTHONUNBUFFERED'] = '1'
    return env


def default_dds_profile(env):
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


class Monitor:
    """The session's own node: readiness, start gate, data for the summary and status.

    Parameters
    ----------
    circuits_info : list of dict
        Per circuit: ``namespace`` and ``recording`` (from ``build_specs``).
    watch_commands : bool
        Also take ``heating/frequency`` (a graph without a plant has no PlantState).
    domain_id : int or None
        ROS domain of the node (None: ``ROS_DOMAIN_ID``).
    watch : bool
        Take the per-sample states (False: a bare node, for a caller that reads the
        graph itself and wants no reader of its own on the loop's topics).
    """

    def __init__(self, circuits_info, watch_commands=False, domain_id=None, watch=True):
        import rclpy
        from rclpy.signals import SignalHandlerOptions
        from skintrace_infra.executor import SampleExecutor
        self.rclpy = rclpy
        self.ctx = rclpy.Context()
        # the runner handles SIGINT itself (KeyboardInterrupt: stop the nodes in order)
        kw = {} if domain_id is None else {'domain_id': int(domain_id)}
        rclpy.init(args=[], context=self.ctx, signal_handler_options=SignalHandlerOptions.NO,
                   **kw)
        self.node = rclpy.create_node(f'skintrace_up_{os.getpid()}', context=self.ctx)
        # the nodes' lean executor: the monitor takes two messages per sample and
        # circuit, on the CPUs the loop runs on (rclpy's executor cost it a multiple).
        # During the run it takes what has arrived every RUN_PERIOD_S (:meth:`drain`),
        # all of it at once (take_all), instead of waking for every message
        self.ex = SampleExecutor(context=self.ctx, take_all=True)
        self.ex.add_node(self.node)
        self.watch = watch
        self.circuits = [self._watch(c, watch_commands) if watch else self._record(c)
                         for c in circuits_info]

    @staticmethod
    def _record(c):
        return {'ns': c['namespace'], 'states': {}, 'ctrl': {}, 'modes': {}, 'last_freq': None,
                'powers': 0, 'recording': c['recording']}

    def _watch(self, c, watch_commands):
        from skintrace_msgs.msg import ControllerState, FrequencyCommand, PlantState
        from skintrace_infra.qos import COMMAND_QOS
        from .graph import STATE_READER_QOS as STATE_QOS
        ns = c['namespace']
        data = self._record(c)

        def on_state(m, info, d=data):
            d['state_seen'] = time.monotonic()   # when the loop last answered (acted)
            # the plant's publish time (DDS source timestamp, system clock): the
            # loop's own pace, whatever the monitor's delay in taking the message
            sent = info['source_timestamp'] * 1e-9
            d['first_state_wall'] = min(d.get('first_state_wall', sent), sent)
            d['last_state_wall'] = max(d.get('last_state_wall', sent), sent)
            d['states'][m.step] = (m.header.stamp.sec * 1e9 + m.header.stamp.nanosec,
                                   m.true_temperature_c, m.measured_temperature_c,
                                   m.frequency_hz, m.applied_power_w, m.command_timeout)

        def on_ctrl(m, d=data):
            d['ctrl_seen'] = time.monotonic()
            t = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
            # (setpoint, mode, then the alarms: low, high, sensor failure, trip latched;
            # then the independent limiter as the controller saw it: tripped, its cause)
            d['ctrl'][t] = (m.setpoint_c, m.mode, m.alarm_low_temperature,
                            m.alarm_high_temperature, m.alarm_sensor_failure,
                            m.trip_over_temperature, m.limiter_tripped, m.limiter_cause)
            # the operating mode's view (an operating scenario's summary)
            d['modes'][t] = (m.operating_mode, m.coldest_c, m.no_touch_time_s,
                             m.flow_velocity_m_s)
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
        return data

    #: Topics (relative to a circuit) the monitor itself subscribes to: each counts as
    #: one more subscriber in the graph's expectations.
    OWN_TOPICS = ('pipe/state', 'ladrc_controller/state')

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

    def expectations(self, c, base=None):
        """``base`` (default: :func:`~.graph.circuit_expectations` of the circuit)
        with the monitor's own subscriptions added."""
        from .graph import circuit_expectations
        exp = dict(base if base is not None else circuit_expectations(recording=c['recording']))
        for topic in (self.OWN_TOPICS if self.watch else ()):
            if topic in exp:
                pubs, subs = exp[topic]
                exp[topic] = (pubs, subs + 1)
        return exp

    def ready(self, base=None):
        from .graph import graph_ready
        return all(graph_ready(self.node, self.expectations(c, base), c['ns'] or '/')
                   for c in self.circuits)

    def missing(self, base=None):
        from .graph import missing_endpoints
        out = []
        for c in self.circuits:
            out += missing_endpoints(self.node, self.expectations(c, base), c['ns'] or '/')
        return out

    def param_client(self, target):
        from .graph import ParamClient
        return ParamClient(self.node, self.ex, target, timeout_s=20.0)

    def close(self):
        self.ex.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.ctx)


class GraphSession:
    """Start, wait until ready, release, run until done, stop: one graph run.

    Parameters
    ----------
    specs : list of NodeSpec
        The processes (with ``container``: the container's spec among them).
    circuits_info : list of dict
        Per circuit ``namespace``, ``recording`` (``build_specs``'s second result).
    log_dir : str
        One log file per process.
    env : dict or None
        The processes' environment (default: :func:`graph_env`).
    container : ContainerPlan or None
        The node container of ``up --container``.
    expectations : dict or None
        Per circuit, the least (publishers, subscribers) of each topic, the monitor's
        own subscriptions not counted (default: ``circuit_expectations``).
    finite : sequence of str or None
        Executables whose exit ends the run (default: those marked ``on_exit:
        shutdown``, else the plants, else the bag players).
    end_on_first : bool
        The run ends when the first of ``finite`` exits with 0 (else when all have).
    respawn_ok : bool
        A node marked ``respawn`` that dies is noted (``on_respawn``) and the run goes
        on; False: any exit but a finite one's with 0 fails the graph.
    tail_lines : int
        Lines of a died node's log quoted in the failure.
    compact : bool
        Failures on one line (node, code, log tail after ``': '``).
    domain_id : int or None
        The monitor's ROS domain (None: ``ROS_DOMAIN_ID``).
    on_respawn : callable or None
        ``on_respawn(proc)``, when a node marked ``respawn`` died and is due again.
    watch_commands : bool or None
        The monitor also takes the frequency commands (default: when no plant runs).
    cancelled : callable or None
        ``cancelled()`` true ends a wait with :class:`GraphFailure` (a caller's own
        stop request, e.g. from another thread).
    watch : bool
        The monitor takes the per-sample states (False: a bare node; no summary
        records, and nodes are never told to have acted).
    """

    def __init__(self, specs, circuits_info, log_dir, *, env=None, container=None,
                 expectations=None, finite=None, end_on_first=False, respawn_ok=True,
                 tail_lines=15, compact=False, domain_id=None, on_respawn=None,
                 watch_commands=None, cancelled=None, watch=True):
        self.specs = list(specs)
        self.info = list(circuits_info)
        self.log_dir = log_dir
        self.env = graph_env() if env is None else env
        self.container = container
        self.base_expectations = expectations
        self.end_on_first = end_on_first
        self.respawn_ok = respawn_ok
        self.tail_lines = tail_lines
        self.compact = compact
        self.domain_id = domain_id
        self.on_respawn = on_respawn
        self.cancelled = cancelled or (lambda: False)
        self.watch = watch
        all_execs = {s.executable for s in self.all_specs()}
        self.watch_commands = ('pipe_plant' not in all_execs if watch_commands is None
                               else watch_commands)
        self.group = ProcessGroup(self.specs, self.env, log_dir)
        self.monitor = None
        self.codes = None
        #: monotonic times of the session's steps (``start``, ``spawned``, ``monitor``,
        #: ``discovered``, ``released``, ``finished``, ``drained``, ``stopped``)
        self.marks = {}
        self.release_overlap = False   # release(): a staggered release ended late
        self.close_overran = False     # close(): the monitor's teardown overran its deadline
        #: sample period [s] and expected samples (None: open-ended) of the plants
        self.sample_period_s = 10.0
        self.expected_samples = None
        self.tick_hooks = []
        self.exit_hooks = []
        self._records = []
        self._finite_execs = tuple(finite) if finite else None

    # --- what the graph is -----------------------------------------------------
    def all_specs(self):
        """The process specs and, with a container, the nodes inside it."""
        extra = list(self.container.members) if self.container is not None else []
        return self.specs + extra

    @property
    def plants(self):
        """The processes that hold a plant (the container when it has one)."""
        c = self.container
        return [p for p in self.group.procs if p.spec.executable == 'pipe_plant'
                or (c is not None and p.spec is c.spec and c.has_plants)]

    @property
    def finite(self):
        """The processes whose exit ends the run."""
        procs = self.group.procs
        if self._finite_execs:
            return [p for p in procs if p.spec.executable in self._finite_execs]
        out = [p for p in procs if getattr(p.spec, 'on_exit', None) == 'shutdown']
        return out or self.plants or [p for p in procs if p.spec.executable == 'bag_player']

    @property
    def plant_names(self):
        return [f"{c['namespace']}/pipe_plant" for c in self.info] if self.plants else []

    # --- the steps -------------------------------------------------------------
    def __enter__(self):
        try:
            self.start()
        except BaseException:
            # a stop signal (KeyboardInterrupt) or a failure while starting: the
            # processes already started are stopped here, as __exit__ would
            self.__exit__(None, None, None)
            raise
        return self

    def __exit__(self, *exc):
        try:
            self.stop()
        finally:
            self.close()
        return False

    def start(self):
        """Start the processes, then the monitor (its rclpy start-up overlaps the
        nodes'; they start paused, so it misses nothing)."""
        self.marks['start'] = time.monotonic()
        participants = len(self.specs) + 1      # a process each, and the monitor
        if participants > LOCALHOST_PARTICIPANTS:
            raise GraphFailure(
                f'{participants} DDS participants ({len(self.specs)} node processes and the '
                f'runner) are more than the {LOCALHOST_PARTICIPANTS} that can discover each '
                'other on one host under ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST '
                '(config/fastdds.xml): run fewer circuits, or --container (one process)')
        from .shm import clean
        # the shared-memory files a killed run left (the rmw's own SHM transport): freed
        # before the new participants open theirs
        clean()
        self.group.start()
        self.marks['spawned'] = time.monotonic()
        self.monitor = Monitor(self.info, watch_commands=self.watch_commands,
                               domain_id=self.domain_id, watch=self.watch)
        self._records = self.monitor.circuits
        self.marks['monitor'] = time.monotonic()
        if not self.finite:
            raise GraphFailure('the launch file has no node with on_exit: shutdown, no '
                               'pipe_plant and no bag_player: nothing would end the run')
        return self

    def describe_exit(self, proc, phase=None):
        """One failure text for a died node: label, code, where, its log's tail (a node
        that cannot start: its own error line)."""
        if proc.cannot_start:
            text = (f'{proc.spec.label} exited with code {proc.returncode} before it ever '
                    f'ran (its configuration; not respawned): {self.group.error_line(proc)}')
            return text if self.compact else f'{text}\nits log: {proc.log_path}'
        tail = self.group.tail(proc, self.tail_lines)
        if phase == 'start-up':
            sep = ': ' if self.compact else ':\n'
            return f'{proc.spec.label} exited with code {proc.returncode} during start-up{sep}' + tail
        if self.compact:
            return f'{proc.spec.label} exited with code {proc.returncode}: ' + tail
        return f'{proc.spec.label} exited with code {proc.returncode}; stopping the rest\n' + tail

    def _exits(self):
        """Nodes that died since the last look and that no hook or respawn took."""
        out = []
        for p in self.group.poll():
            if any(hook(self, p) for hook in self.exit_hooks):
                continue
            if self.respawn_ok and p.respawning:
                if self.on_respawn is not None:
                    self.on_respawn(p)
                continue
            out.append(p)
        return out

    def wait_ready(self, timeout_s, what=None):
        """Spin until every expected endpoint is seen (a graph without a plant: at
        once). Raises :class:`GraphFailure` on a died node or after ``timeout_s``
        (``what`` names the limit in the message; default ``'<timeout_s> s'``)."""
        deadline = time.monotonic() + timeout_s
        base = self.base_expectations
        while self.plants and not self.monitor.ready(base):
            if time.monotonic() > deadline:
                what = what or f'{timeout_s:g} s'
                raise GraphFailure(self._crash_loops() + f'graph not discovered within {what}: '
                                   + '; '.join(self.monitor.missing(base)))
            dead = self._exits()
            if dead:
                raise GraphFailure(self.describe_exit(dead[0], 'start-up'))
            if self.cancelled():
                raise GraphFailure('stopped while waiting for graph discovery')
            self.monitor.spin()
        self.marks['discovered'] = time.monotonic()

    def _crash_loops(self):
        """'<node> is crash-looping (...); ' for every such node, or ''."""
        out = ''
        for p in self.group.procs:
            if p.crash_looping:
                code = p.returncode if p.returncode is not None else (p.history or [None])[-1]
                out += (f'{p.spec.label} is crash-looping ({p.failed_starts} starts in a row '
                        f'ended before it acted, last exit code {code}: '
                        f'{self.group.error_line(p)}); ')
        return out

    def crash_looping(self):
        """{label: failed starts in a row} of the nodes crash-looping now."""
        return {p.spec.label: p.failed_starts for p in self.group.procs if p.crash_looping}

    def note_acting(self):
        """Tell the process group which nodes have acted on a sample since their last
        start, from what the monitor received after it: the plant a PlantState, the
        controller a ControllerState, the commander both (the controller's request
        answered), any other process either."""
        for p in self.group.procs:
            if p.acted or p.returncode is not None:
                continue
            ns = p.spec.namespace.rstrip('/')
            circuits = [c for c in self._records if not c['ns'] or ns.startswith(c['ns'])]
            t0 = p.started_at
            state = any(c.get('state_seen', 0.0) > t0 for c in circuits)
            ctrl = any(c.get('ctrl_seen', 0.0) > t0 for c in circuits)
            exe = p.spec.executable
            acted = {'pipe_plant': state, 'ladrc_controller': ctrl,
                     'frequency_commander': state and ctrl}.get(exe, state or ctrl)
            if acted:
                self.group.note_acted(p)

    #: Wall seconds between the end of the subscribers' pass and the first plant's first
    #: sample in a staggered release, beyond the time the second pass is expected to take.
    RELEASE_MARGIN_S = 0.5

    def release(self, temperature_subscribers=None):
        """Every plant: read its sample period, duration and time mode, then set the
        subscribers of its temperature to wait for (default: the controller, and the
        recorder when recording), then ``paused:=false``.

        In real time with more than one plant the release is staggered: the second pass
        gives plant i ``start_delay_s`` such that its first sample comes at T0 + i x (its
        wall period) / N, T0 after the time the second pass is expected to take (its
        requests, timed in the first pass, at 1.5 times, plus :attr:`RELEASE_MARGIN_S`).
        No circuit then answers its first sample while the runner still releases others
        (in the node container their requests share the circuits' process), and the
        circuits' samples are spread over the period. :attr:`release_overlap`: the
        second pass ended after T0 (a first sample may have overlapped it)."""
        plans = []
        for i, name in enumerate(self.plant_names):
            client = self.monitor.param_client(name)
            got = client.get(['sample_period_s', 'duration_s', 'mode', 'real_time_factor'])
            self.sample_period_s = float(got['sample_period_s'])
            self.expected_samples = (int(round(float(got['duration_s']) / self.sample_period_s))
                                     if got['duration_s'] else None)
            subs = temperature_subscribers
            if subs is None:
                subs = 1 + (1 if self.info[i]['recording'] else 0)
            t = time.monotonic()
            res = client.set({'min_temperature_subscribers': subs})
            if not res['min_temperature_subscribers'][0]:
                raise GraphFailure(f'{name}: {res["min_temperature_subscribers"][1]}')
            wall_period_s = (self.sample_period_s / float(got['real_time_factor'])
                             if got['mode'] == 'realtime' else None)
            plans.append((name, client, wall_period_s, time.monotonic() - t))
        staggered = len(plans) > 1 and all(p[2] is not None for p in plans)
        t0 = time.monotonic() + 1.5 * sum(p[3] for p in plans) + self.RELEASE_MARGIN_S
        for i, (name, client, wall_period_s, _) in enumerate(plans):
            change = {'paused': False}
            if staggered:
                change = {'start_delay_s': max(t0 + i * wall_period_s / len(plans)
                                               - time.monotonic(), 0.0), 'paused': False}
            res = client.set(change)
            if not res['paused'][0]:
                raise GraphFailure(f'{name} refused paused:=false: {res["paused"][1]}')
        self.marks['released'] = time.monotonic()
        self.release_overlap = staggered and self.marks['released'] > t0

    def run_until_done(self, timeout_s=None, since=None):
        """Take the monitor's messages and watch the processes until the finite ones
        have ended (or the first of them, ``end_on_first``). Returns None, or the
        failure text (a node died; the wall-clock ``timeout_s`` since ``since``,
        default the session's start, was reached)."""
        finite = self.finite
        t0 = self.marks['start'] if since is None else since
        failure = None
        while failure is None:
            self.monitor.drain()
            self.note_acting()
            ended = False
            for p in self._exits():
                if p in finite and p.returncode == 0:
                    ended = True
                    continue
                failure = self.describe_exit(p)
                break
            for hook in self.tick_hooks:
                hook(self)
            if failure is None:
                failure = self.first_sample_overdue()
            if failure is not None:
                break
            if (ended and self.end_on_first) or all(p.returncode is not None for p in finite):
                break
            if timeout_s and time.monotonic() - t0 > timeout_s:
                failure = f'wall-clock timeout of {timeout_s:g} s reached'
        self.marks['finished'] = time.monotonic()
        return failure

    #: Wall seconds after the release (or after the newest start of one of its
    #: processes) within which every circuit's plant must have published its first
    #: sample. A plant publishes sample 0 once its temperature has its subscribers
    #: (and, with an enable lease, the limiter listens): a circuit still silent after
    #: this never starts, and the run ends with that reason instead of waiting for
    #: ever (lockstep waits for every answer; no sample never times out by itself).
    FIRST_SAMPLE_TIMEOUT_S = 60.0

    def first_sample_overdue(self, now=None):
        """The failure text of the first circuit whose plant has not published a
        sample within :attr:`FIRST_SAMPLE_TIMEOUT_S` of the release, or None (before the
        release, without a plant, or without the monitor's records)."""
        released = self.marks.get('released')
        if released is None or not self.plants or self.monitor is None or not self.watch:
            return None
        now = time.monotonic() if now is None else now
        limit = self.FIRST_SAMPLE_TIMEOUT_S
        if now - released <= limit:
            return None
        for c in self.monitor.circuits:
            if c['states']:
                continue
            ns = c['ns'].rstrip('/')
            mine = [p for p in self.group.procs
                    if not ns or p.spec.namespace.rstrip('/') == ns]
            newest = max([released] + [p.started_at for p in mine] +
                         [p.respawn_at for p in mine if p.respawn_at is not None])
            if now - newest > limit:
                return (f'{ns or "the circuit"}: no sample within {limit:g} s of the release: '
                        'its plant publishes sample 0 once its temperature has its '
                        'subscribers (and, with an enable lease, the limiter listens), and '
                        'the middleware has not connected them; its nodes\' logs say more')
        return None

    def complete(self):
        """Every circuit's samples are in, gap-free, up to the expected count, each
        with its controller state."""
        return all(c['states'] and len(c['states']) == max(c['states']) + 1 and
                   (self.expected_samples is None or len(c['states']) >= self.expected_samples) and
                   len(c['ctrl']) >= len(c['states']) for c in self.monitor.circuits)

    def drain_in_flight(self, timeout_s=None):
        """Let the monitor take what is still in flight (a deadline, not a fixed
        sleep): until :meth:`complete`, at most ``timeout_s`` (10 s with plants, 1 s
        without)."""
        plants = bool(self.plants)
        timeout_s = timeout_s if timeout_s is not None else (10.0 if plants else 1.0)
        deadline = time.monotonic() + timeout_s
        # nothing new for QUIET_S: nothing more is in flight (a respawned controller
        # left samples without their state, so the records may never be complete: a
        # plant's death was then noticed only after the whole deadline)
        # (a respawn, or a circuit stopped on its own: its records stay incomplete)
        respawned = bool(self.group.restarts()) or bool(getattr(self, 'failed_circuits', None))
        seen, quiet_since = self._record_count(), time.monotonic()
        while time.monotonic() < deadline:
            self.monitor.spin(0.02)
            if plants and self.complete():
                break
            now = self._record_count()
            if now != seen:
                seen, quiet_since = now, time.monotonic()
            elif respawned and time.monotonic() - quiet_since >= self.QUIET_S:
                break

    #: After a respawn: how long the drain waits without a new record before it ends [s].
    QUIET_S = 1.0

    def _record_count(self):
        return sum(len(c['states']) + len(c['ctrl']) for c in self.monitor.circuits)

    def stop(self, timeout_s=10.0):
        """Stop every process (SIGINT, escalating; the recorder last); the exit codes
        (with a container: one per node inside it) in :attr:`codes`."""
        if self.codes is not None:
            return self.codes
        self.marks['drained'] = time.monotonic()
        codes = self.group.stop(timeout_s=timeout_s)
        self.marks['stopped'] = time.monotonic()
        if self.container is not None:
            codes = self.container.exit_codes(codes)
        self.codes = codes
        return codes

    #: Wall seconds the monitor's teardown may take; then the session goes on without
    #: waiting for it (:attr:`close_overran`). Its DDS participant's teardown can block in
    #: Fast DDS (destroy_publisher) for minutes on a host with many participants.
    CLOSE_TIMEOUT_S = 10.0

    def close(self):
        """Release the monitor's node (its records stay in :attr:`circuits`), waiting at
        most :attr:`CLOSE_TIMEOUT_S`: after that :attr:`close_overran` is True and the
        teardown goes on in a daemon thread (the caller should then end its process
        without the interpreter's own ROS shutdown, which would block on it)."""
        if self.monitor is None:
            return
        monitor, self.monitor = self.monitor, None
        worker = threading.Thread(target=monitor.close, name='monitor-close', daemon=True)
        worker.start()
        worker.join(self.CLOSE_TIMEOUT_S)
        self.close_overran = worker.is_alive()
        if self.close_overran:
            print(f'skintrace: the monitor\'s DDS teardown did not end within '
                  f'{self.CLOSE_TIMEOUT_S:g} s; going on without it', file=sys.stderr, flush=True)

    @property
    def circuits(self):
        """The monitor's per-circuit records (empty before the monitor started; kept
        after :meth:`close`)."""
        return self._records


def respawn_notice(proc, prefix='skintrace up'):
    """One line on stderr for a node that died and is due to be respawned (and, when
    its starts keep failing, that it is crash-looping)."""
    delay = proc.respawn_delay_s if proc.respawn_delay_s is not None else proc.spec.respawn_delay_s
    line = (f'{prefix}: {proc.spec.label} exited with code {proc.returncode}; '
            f'respawning in {delay:g} s (respawn: true)')
    if proc.crash_looping:
        line += (f'; crash-looping: {proc.failed_starts} starts in a row ended before it '
                 'acted (the delay doubles each time)')
    print(line, file=sys.stderr, flush=True)
