"""Helpers for launch_testing-style graph tests: separate node processes, an
in-process rclpy context on the test's own ROS_DOMAIN_ID, and waits with
deadlines (never fixed sleeps)."""

import itertools
import os
import signal
import subprocess
import time

_counter = itertools.count()


TOP = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SKINTRACE = os.path.join(TOP, 'skintrace')


def record_stop(label, seconds, code, escalated):
    """One node stop into make test's stop ledger (skintrace_bringup.stop_ledger)."""
    try:
        from skintrace_bringup.stop_ledger import record
    except ImportError:   # not built: the tests that start nodes skip or fail on their own
        return
    record(label, seconds, code, escalated)


def run_cli(args, env, timeout_s=180):
    """``./skintrace ARGS``; returns (CompletedProcess, the JSON summary of the last
    stdout line or None when there is none)."""
    import json
    res = subprocess.run([SKINTRACE] + list(args), env=env, capture_output=True, text=True,
                         timeout=timeout_s, cwd=TOP)
    lines = res.stdout.strip().splitlines()
    try:
        summary = json.loads(lines[-1]) if lines else None
    except ValueError:
        summary = None
    return res, summary


def logging_into(folder):
    """Pids of the processes whose stdout is a file in ``folder``: the nodes of an
    ``up --log-dir FOLDER`` (each in its own session, so a killpg of ``up`` misses them)."""
    out = []
    for pid in filter(str.isdigit, os.listdir('/proc')):
        try:
            target = os.readlink(f'/proc/{pid}/fd/1')
        except OSError:
            continue
        if target.startswith(str(folder) + os.sep):
            out.append(int(pid))
    return out


def kill_logging_into(folder):
    """SIGKILL every process :func:`logging_into` finds (a test's cleanup)."""
    for pid in logging_into(folder):
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def domain_range():
    """(first, count) of the ROS_DOMAIN_IDs the tests may use: 1..100 unless
    ``SKINTRACE_TEST_DOMAINS=FIRST-LAST`` (inclusive) narrows it, so that two
    checkouts testing on one machine never share a graph.

    1..100: the range ROS 2's own test tooling draws from (domain_coordinator);
    the ROS 2 docs call 0..101 the safe domain IDs on Linux: above 101 a domain's
    DDS ports (7400 + 250 x domain + ...) fall into the kernel's ephemeral port
    range (32768-60999 here), where a port a participant needs may already be
    taken by an outgoing socket. (The default was 100..199 before.)"""
    spec = os.environ.get('SKINTRACE_TEST_DOMAINS', '').strip()
    if not spec:
        return 1, 100
    lo, _, hi = spec.partition('-')
    lo, hi = int(lo), int(hi or lo)
    if not 0 <= lo <= hi <= 232:
        raise ValueError(f'SKINTRACE_TEST_DOMAINS={spec!r}: want FIRST-LAST within 0..232')
    return lo, hi - lo + 1


def xdist_worker():
    """(index, count) of this pytest-xdist worker (``PYTEST_XDIST_WORKER=gw<i>``), or
    (0, 1) when the tests run in one process."""
    name = os.environ.get('PYTEST_XDIST_WORKER', '')
    count = int(os.environ.get('PYTEST_XDIST_WORKER_COUNT', '1') or 1)
    if not name.startswith('gw') or count < 2:
        return 0, 1
    return int(name[2:]), count


def worker_domain_range():
    """(first, count) of the domains this process may use: with pytest-xdist, worker
    i of n gets the i-th of n equal slices of :func:`domain_range`, so graphs of
    tests running at the same time on different workers never share a domain."""
    lo, n = domain_range()
    index, workers = xdist_worker()
    if workers == 1:
        return lo, n
    per = n // workers
    if per < 1:
        raise ValueError(f'{n} test domains cannot be shared by {workers} pytest-xdist '
                         f'workers; widen SKINTRACE_TEST_DOMAINS or use fewer workers')
    return lo + index * per, per


def fresh_domain_id():
    """A ROS_DOMAIN_ID for one test graph, distinct per process and call (within
    :func:`worker_domain_range`: the whole :func:`domain_range`, or this xdist
    worker's slice of it)."""
    lo, n = worker_domain_range()
    return lo + (os.getpid() * 7 + next(_counter)) % n


def ros_env(domain_id, **extra):
    env = dict(os.environ)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['ROS_DOMAIN_ID'] = str(domain_id)
    env['PYTHONUNBUFFERED'] = '1'
    env.update({k: str(v) for k, v in extra.items()})
    return env


def executable(package, name):
    from ament_index_python.packages import get_package_prefix
    path = os.path.join(get_package_prefix(package), 'lib', package, name)
    if not os.path.exists(path):
        raise FileNotFoundError(f'{path} not found: run make build')
    return path


def ros_args(params=None, remaps=None, node_name=None, namespace=None):
    out = ['--ros-args']
    for k, v in (params or {}).items():
        if isinstance(v, bool):
            v = 'true' if v else 'false'
        elif isinstance(v, (list, tuple)):
            v = '[' + ','.join(repr(x) if isinstance(x, str) else str(x) for x in v) + ']'
        out += ['-p', f'{k}:={v}']
    for a, b in (remaps or {}).items():
        out += ['-r', f'{a}:={b}']
    if node_name:
        out += ['-r', f'__node:={node_name}']
    if namespace:
        out += ['-r', f'__ns:={namespace}']
    return out


class NodeProcess:
    """One node as its own process; output goes to a log file."""

    def __init__(self, package, exe, env, log_dir, params=None, remaps=None, name=None,
                 namespace=None, log_name=None):
        # name: the node's name (a remap when given); log_name: the log file's stem
        # (default the node's name), e.g. for a restarted node of the same name
        self.name = log_name or name or exe
        self.log_path = os.path.join(str(log_dir), f'{self.name}.log')
        self._log = open(self.log_path, 'wb')
        cmd = [executable(package, exe)] + ros_args(params, remaps, name, namespace)
        self.proc = subprocess.Popen(cmd, env=env, stdout=self._log, stderr=subprocess.STDOUT,
                                     start_new_session=True)

    def poll(self):
        return self.proc.poll()

    def stop(self, sig=signal.SIGINT, timeout_s=10.0):
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            t0 = time.monotonic()
            try:
                self.proc.wait(timeout_s)
                if sig == signal.SIGINT:   # the 2 s target (stop_ledger, make test's summary)
                    record_stop(self.name, time.monotonic() - t0, self.proc.returncode, False)
            except subprocess.TimeoutExpired:
                record_stop(self.name, None, None, True)
                # a hang: the node dumps its threads' stacks into its log (SIGUSR1,
                # registered by every skintrace node), then it is killed
                self.proc.send_signal(signal.SIGUSR1)
                try:
                    self.proc.wait(1.0)
                except subprocess.TimeoutExpired:
                    pass
                self.proc.kill()
                self.proc.wait(5)
        self._log.close()
        return self.proc.returncode

    def wait(self, timeout_s):
        try:
            return self.proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            return None

    def output(self):
        self._log.flush()
        with open(self.log_path, 'rb') as fh:
            return fh.read().decode(errors='replace')


def wait_for(predicate, timeout_s, spin=None, what='condition'):
    """Call ``spin()`` (e.g. one executor step) until ``predicate()`` is true.

    Raises AssertionError naming ``what`` (a string, or a callable giving one at the
    deadline) at the deadline.
    """
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        if spin is not None:
            spin()
        else:
            time.sleep(0.01)
    if predicate():
        return True
    what = what() if callable(what) else what
    raise AssertionError(f'timed out after {timeout_s:g} s waiting for {what}')


class Listener:
    """An in-process rclpy context (its own, on this process's ROS_DOMAIN_ID), one node
    and a single-threaded executor, for a test that watches a graph started elsewhere
    (``ros2 launch``, launch_testing): :meth:`subscribe` appends to a list or calls a
    callback, :meth:`spin_until` is :func:`wait_for` spinning it; :meth:`close` ends it."""

    def __init__(self, name, domain_id=None):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self._rclpy = rclpy
        self.ctx = rclpy.Context()
        kwargs = {} if domain_id is None else {'domain_id': int(domain_id)}
        rclpy.init(context=self.ctx, **kwargs)
        self.node = rclpy.create_node(name, context=self.ctx)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)

    def subscribe(self, msg_type, topic, callback=None, qos=None):
        """Subscribe with the recorder's reader QoS (``graph.STATE_READER_QOS``) unless
        ``qos`` is given; returns the list the messages go to (None with ``callback``)."""
        if qos is None:
            from skintrace_bringup.graph import STATE_READER_QOS as qos
        got = None
        if callback is None:
            got = []
            callback = got.append
        self.node.create_subscription(msg_type, topic, callback, qos)
        return got

    def spin_until(self, predicate, timeout_s, what='condition'):
        return wait_for(predicate, timeout_s, what=what,
                        spin=lambda: self.executor.spin_once(timeout_sec=0.05))

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.ctx)


def mcap_stamps(bag):
    """{topic: [header stamp (/clock: clock) in ns of each message, in bag order]} of the
    one ``*.mcap`` file in ``bag``, decoded by mcap-ros2-support (an outside reader: not
    the project's bag layer)."""
    import pathlib
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    out = {}
    (path,) = pathlib.Path(bag).glob('*.mcap')
    with open(path, 'rb') as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for _schema, channel, _msg, decoded in reader.iter_decoded_messages():
            st = decoded.clock if channel.topic == '/clock' else decoded.header.stamp
            out.setdefault(channel.topic, []).append(st.sec * 10**9 + st.nanosec)
    return out
