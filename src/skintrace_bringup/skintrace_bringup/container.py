"""Many nodes, one process: the skintrace node container (``node_container``).

rclpy has no component container like rclcpp_components, but several
:class:`rclpy.node.Node` objects can share one process and one context (one DDS
participant). Each circuit (the nodes of one namespace) gets one executor
(:class:`~skintrace_infra.executor.SampleExecutor`, as each node process has) and
one thread to spin it: a wake-up re-adds only that circuit's entities to its wait
set. (With one executor for all circuits, every wake-up would re-add the entities of
every circuit, so the cost of a wake-up grows with the number of circuits and one
thread serves all their wake-ups; bench/bench_container.py measures the container at
many circuits.) Callbacks of one
circuit never run concurrently, as in a single-threaded executor; callbacks of
different circuits interleave under the GIL. This module builds every node of a list of
launch specs (the same :class:`~skintrace_bringup.launch_file.NodeSpec` the
runner turns into processes) from the same node classes, each with the
command-line arguments it would get as a process (``__node``, ``__ns``,
``--params-file``, ``-p``, ``-r``) as *node-local* arguments, so names,
namespaces, topics, parameters and services are those of separate processes.

Behaviour that differs from separate processes, by design:

- A node whose callback raises is reported (its traceback on stderr, exit code
  1 in the status file) and its circuit (every node of its namespace) is
  destroyed; the other circuits go on. The container exits 1 at the end if any
  node faulted.
- A plant that reaches ``duration_s`` is flushed (its last samples
  acknowledged) and taken out of its executor (no callback of it runs again), as
  its process would end; its node is destroyed when the container ends (see
  :meth:`Container._retire`). The container exits once every plant is done (the
  other nodes are destroyed then), or at SIGINT/SIGTERM.
- QoS event handlers (incompatible QoS or type: a log line) are served at most
  :data:`EVENT_PERIOD_S` (1 s) late instead of 0.05 s.
- ``realtime_priority`` applies to the whole process (all nodes share its
  threads): the highest one asked for.

``node_container --spec FILE`` reads a JSON list of node specs (written by
``skintrace up --container``); ``--status FILE`` receives ``{label: exit code}``
at the end.
"""

import argparse
import importlib
import json
import os
import sys
import threading
import time
import traceback

#: (package, executable) -> 'module:Class' of the nodes that can share a process.
#: The bag player (its own reader thread and pacing loop) runs as a process.
NODE_CLASSES = {
    ('skintrace_plant', 'pipe_plant'): 'skintrace_plant.plant_node:PipePlant',
    ('skintrace_control', 'ladrc_controller'): 'skintrace_control.controller_node:HeatingController',
    ('skintrace_control', 'frequency_commander'):
        'skintrace_control.commander_node:FrequencyCommanderNode',
    ('skintrace_protection', 'temperature_limiter'):
        'skintrace_protection.limiter_node:TemperatureLimiterNode',
    ('skintrace_bringup', 'bag_recorder'): 'skintrace_bringup.recorder_node:BagRecorder',
    ('skintrace_bringup', 'foxglove_bridge'): 'skintrace_bringup.foxglove_node:FoxgloveBridge',
}

#: Longest time between two waits of a circuit's executor that include its QoS event
#: handlers (incompatible QoS or type: a log line) [s]; 0.05 s in a node process. Every
#: wait that includes them adds about 60 handlers per circuit to the wait set (and
#: checks each after it) in Python; at 0.05 s, with samples and timers waking a circuit
#: often, nearly every wait would be one of those. Matched events are not among them:
#: SampleExecutor serves those in every wait.
EVENT_PERIOD_S = 1.0

#: Longest wait of a circuit's executor with nothing to do [s]: a safety net only, what
#: ends a circuit wakes its executor (Circuit.run).
IDLE_WAIT_S = 1.0

#: exit codes in the status file, as a node process would end
EXIT_OK, EXIT_FAULT, EXIT_CONFIG = 0, 1, 2


def containable(spec):
    """True when the node of ``spec`` (package, executable) can run in the container."""
    return (spec.package, spec.executable) in NODE_CLASSES


def spec_to_dict(spec):
    """The JSON form of a NodeSpec (what ``--spec`` reads)."""
    return {'package': spec.package, 'executable': spec.executable, 'label': spec.label,
            'namespace': spec.namespace,
            # exactly the process's arguments after the executable path
            'argv': spec.command('')[1:]}


def node_class(package, executable):
    try:
        target = NODE_CLASSES[(package, executable)]
    except KeyError:
        raise ValueError(f'{package}/{executable} cannot run in the node container; known: '
                         + ', '.join(f'{p}/{e}' for p, e in NODE_CLASSES)) from None
    module, _, cls = target.partition(':')
    return getattr(importlib.import_module(module), cls)


def ros_args_of(argv):
    """The ``--ros-args ...`` part of a process command line (node-local arguments)."""
    if '--ros-args' not in argv:
        return []
    return list(argv[argv.index('--ros-args'):])


def circuit_of(namespace):
    """The circuit a node belongs to: its first namespace component ('' for none)."""
    ns = (namespace or '').strip('/')
    return ns.split('/')[0] if ns else ''


class Member:
    """One node in the container."""

    def __init__(self, entry):
        self.label = entry['label']
        self.package = entry['package']
        self.executable = entry['executable']
        self.circuit = circuit_of(entry.get('namespace', ''))
        self.argv = list(entry['argv'])
        self.node = None
        self.retired = None    # a finished plant's node, destroyed at the end (Container._retire)
        self.code = None       # exit code once it ended
        self.realtime_priority = 0

    @property
    def is_plant(self):
        return self.executable == 'pipe_plant'


def _guarded_executor_class():
    from skintrace_infra.executor import SampleExecutor

    class ContainerExecutor(SampleExecutor):
        """SampleExecutor that catches an exception of a callback and names the node
        that owns the entity (subscription, timer, service, client); the container
        then takes that node's circuit down and goes on."""

        def __init__(self, *, context=None):
            super().__init__(context=context, event_period_s=float(
                os.environ.get('SKINTRACE_CONTAINER_EVENT_PERIOD_S', EVENT_PERIOD_S)))
            self._owners = None
            self.faults = []   # (node, exception, traceback text)

        def wake(self):
            self._owners = None
            super().wake()

        def _owner(self, entity):
            if self._owners is None:
                owners = {}
                for node in self.get_nodes():
                    for group in (node.subscriptions, node.timers, node.services, node.clients):
                        for e in group:
                            owners[id(e)] = node
                self._owners = owners
            return self._owners.get(id(entity))

        def _serve_guarded(self, serve, entity):
            try:
                serve(entity)
            except Exception as exc:  # noqa: BLE001 - one node's fault, not the container's
                node = self._owner(entity)
                if node is None or not self._context.ok():
                    # after SIGINT (context shut down) a callback that still publishes
                    # fails; that is the shutdown, as run_node treats it, not a fault
                    raise
                self.faults.append((node, exc, traceback.format_exc()))

        def _serve_timer(self, tmr):
            self._serve_guarded(super()._serve_timer, tmr)

        def _serve_subscription(self, sub):
            self._serve_guarded(super()._serve_subscription, sub)

        def _serve_service(self, srv):
            self._serve_guarded(super()._serve_service, srv)

        def _serve_client(self, client):
            self._serve_guarded(super()._serve_client, client)

    return ContainerExecutor


def _apply_realtime_priority(prio, log):
    if not prio:
        return
    try:
        for tid in os.listdir('/proc/self/task'):
            os.sched_setscheduler(int(tid), os.SCHED_FIFO, os.sched_param(int(prio)))
        log(f'SCHED_FIFO priority {prio} for all threads of the container')
    except (PermissionError, OSError, AttributeError) as exc:
        log(f'realtime_priority {prio} not applied ({exc}); normal scheduling')


class Circuit:
    """The nodes of one circuit (one namespace's first component) with their own
    executor, spun by their own thread.

    Every circuit has what its nodes have as processes: one executor, whose wait set
    holds that circuit's entities only. (One executor for all circuits would re-add every
    entity of every circuit to its wait set at each wake-up, and its one thread would
    serve the wake-ups of all circuits.) A callback that raises, or a flush that
    waits for acknowledgements, holds up its own circuit only.
    """

    def __init__(self, name, members, container):
        self.name = name
        self.members = members
        self.container = container
        self.executor = None
        self.thread = None
        self.finish = threading.Event()   # the container asks this circuit to end
        self.drain_s = 0.2

    def spin_once(self, timeout_s):
        ex = self.executor
        ex.spin_once(timeout_sec=timeout_s)
        faults, ex.faults = ex.faults, []
        for node, exc, text in faults:
            self.container._fault(node, exc, text)

    def plants_done(self):
        for m in self.members:
            if m.is_plant and m.node is not None and m.node.done.done():
                if hasattr(m.node, 'flush'):
                    m.node.flush()
                self.container._retire(m, int(getattr(m.node, 'exit_code', 0) or 0))

    def alive(self):
        return any(m.node is not None for m in self.members)

    def run(self):
        """The circuit's thread: spin until asked to finish, shutdown, or nothing is
        left; then, for at most ``drain_s``, let a recorder take what its plant sent."""
        import rclpy
        from rclpy.executors import ExternalShutdownException
        try:
            while rclpy.ok() and not self.finish.is_set() and self.alive():
                # what ends this loop wakes the executor: a plant's end is a callback of
                # this executor, remove_node, the context's shutdown and finish (_join)
                # call its wake(); the timeout is a safety net only (a 0.1 s one was 500
                # of the 1100 idle wake-ups per second of 50 circuits)
                self.spin_once(IDLE_WAIT_S)
                if any(m.is_plant and m.node is not None for m in self.members):
                    self.plants_done()
                    if not any(m.is_plant and m.node is not None for m in self.members):
                        self.container.changed.set()
            deadline = time.monotonic() + self.drain_s
            while rclpy.ok() and time.monotonic() < deadline and any(
                    m.executable == 'bag_recorder' and m.node is not None for m in self.members):
                self.spin_once(0.02)
        except ExternalShutdownException:
            pass
        except Exception as exc:  # noqa: BLE001 - the executor itself failed: this circuit only
            if rclpy.ok():
                self.container.log(f"circuit {self.name or '/'}: executor failed "
                                   f'({type(exc).__name__}: {exc}); stopping it (the others go on)'
                                   f'\n{traceback.format_exc().rstrip()}')
                for m in self.members:
                    if m.node is not None and m.code is None:
                        m.code = EXIT_FAULT
        finally:
            try:
                for m in self.members:
                    self.container._end(m, EXIT_OK)
            finally:
                self.executor.shutdown()
                self.container.changed.set()


class Container:
    """Build, spin and end the nodes of ``entries`` (dicts of :func:`spec_to_dict`):
    one :class:`Circuit` (executor and thread) per circuit."""

    def __init__(self, entries, log=None):
        self.members = [Member(e) for e in entries]
        self.log = log or (lambda text: print(f'node_container: {text}', file=sys.stderr,
                                              flush=True))
        self.circuits = {}
        for m in self.members:
            self.circuits.setdefault(m.circuit, []).append(m)
        self.circuits = {name: Circuit(name, ms, self) for name, ms in self.circuits.items()}
        self.changed = threading.Event()   # a circuit lost its plants or ended

    def circuit_of(self, m):
        return self.circuits[m.circuit]

    def _by_node(self, node):
        return next((m for m in self.members if m.node is node), None)

    def build(self):
        """Construct every node (raises ValueError/ParameterException for a bad
        configuration, like a node process, after destroying what was built)."""
        from skintrace_infra.node_main import NODE_MAIN
        from skintrace_infra.params import declare, restore_parameters
        executor_class = _guarded_executor_class()
        for c in self.circuits.values():
            c.executor = executor_class()
        for m in self.members:
            cls = node_class(m.package, m.executable)
            m.node = cls(cli_args=ros_args_of(m.argv), use_global_arguments=False)
            restore_parameters(m.node)   # as run_node: the stored run-time parameters
            # the parameter every node process declares in run_node (here it applies
            # to the whole container)
            m.realtime_priority = int(declare(m.node, NODE_MAIN, 'realtime_priority') or 0)
            self.circuit_of(m).executor.add_node(m.node)
            if hasattr(m.node, 'start'):   # as run_node: a node with a worker thread
                m.node.start()

    def _end(self, m, code):
        """Destroy one member's node with exit code ``code`` (in its circuit's thread,
        or once that thread has ended)."""
        if m.node is None:
            return
        node, m.node = m.node, None
        if m.code is None:
            m.code = code
        try:
            ex = self.circuit_of(m).executor
            if ex is not None:
                ex.remove_node(node)
        finally:
            try:
                if hasattr(node, 'stop'):   # as run_node
                    node.stop()
            finally:
                node.destroy_node()

    def _retire(self, m, code):
        """A plant that reached its end: out of its executor now (no callback of it runs
        again), destroyed with the container. Destroying a node takes 0.2-0.7 s in a
        process with 50 circuits, much of it holding the GIL (measured): circuits that
        end one after the other would stall the ones still running."""
        if m.node is None:
            return
        node, m.node = m.node, None
        if m.code is None:
            m.code = code
        m.retired = node
        self.circuit_of(m).executor.remove_node(node)

    def _fault(self, node, exc, text):
        m = self._by_node(node)
        if m is None or m.node is None:
            return
        self.log(f'{m.label} raised {type(exc).__name__} in a callback; stopping circuit '
                 f"{m.circuit or '/'} (the others go on):\n{text.rstrip()}")
        m.code = EXIT_FAULT
        for other in self.circuit_of(m).members:
            self._end(other, EXIT_OK)

    def _plants_left(self):
        return any(m.is_plant and m.node is not None for m in self.members)

    def spin(self, drain_s=0.2):
        """Start every circuit's thread and wait until every plant is done (or, without
        plants, until shutdown or until no node is left); then let the circuits end (a
        recorder takes, for at most ``drain_s``, what the last sample sent)."""
        import rclpy
        has_plants = any(m.is_plant for m in self.members)
        for c in self.circuits.values():
            c.drain_s = drain_s
            c.thread = threading.Thread(target=c.run, name=f"circuit:{c.name or '/'}",
                                        daemon=True)
            c.thread.start()
        _apply_realtime_priority(max((m.realtime_priority for m in self.members), default=0),
                                 self.log)
        try:
            while rclpy.ok():
                self.changed.wait(0.1)
                self.changed.clear()
                if not any(c.thread.is_alive() for c in self.circuits.values()):
                    return
                if has_plants and not self._plants_left():
                    break
        finally:
            self._join()

    def _join(self, timeout_s=10.0):
        for c in self.circuits.values():
            c.finish.set()
            if c.executor is not None:
                c.executor.wake()   # out of its wait now, not at its timeout
        deadline = time.monotonic() + timeout_s
        for c in self.circuits.values():
            if c.thread is not None:
                c.thread.join(max(0.0, deadline - time.monotonic()))
                if c.thread.is_alive():
                    self.log(f"circuit {c.name or '/'}: its thread did not end within "
                             f'{timeout_s:g} s (a callback that does not return)')

    def close(self):
        self._join()
        for c in self.circuits.values():
            if c.thread is not None and c.thread.is_alive():
                continue   # still in a callback: its nodes are not destroyed under it
            for m in c.members:
                self._end(m, EXIT_OK)
                if m.retired is not None:
                    node, m.retired = m.retired, None
                    node.destroy_node()
            if c.executor is not None:
                c.executor.shutdown()

    def status(self):
        return {m.label: (m.code if m.code is not None else EXIT_OK) for m in self.members}


def launch_entries(path, items):
    """The entries (:func:`spec_to_dict`) of the nodes of launch file ``path`` that can
    share a process, read with the launch arguments ``items`` ('NAME:=VALUE') and
    ``container:=false`` (the separate-process set the file starts otherwise; the nodes
    that cannot share a process are started by the launch file itself)."""
    from .launch_file import load, resolve_launch_path
    from .parameters import check_specs
    largs = {}
    for item in items:
        if ':=' not in item:
            raise ValueError(f'--arg takes NAME:=VALUE, got {item!r}')
        k, v = item.split(':=', 1)
        largs[k.strip()] = v
    largs['container'] = 'false'
    specs, _resolved = load(resolve_launch_path(path), largs)
    check_specs(specs)
    return [spec_to_dict(s) for s in specs if containable(s)]


def main(argv=None):
    """``node_container --spec FILE [--status FILE]`` (the Jazzy main() shape)."""
    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.executors import ExternalShutdownException
    from skintrace_infra.node_main import enable_stack_dump, end_process

    parser = argparse.ArgumentParser(prog='node_container', description=__doc__.split('\n')[0])
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument('--spec', help='JSON list of node specs (written by skintrace up --container)')
    source.add_argument('--launch', help='a launch file: its nodes that can share a process '
                        '(read with container:=false; under ros2 launch, the node_container '
                        'node of paper.launch.yaml container:=true)')
    parser.add_argument('--arg', action='append', default=[], metavar='NAME:=VALUE',
                        help='launch argument of --launch (repeatable)')
    parser.add_argument('--status', default=None, help='write {label: exit code} here at the end')
    argv = list(sys.argv[1:] if argv is None else argv)
    ours = argv[:argv.index('--ros-args')] if '--ros-args' in argv else argv
    args = parser.parse_args(ours)
    enable_stack_dump()
    if args.spec:
        with open(args.spec, encoding='utf-8') as fh:
            entries = json.load(fh)
    else:
        try:
            entries = launch_entries(args.launch, args.arg)
        except ValueError as exc:   # LaunchError, a bad NAME:=VALUE, disagreeing values
            print(f'node_container: error: {exc}', file=sys.stderr, flush=True)
            end_process(EXIT_CONFIG)
            return EXIT_CONFIG
    from skintrace_infra.entry import hold, release, stop_requested, stopping
    from skintrace_infra.node_main import settle_stop_signal, uninstall_rclpy_signal_handlers
    hold()      # a stop signal from here on is kept for the clean path (as run_node)
    # only the --ros-args part: rcl would read an --arg NAME:=VALUE as a (deprecated) remap
    rclpy.init(args=['node_container'] + ros_args_of(argv))
    container = Container(entries)
    code = EXIT_OK
    try:
        release()
        container.build()
        container.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        if rclpy.ok():
            raise
    except (ValueError, ParameterException) as exc:
        print(f'node_container: error: {exc}', file=sys.stderr, flush=True)
        code = EXIT_CONFIG
        for m in container.members:
            if m.node is None and m.code is None:
                m.code = EXIT_CONFIG
                break
    finally:
        stopping()   # a later stop signal (ros2 launch passes a Ctrl-C on) is only kept
        if stop_requested():
            settle_stop_signal()   # rclpy's signal thread first, then the teardown
        uninstall_rclpy_signal_handlers()   # a later signal never wakes that thread again
        try:
            container.close()
        finally:
            rclpy.try_shutdown()
    status = container.status()
    if code == EXIT_OK and any(c != EXIT_OK for c in status.values()):
        code = EXIT_FAULT
    if args.status:
        tmp = args.status + '.tmp'
        with open(tmp, 'w', encoding='utf-8') as fh:
            json.dump(status, fh)
        os.replace(tmp, args.status)
    end_process(code)


if __name__ == '__main__':
    sys.exit(main())
