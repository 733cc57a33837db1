"""A node that cannot start says why, through `./skintrace up`.

- A node that exits on its configuration (exit code 2, its one error line) before
  it ever ran: `up` stops at once, well inside its discovery deadline, and its
  error names the node and quotes the node's own line.
- A node that keeps crashing before it ever acts: respawned with a growing delay,
  announced as crash-looping, and the discovery timeout names it first.
"""

import re
import time

import pytest

pytest.importorskip('rclpy')

from rosgraph import TOP, fresh_domain_id, ros_env, run_cli  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.graph]


def test_a_configuration_error_stops_up_at_once_with_the_nodes_own_line(tmp_path):
    missing = tmp_path / 'moved' / 'model.yaml'
    params = tmp_path / 'params.yaml'
    params.write_text(''.join(f'/**/{node}:\n  ros__parameters:\n    plant_preset: {missing}\n'
                              for node in ('ladrc_controller', 'frequency_commander')))
    t0 = time.monotonic()
    res, summary = run_cli(['up', '--arg', f'config:={params}', '--duration-s', '100',
                            '--ready-timeout-s', '60', '--json',
                            '--log-dir', str(tmp_path / 'logs')],
                           ros_env(fresh_domain_id()), timeout_s=120)
    wall = time.monotonic() - t0
    assert res.returncode == 1, res.stderr[-2000:]
    assert wall < 30.0, wall                      # not the 60 s discovery deadline
    assert 2 in summary['exit_codes'].values(), summary['exit_codes']
    assert summary['restarts'] == {}              # not respawned
    err = summary['error']
    node = err.split(' ', 1)[0]                   # whichever of the two failed first
    assert node in ('ladrc_controller', 'frequency_commander'), err
    assert summary['exit_codes'][node] == 2
    assert err.startswith(f'{node} exited with code 2 before it ever ran'), err
    assert f"{node}: error: model file '{missing}' does not exist" in err, err
    assert 'not discovered' not in err
    assert f'{node}: error: model file' in res.stderr


def test_a_node_that_keeps_crashing_is_crash_looping_with_a_growing_delay(tmp_path):
    """The commander's launch-prefix makes every start exit with code 1 at once."""
    src = (TOP + '/src/skintrace_bringup/launch/paper.launch.yaml')
    text = open(src, encoding='utf-8').read()
    crash = '        launch-prefix: "python3 -c \'raise SystemExit(1)\'"\n'
    text, n = re.subn(r'(        exec: frequency_commander\n(?:        .*\n)*?)'
                      r'        respawn_delay: 2\.0\n',
                      lambda m: m.group(1) + '        respawn_delay: 0.2\n' + crash, text)
    assert n == 1
    launch = tmp_path / 'crash.launch.yaml'
    launch.write_text(text)
    res, summary = run_cli(['up', '--launch', str(launch), '--duration-s', '100',
                            '--ready-timeout-s', '8', '--json',
                            '--log-dir', str(tmp_path / 'logs')],
                           ros_env(fresh_domain_id()), timeout_s=120)
    assert res.returncode == 1, res.stderr[-2000:]
    delays = [float(x) for x in re.findall(
        r'frequency_commander exited with code 1; respawning in ([0-9.]+) s', res.stderr)]
    assert delays[:4] == [0.2, 0.4, 0.8, 1.6], res.stderr[-3000:]
    assert 'crash-looping: 3 starts in a row ended before it acted' in res.stderr
    err = summary['error']
    assert err.startswith('frequency_commander is crash-looping ('), err
    assert 'graph not discovered within --ready-timeout-s' in err
    assert summary['crash_looping']['frequency_commander'] >= 3


def _children(pid):
    """{pid: command line} of the processes whose parent is ``pid``."""
    import os
    out = {}
    for entry in os.listdir('/proc'):
        if not entry.isdigit():
            continue
        try:
            with open(f'/proc/{entry}/stat') as fh:
                ppid = int(fh.read().rsplit(')', 1)[1].split()[1])
            if ppid == pid:
                with open(f'/proc/{entry}/cmdline', 'rb') as fh:
                    out[int(entry)] = fh.read().replace(b'\0', b' ').decode(errors='replace')
        except (OSError, ValueError, IndexError):
            continue
    return out


def test_a_node_killed_again_and_again_after_acting_comes_back_after_its_delay(tmp_path):
    """SIGKILL the controller of a running `up` four times, each time once its new
    process has answered samples: every respawn comes after the launch file's 2 s,
    never crash-looping."""
    import json
    import os
    import signal
    import subprocess
    from rosgraph import SKINTRACE, Listener
    from skintrace_msgs.msg import ControllerState
    did = fresh_domain_id()
    up = subprocess.Popen([SKINTRACE, 'up', '--mode', 'realtime', '--real-time-factor', '50',
                           '--arg', 'duration_s:=0.0', '--json', '--log-dir', str(tmp_path / 'logs')],
                          env=ros_env(did), cwd=TOP, stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True, start_new_session=True)
    lis = Listener('kill_watch', domain_id=did)
    states = lis.subscribe(ControllerState, '/ladrc_controller/state')
    try:
        killed = set()
        for i in range(4):
            def controller():
                pids = [p for p, cmd in _children(up.pid).items()
                        if '/ladrc_controller ' in cmd and p not in killed]
                return pids[0] if pids else None
            lis.spin_until(lambda: controller() is not None, 60.0, what='a controller process')
            pid = controller()
            n = len(states)
            # it has acted: new controller states after its start (and the runner saw them)
            lis.spin_until(lambda: len(states) > n + 3, 60.0, what=f'controller {i} acting')
            os.kill(pid, signal.SIGKILL)
            killed.add(pid)
        lis.spin_until(lambda: controller() is not None, 60.0, what='the last respawn')
    finally:
        lis.close()
        up.send_signal(signal.SIGINT)
        out, err = up.communicate(timeout=60)
    delays = [float(x) for x in re.findall(
        r'ladrc_controller exited with code -9; respawning in ([0-9.]+) s', err)]
    assert delays == [2.0] * 4, err[-3000:]
    assert 'crash-looping' not in err
    summary = json.loads(out.strip().splitlines()[-1])
    assert summary['restarts'] == {'ladrc_controller': 4}
    assert summary['crash_looping'] == {}
