"""The real `ros2 launch` on both launch files, verbatim as README.md shows them: each
ends by itself (on_exit: shutdown) with every process exiting 0 and a complete bag
(record:=true), and the what-if replay of the recorded bag answers every sample once;
a run until Ctrl-C (duration_s:=0) stopped as a terminal stops it (SIGINT to the whole
process group: every node gets it from the terminal and again from launch) ends with
every process exiting 0, without a traceback, and a closed bag.
Runs wherever the upstream tools are installed (apt Jazzy, `make test UPSTREAM_ROS=DIR`);
elsewhere one skip line says why."""

import os
import pathlib
import re
import signal
import subprocess

import pytest

from realtools import missing, tool_env
from rosgraph import fresh_domain_id, ros_env, wait_for

pytestmark = [pytest.mark.ros, pytest.mark.graph, pytest.mark.slow]

if missing():
    pytest.skip(f'real-CLI tests not run: {missing()}', allow_module_level=True)

STEPS = 30


def decoded_stamps(bag):
    """{topic: [stamp ns of each message]} decoded by mcap-ros2-support."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    out = {}
    (path,) = pathlib.Path(bag).glob('*.mcap')
    with open(path, 'rb') as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for _s, channel, _m, msg in reader.iter_decoded_messages():
            st = msg.clock if channel.topic == '/clock' else msg.header.stamp
            out.setdefault(channel.topic, []).append(st.sec * 10**9 + st.nanosec)
    return out


def ros2_launch(args, env, timeout_s=300):
    res = subprocess.run(['ros2', 'launch', 'skintrace_bringup', *args], env=env,
                         capture_output=True, text=True, timeout=timeout_s)
    out = res.stdout + res.stderr
    died = re.findall(r'process has died \[pid \d+, exit code (-?\d+)', out)
    return res, out, died


def test_ros2_launch_paper_then_whatif_end_by_themselves_with_complete_bags(tmp_path):
    env = tool_env(ros_env(fresh_domain_id()), tmp_path)
    bag = tmp_path / 'bag'
    res, out, died = ros2_launch(['paper.launch.yaml', f'duration_s:={STEPS * 10}',
                                  'record:=true', f'record_dir:={bag}'], env)
    assert res.returncode == 0 and not died, out[-4000:]
    assert 'process[pipe_plant-1] was required: shutting down launched system' in out
    assert out.count('process has finished cleanly') == 4, out[-4000:]
    stamps = decoded_stamps(bag)
    want = [k * 10 * 10**9 for k in range(STEPS)]
    for topic in ('/pipe/temperature', '/pipe/state', '/heating/power', '/heating/frequency',
                  '/ladrc_controller/state', '/clock'):
        assert sorted(set(stamps[topic])) == want, topic

    out_dir = tmp_path / 'whatif'
    res, out, died = ros2_launch(['whatif.launch.yaml', f'bag:={bag}', 'tuning:=fast',
                                  'record:=true', f'record_dir:={out_dir}'], env)
    assert res.returncode == 0 and not died, out[-4000:]
    assert 'process[bag_player-1] was required: shutting down launched system' in out
    replay = decoded_stamps(out_dir)
    # the player replays the recorded temperatures as recorded (a lockstep sample the
    # plant published twice is there twice) and the what-if controller answers every
    # sample, and nothing else
    assert replay['/pipe/temperature'] == stamps['/pipe/temperature']
    assert sorted(set(replay['/heating/power'])) == want


@pytest.mark.parametrize('extra', [[], ['container:=true']], ids=['nodes', 'container'])
def test_ctrl_c_in_the_terminal_every_process_exits_0(tmp_path, extra):
    env = tool_env(ros_env(fresh_domain_id()), tmp_path)
    bag = tmp_path / 'bag'
    log = tmp_path / 'launch.log'
    cmd = ['ros2', 'launch', 'skintrace_bringup', 'paper.launch.yaml', 'duration_s:=0',
           'record:=true', f'record_dir:={bag}', *extra]
    with open(log, 'wb') as fh:
        # its own process group, as a shell runs a foreground job: Ctrl-C is a SIGINT
        # to the group (launch and every node it started), and launch passes it on
        proc = subprocess.Popen(cmd, env=env, stdout=fh, stderr=subprocess.STDOUT,
                                start_new_session=True)
    try:
        # the loop runs: the controller has left init on its first sample
        wait_for(lambda: 'mode init -> run' in log.read_text(errors='replace'), 120,
                 what=lambda: f'the loop to run:\n{log.read_text(errors="replace")[-3000:]}')
        os.killpg(proc.pid, signal.SIGINT)
        rc = proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    out = log.read_text(errors='replace')
    died = re.findall(r'process has died \[pid \d+, exit code (-?\d+)', out)
    assert rc == 0 and not died and 'Traceback' not in out, out[-6000:]
    assert out.count('process has finished cleanly') == (1 if extra else 4), out[-4000:]
    assert list(bag.glob('*.mcap')) and (bag / 'metadata.yaml').exists(), out[-3000:]
