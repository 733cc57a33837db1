"""`./skintrace up` stops its nodes on SIGINT even when it was started with SIGINT ignored.

A background job of a non-interactive shell (`make test &`, a CI step's `cmd &`) inherits
SIGINT as SIG_IGN, and Python then installs no KeyboardInterrupt handler of its own. Before
the runner installed its handler explicitly (as ros2 launch does), such an `up` ignored
SIGINT: its nodes kept running, a test SIGKILLed it after its deadline and the nodes,
each in its own session, outlived it (seen: test_foxglove_client in a backgrounded
fresh-clone make test, the graph still running 16 minutes later). A second SIGINT while
the nodes stop must not break off the orderly stop either.
"""

import json
import signal
import subprocess
import time

import pytest

pytest.importorskip('rclpy')

from rosgraph import (SKINTRACE, TOP, fresh_domain_id, kill_logging_into, logging_into,  # noqa: E402
                      ros_env, wait_for)


def _ignore_sigint():
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@pytest.mark.graph
@pytest.mark.parametrize('twice', [False, True])
def test_up_started_with_sigint_ignored_stops_its_nodes_on_sigint(tmp_path, twice):
    logs = tmp_path / 'logs'
    up = subprocess.Popen(
        [SKINTRACE, 'up', '--mode', 'realtime', '--real-time-factor', '20', '--arg',
         'duration_s:=0.0', '--json', '--log-dir', str(logs)],
        env=ros_env(fresh_domain_id()), cwd=TOP, stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT, text=True, start_new_session=True,
        preexec_fn=_ignore_sigint)
    try:
        ctl_log = logs / 'ladrc_controller.log'
        wait_for(lambda: up.poll() is not None or (
                     ctl_log.exists() and 'mode init -> run' in ctl_log.read_text()),
                 180.0, what='the controller in mode run')
        assert up.poll() is None, up.communicate()[0][-3000:]
        assert len(logging_into(logs)) >= 3     # the check below sees the nodes
        up.send_signal(signal.SIGINT)
        if twice:
            # SIGINT again and again until up has exited: some come while its nodes stop
            # (two signals close together may reach Python's handler as one)
            deadline = time.monotonic() + 30.0
            while up.poll() is None and time.monotonic() < deadline:
                time.sleep(0.02)
                try:
                    up.send_signal(signal.SIGINT)
                except ProcessLookupError:
                    break
        try:
            out, _ = up.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            raise AssertionError('up ignored SIGINT (still running 30 s later)') from None
    finally:
        if up.poll() is None:
            up.kill()
            up.wait(10)
        kill_logging_into(logs)    # nothing of this graph outlives the test
    assert up.returncode == 130, out[-3000:]
    summary = json.loads([ln for ln in out.splitlines() if ln.startswith('{')][-1])
    codes = summary['exit_codes']
    assert set(codes) >= {'pipe_plant', 'ladrc_controller', 'frequency_commander'}, codes
    assert all(c == 0 for c in codes.values()), codes
    # no node of this graph is left running
    for name in codes:
        log = logs / f'{name}.log'
        assert log.exists(), name
    assert logging_into(logs) == [], 'nodes still running'
    if twice:
        assert 'SIGINT again while stopping' in out, out[-3000:]
