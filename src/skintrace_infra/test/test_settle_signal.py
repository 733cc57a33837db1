"""settle_stop_signal: after SIGINT the teardown waits for rclpy's own signal
thread (it triggers the executors' guard conditions, then shuts the contexts
down), and the wait is bounded when nobody shuts the context down.

The SIGINT case runs in its own interpreter (signal handlers are process-wide):
a node spins, gets SIGINT, and the child reports what settle_stop_signal saw.
"""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'

rclpy = pytest.importorskip('rclpy')

from skintrace_infra.node_main import SIGNAL_SETTLE_S, settle_stop_signal  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
PKG = os.path.dirname(HERE)


def _domain():
    from rosgraph import fresh_domain_id
    return fresh_domain_id()


def _sigint_once_ready(child):
    """Run the script ``child``; SIGINT it once it printed 'ready'; assert exit code 0
    and return its output."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(_domain()),
               PYTHONPATH=os.pathsep.join([PKG, os.environ.get('PYTHONPATH', '')]))
    p = subprocess.Popen([sys.executable, str(child)], env=env, stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, text=True)
    try:
        assert p.stdout.readline().strip() == 'ready'
        p.send_signal(signal.SIGINT)
        out, _ = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 0, out
    return out


def test_times_out_when_no_signal_thread_shuts_the_context_down():
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, domain_id=_domain(),
               signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    try:
        t0 = time.monotonic()
        assert settle_stop_signal(ctx, timeout_s=0.05) is False
        waited = time.monotonic() - t0
        assert 0.05 <= waited < 2.0, waited   # bounded: the teardown goes on
        assert ctx.ok()
    finally:
        rclpy.try_shutdown(context=ctx)
    assert settle_stop_signal(ctx, timeout_s=5.0) is True   # already down: no wait


@pytest.mark.skipif(os.name != 'posix', reason='POSIX signals')
def test_after_sigint_it_returns_once_rclpys_signal_thread_shut_the_context_down(tmp_path):
    child = tmp_path / 'child.py'
    child.write_text(textwrap.dedent('''
        import time
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from skintrace_infra.node_main import settle_stop_signal
        rclpy.init()
        node = rclpy.create_node('settle_probe')
        ex = SingleThreadedExecutor()
        ex.add_node(node)
        try:
            print('ready', flush=True)   # inside: the SIGINT may come at once
            deadline = time.monotonic() + 30
            while time.monotonic() < deadline:
                ex.spin_once(timeout_sec=0.05)
            print('no signal came')
        except KeyboardInterrupt:
            t0 = time.monotonic()
            ok = settle_stop_signal()
            print(f'settled {ok} ok_after {rclpy.ok()} in {time.monotonic() - t0:.3f}', flush=True)
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    '''))
    out = _sigint_once_ready(child)
    line = [ln for ln in out.splitlines() if ln.startswith('settled')]
    assert line, out
    words = line[0].split()
    assert words[1] == 'True' and words[3] == 'False', out   # handled: the context is down
    assert float(words[5]) < SIGNAL_SETTLE_S, out


@pytest.mark.skipif(os.name != 'posix', reason='POSIX signals')
def test_run_node_tears_down_without_rclpys_handlers_and_keeps_a_second_sigint(tmp_path):
    # ros2 launch after a terminal's Ctrl-C: a second SIGINT during the teardown reaches
    # only entry's handler (kept), never rclpy's signal thread again; the node exits 0
    child = tmp_path / 'child.py'
    child.write_text(textwrap.dedent('''
        import os, signal, sys
        from skintrace_infra import entry
        entry.defer()
        import rclpy
        from rclpy.node import Node
        from skintrace_infra.node_main import run_node

        class Probe(Node):
            def __init__(self):
                super().__init__('teardown_probe')
                self._said = False
                self.create_timer(0.02, self._ready)   # spinning: the node exists

            def _ready(self):
                if not self._said:
                    self._said = True
                    print('ready', flush=True)

            def stop(self):   # called by run_node in its teardown
                options = rclpy.signals.get_current_signal_handlers_options()
                print('handlers', options.name, flush=True)
                os.kill(os.getpid(), signal.SIGINT)
                for _ in range(100000):
                    pass
                print('second kept', flush=True)

        sys.exit(run_node(Probe, name='teardown_probe'))
    '''))
    out = _sigint_once_ready(child)
    assert 'handlers NO' in out and 'second kept' in out, out
