"""The fault campaign's quick run of the faults the independent temperature limiter answers
(bench/bench_faults.py --quick --faults kill_limiter,ground_fault,limiter_sensor_open,
current_while_off): under a CPU hog, real time at 50x, through the graph of
paper.launch.yaml; every target of the campaign (and the limiter acting within its
sample periods) is asserted one by one, so a failure names the target."""

import json
import os
import subprocess
import sys

import pytest

pytest.importorskip('rclpy')
pytest.importorskip('diagnostic_msgs.msg', reason='diagnostic_msgs is not installed '
                    '(requirements/ros.in: ros-jazzy-diagnostic-msgs)')

from rosgraph import TOP, fresh_domain_id, ros_env  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.graph, pytest.mark.slow]
FAULTS = ('kill_limiter', 'ground_fault', 'limiter_sensor_open', 'current_while_off')


def test_quick_limiter_fault_campaign_meets_the_targets():
    did = fresh_domain_id()
    res = subprocess.run([sys.executable, os.path.join(TOP, 'bench', 'bench_faults.py'),
                          '--quick', '--faults', ','.join(FAULTS), '--domain', str(did)],
                         env=ros_env(did), capture_output=True, text=True, timeout=500, cwd=TOP)
    lines = res.stdout.strip().splitlines()
    assert lines, res.stderr[-3000:]
    summary = json.loads(lines[-1])
    table = '\n'.join(lines[:-1])
    mode = summary['modes']['rt50']
    assert mode['error'] == '', (mode['error'], res.stderr[-3000:])
    for target, ok in mode['verdicts'].items():
        assert ok, f'{target} missed:\n{table}\n{res.stderr[-3000:]}'
    assert 'limiter_acts_in_time' in mode['verdicts']
    assert set(mode['faults']) == set(FAULTS)
    assert res.returncode == 0 and summary['ok'], table
