"""Helpers for launch_testing-style graph tests: separate node processes, an
in-process rclpy context on the test's own ROS_DOMAIN_ID, and waits with
deadlines (never fixed sleeps)."""

import itertools
import json
import os
import signal
import subprocess
import time

from skintrace_infra.ros_domains import (domain_range, ros_env, worker_domain_range,  # noqa: F401
                                         xdist_worker)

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


def node_pid(executable, marker, arg=None):
    """The pid of a running node of this test's run, or None: a word of its command line
    ends in ``/executable``, its environment holds ``marker`` (``NAME=VALUE``, a variable
    the test gave the run to tell its processes from other runs') and, when ``arg`` is
    given, a word of its command line is ``arg`` (e.g. ``__ns:=/circuit_2``)."""
    tail, mark = f'/{executable}'.encode(), marker.encode()
    for pid in filter(str.isdigit, os.listdir('/proc')):
        try:
            with open(f'/proc/{pid}/cmdline', 'rb') as fh:
                cmd = fh.read().split(b'\0')
            with open(f'/proc/{pid}/environ', 'rb') as fh:
                env = fh.read().split(b'\0')
        except OSError:
            continue
        if any(c.endswith(tail) for c in cmd) and mark in env and \
                (arg is None or arg.encode() in cmd):
            return int(pid)
    return None


def kill_logging_into(folder):
    """SIGKILL every process :func:`logging_into` finds (a test's cleanup)."""
    for pid in logging_into(folder):
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def fresh_domain_id():
    """A ROS_DOMAIN_ID for one test graph, distinct per process and call (within
    :func:`worker_domain_range`: the whole :func:`domain_range`, or this xdist
    worker's slice of it)."""
    lo, n = worker_domain_range()
    return lo + (os.getpid() * 7 + next(_counter)) % n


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


def wait_for(predicate, timeout_s=10.0, spin=None, what='condition'):
    """Call ``spin()`` (e.g. one executor step; an executor: its ``spin_once``) until
    ``predicate()`` is true; returns what it returned.

    Raises AssertionError naming ``what`` (a string, or a callable giving one at the
    deadline) at the deadline.
    """
    if spin is not None and hasattr(spin, 'spin_once'):
        executor = spin
        spin = lambda: executor.spin_once(timeout_sec=0.02)  # noqa: E731
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        got = predicate()
        if got:
            return got
        if spin is not None:
            spin()
        else:
            time.sleep(0.01)
    got = predicate()
    if got:
        return got
    what = what() if callable(what) else what
    raise AssertionError(f'timed out after {timeout_s:g} s waiting for {what}')


def spin_until(executor, predicate, timeout_s=10.0, others=()):
    """Spin ``executor`` (and, without waiting, each of ``others``) until
    ``predicate()`` is true; AssertionError at the deadline."""
    def spin():
        executor.spin_once(timeout_sec=0.01)
        for o in others:
            o.spin_once(timeout_sec=0.0)
    return wait_for(predicate, timeout_s, spin=spin, what='the condition (spin_until)')


def free_port():
    """A TCP port on 127.0.0.1 that was free a moment ago (bound to port 0, closed)."""
    import socket
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def install_node_client(src_dir, dest_dir, package_dir, unavailable):
    """A Node test client installed into ``dest_dir`` (under build/): its package.json,
    package-lock.json and client.cjs copied from ``src_dir``, ``npm ci`` run when the lock
    files changed or ``node_modules/<package_dir>`` is missing; the node binary.

    ``unavailable(reason)`` is called (it skips loudly or fails the test) when node or npm
    is not on PATH or ``npm ci`` fails.
    """
    import hashlib
    import shutil
    from pathlib import Path
    src_dir, dest_dir = Path(src_dir), Path(dest_dir)
    node, npm = shutil.which('node'), shutil.which('npm')
    if not node or not npm:
        unavailable('node and npm are needed (Node >= 18); not found on PATH')
    dest_dir.mkdir(parents=True, exist_ok=True)
    files = ('package.json', 'package-lock.json', 'client.cjs')
    for name in files:
        shutil.copyfile(src_dir / name, dest_dir / name)
    digest = hashlib.sha256(b''.join((src_dir / n).read_bytes() for n in files[:2])).hexdigest()
    stamp = dest_dir / '.installed'
    if not (stamp.exists() and stamp.read_text() == digest
            and (dest_dir / 'node_modules' / package_dir).is_dir()):
        res = subprocess.run([npm, 'ci', '--no-audit', '--no-fund', '--loglevel=error'],
                             cwd=dest_dir, capture_output=True, text=True, timeout=600)
        if res.returncode != 0:
            unavailable(f'npm ci failed (registry unreachable?): {res.stderr.strip()[-500:]}')
        stamp.write_text(digest)
    return node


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


class FieldUp:
    """``./skintrace up --launch field.launch.yaml`` in the background, on its own domain and
    a free port (the field graph tests)."""

    def __init__(self, tmp_path, duration_s, r=20.0, device_args='', args=()):
        self.port = free_port()
        self.domain = fresh_domain_id()
        self.env = ros_env(self.domain)
        cmd = [SKINTRACE, 'up', '--launch', 'field.launch.yaml', '--real-time-factor', str(r),
               '--duration-s', str(duration_s), '--json', '--log-dir', str(tmp_path / 'logs'),
               '--arg', f'port:={self.port}', '--timeout-s', str(duration_s / r + 120)]
        if device_args:
            cmd += ['--arg', f'device_args:={device_args}']
        self.proc = subprocess.Popen(cmd + list(args), env=self.env, cwd=TOP,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                     start_new_session=True)

    def finish(self, timeout_s=300):
        try:
            out, err = self.proc.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGINT)
            out, err = self.proc.communicate(timeout=30)
        lines = out.strip().splitlines()
        summary = json.loads(lines[-1]) if lines else None
        assert summary is not None, out + err
        return summary, out + err
