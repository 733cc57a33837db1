"""A plant's death is noticed as fast after a respawn of another node as without one:
`up` (real time, 20x) with the controller SIGKILLed and respawned, then the plant
SIGKILLed once the respawned controller commands again: up ends within a few seconds,
exit 1, naming the plant."""

import os
import signal
import subprocess
import time

import pytest

pytest.importorskip('rclpy', reason='rclpy (ROS 2) is not installed: plant death test NOT RUN')

from rosgraph import (SKINTRACE, TOP, Listener, fresh_domain_id, node_pid,  # noqa: E402
                      ros_env, wait_for)

pytestmark = [pytest.mark.ros, pytest.mark.graph, pytest.mark.slow]


def test_plant_death_after_a_respawn_is_noticed_at_once(tmp_path):
    logs = str(tmp_path / 'logs')
    did = fresh_domain_id()
    env = ros_env(did, SKINTRACE_UP_LOGS=logs)   # marks this run's nodes
    mark = f'SKINTRACE_UP_LOGS={logs}'
    up = subprocess.Popen([SKINTRACE, 'up', '--duration-s', '0', '--real-time-factor', '20',
                           '--log-dir', logs, '--json'], env=env, cwd=TOP,
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          start_new_session=True)
    from skintrace_msgs.msg import HeatingPower
    listener = Listener('plant_death_test', domain_id=did)
    powers = listener.subscribe(HeatingPower, '/heating/power')
    try:
        wait_for(lambda: node_pid('ladrc_controller', mark) and node_pid('pipe_plant', mark),
                 60.0, what='the graph to run')
        listener.spin_until(lambda: len(powers) >= 2, 60.0, "the loop's first commands")
        first = node_pid('ladrc_controller', mark)
        os.kill(first, signal.SIGKILL)
        wait_for(lambda: node_pid('ladrc_controller', mark) not in (None, first), 30.0,
                 what='the controller to be respawned')
        n = len(powers)   # back in the loop: the respawned controller's commands
        listener.spin_until(lambda: len(powers) >= n + 2, 60.0,
                            "the respawned controller's commands")
        t0 = time.monotonic()
        os.kill(node_pid('pipe_plant', mark), signal.SIGKILL)
        up.wait(30.0)
        noticed_s = time.monotonic() - t0
    finally:
        listener.close()
        if up.poll() is None:
            os.killpg(up.pid, signal.SIGKILL)
            up.wait(10)
    out, err = up.communicate()
    assert up.returncode == 1, err[-2000:]
    assert 'pipe_plant exited with code -9' in err
    assert noticed_s < 5.0, noticed_s
