"""The launch_testing suite (tests/launch/*.launch.py) under launch_testing's own runner,
`launch_test`, one file per test: start, ready, run, exit codes, kill and respawn,
recording, tuning with the real `ros2` CLI. Runs wherever launch_testing is installed
(an apt Jazzy; `make test UPSTREAM_ROS=DIR`); elsewhere one skip line says why."""

import os
import pathlib
import time

import pytest

from realtools import missing, run_tool, tool_env
from rosgraph import fresh_domain_id, ros_env

HERE = pathlib.Path(__file__).resolve().parent
FILES = sorted((HERE / 'launch').glob('*.launch.py'))

pytestmark = [pytest.mark.ros, pytest.mark.graph, pytest.mark.slow]

if missing():
    pytest.skip(f'launch_testing suite ({len(FILES)} files) not run: {missing()}',
                allow_module_level=True)


@pytest.mark.parametrize('path', FILES, ids=[p.name for p in FILES])
def test_launch_file(path, tmp_path, request):
    env = tool_env(ros_env(fresh_domain_id()), tmp_path)
    env['SKINTRACE_LT_DIR'] = str(tmp_path)
    # the launch files import the tests' helpers (realtools, rosgraph) from tests/
    env['PYTHONPATH'] = os.pathsep.join([os.path.dirname(os.path.abspath(__file__))]
                                        + [p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p])
    t0 = time.monotonic()
    rc, out = run_tool(['launch_test', str(path)], env, tmp_path / 'launch_test.log', 600,
                       cwd=str(tmp_path))
    wall = time.monotonic() - t0
    print(f'{path.name}: launch_test exit {rc} in {wall:.1f} s')
    assert rc == 0, out[-6000:]
    # the runner ran active and post-shutdown tests, all passed
    assert out.count('\nOK') >= 2 or out.count('OK\n') >= 2, out[-3000:]
    # every node stopped on launch's SIGINT: its escalation (SIGTERM after
    # sigterm_timeout, then SIGKILL) was never needed; a SIGTERM'd skintrace node
    # still exits 0, so the exit codes alone would not show it
    escalated = [ln for ln in out.splitlines()
                 if "sending signal 'SIGTERM'" in ln or "sending signal 'SIGKILL'" in ln]
    assert not escalated, '\n'.join(escalated) + '\n' + out[-3000:]
