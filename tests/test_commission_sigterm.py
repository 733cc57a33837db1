"""`commission` stopped with SIGTERM (as timeout, systemd or a CI runner stop a command)
stops its experiment's nodes, as `up` does: no process of the run is left behind."""

import os
import signal
import subprocess
import time

import pytest

pytest.importorskip('rclpy', reason='rclpy (ROS 2) is not installed: commission SIGTERM '
                                    'test NOT RUN')

from rosgraph import SKINTRACE, TOP, fresh_domain_id, ros_env, wait_for  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.graph]


def _processes_naming(text):
    found = []
    for pid in os.listdir('/proc'):
        if not pid.isdigit():
            continue
        try:
            with open(f'/proc/{pid}/cmdline', 'rb') as fh:
                cmd = fh.read().replace(b'\0', b' ').decode(errors='replace')
        except OSError:
            continue
        if text in cmd:
            found.append((int(pid), cmd[:200]))
    return found


@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGINT])
def test_commission_stops_its_nodes_on_a_stop_signal(tmp_path, sig):
    out = tmp_path / 'run'
    proc = subprocess.Popen([SKINTRACE, 'commission', '--out', str(out), '--no-baselines'],
                            env=ros_env(fresh_domain_id()), cwd=TOP, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, start_new_session=True)
    try:
        # the experiment's plant and recorder are running (their parameter files are in out)
        wait_for(lambda: any('pipe_plant' in c for _, c in _processes_naming(str(out))), 60.0,
                 what="the experiment's pipe_plant")
        time.sleep(0.5)
        proc.send_signal(sig)
        code = proc.wait(30.0)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(10)
    text = proc.stdout.read().decode(errors='replace')
    assert code == 130, text[-3000:]
    assert 'Traceback' not in text, text[-3000:]
    wait_for(lambda: not _processes_naming(str(out)), 10.0,
             what=lambda: f'every process of the run to end: {_processes_naming(str(out))}')
