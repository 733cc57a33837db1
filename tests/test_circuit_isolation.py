"""Process mode isolates circuits as container mode does: with `up --circuits 2`, a
SIGKILL of /circuit_2/pipe_plant stops circuit 2 only; circuit 1 runs to its end, and
the run says which circuit stopped (exit 1)."""

import os
import signal
import subprocess

import pytest

pytest.importorskip('rclpy', reason='rclpy (ROS 2) is not installed: circuit isolation test '
                                    'NOT RUN')

from rosgraph import (SKINTRACE, TOP, fresh_domain_id, node_pid, ros_env,  # noqa: E402
                      wait_for)

pytestmark = [pytest.mark.ros, pytest.mark.graph, pytest.mark.slow]


def test_one_circuits_plant_dies_the_other_circuit_runs_on(tmp_path):
    import json
    mark = f'SKINTRACE_ISOLATION_TEST={tmp_path}'
    env = ros_env(fresh_domain_id(), SKINTRACE_ISOLATION_TEST=str(tmp_path))
    up = subprocess.Popen([SKINTRACE, 'up', '--circuits', '2', '--duration-s', '300',
                           '--real-time-factor', '20', '--log-dir', str(tmp_path / 'logs'),
                           '--json'], env=env, cwd=TOP, stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True, start_new_session=True)
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from skintrace_bringup.graph import STATE_READER_QOS
    from skintrace_msgs.msg import PlantState
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=int(env['ROS_DOMAIN_ID']))
    node = rclpy.create_node('isolation_watcher', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    seen = []
    node.create_subscription(PlantState, '/circuit_2/pipe/state', seen.append, STATE_READER_QOS)
    try:
        # the run is going: circuit 2 has published a few samples
        wait_for(lambda: len(seen) >= 3, 90.0, spin=lambda: ex.spin_once(0.05),
                 what="circuit 2's samples")
        os.kill(node_pid('pipe_plant', mark, '__ns:=/circuit_2'), signal.SIGKILL)
        out, err = up.communicate(timeout=120)
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        if up.poll() is None:
            os.killpg(up.pid, signal.SIGKILL)
            up.wait(10)
    summary = json.loads(out.strip().splitlines()[-1])
    assert up.returncode == 1, err[-2000:]
    assert summary['ok'] is False and summary['error'] is None, summary['error']
    assert any(p.startswith('circuit circuit_2 stopped: circuit_2/pipe_plant exited with '
                            'code -9') for p in summary['problems']), summary['problems']
    first, second = summary['per_circuit']
    assert first['steps'] == 30 and first['lost_samples'] == 0, first
    assert second['steps'] < 30
