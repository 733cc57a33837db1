"""The fault campaign's short version (bench/bench_faults.py --quick): under a CPU
hog on every core, real time at 50x, a controller kill, a link cut and a sensor
failure; every target of the campaign is checked by the script
(its exit code) and its JSON verdicts are asserted here one by one, so a failure
names the target."""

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


def test_quick_fault_campaign_meets_the_targets():
    did = fresh_domain_id()
    res = subprocess.run([sys.executable, os.path.join(TOP, 'bench', 'bench_faults.py'), '--quick',
                          '--domain', str(did)], env=ros_env(did), capture_output=True, text=True,
                         timeout=400, cwd=TOP)
    lines = res.stdout.strip().splitlines()
    assert lines, res.stderr[-3000:]
    summary = json.loads(lines[-1])
    table = '\n'.join(lines[:-1])
    mode = summary['modes']['rt50']
    assert mode['error'] == '', (mode['error'], res.stderr[-3000:])
    for target, ok in mode['verdicts'].items():
        assert ok, (f'{target} missed:\n{table}\nexit codes at the stop: {mode.get("stop_codes")}'
                    f'\n{res.stderr[-3000:]}')
    assert set(mode['faults']) == {'kill_controller', 'link_cut', 'sensor_failure'}
    assert res.returncode == 0 and summary['ok'], table
