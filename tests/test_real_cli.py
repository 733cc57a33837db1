"""The real `ros2 launch` on both launch files, verbatim as README.md shows them: each
ends by itself (on_exit: shutdown) with every process exiting 0 and a complete bag
(record:=true), and the what-if replay of the recorded bag answers every sample once;
a run until Ctrl-C (duration_s:=0) stopped as a terminal stops it (SIGINT to the whole
process group: every node gets it from the terminal and again from launch) ends with
every process exiting 0, without a traceback, and a closed bag.
Runs wherever the upstream tools are installed (apt Jazzy, `make test UPSTREAM_ROS=DIR`);
elsewhere one skip line says why."""

import pytest

from realtools import died, missing, run_tool, tool_env
from rosgraph import fresh_domain_id, mcap_stamps, ros_env

pytestmark = [pytest.mark.ros, pytest.mark.graph, pytest.mark.slow]

if missing():
    pytest.skip(f'real-CLI tests not run: {missing()}', allow_module_level=True)

STEPS = 30


def ros2_launch(args, env, log_path, timeout_s=300, interrupt_when=None):
    """`ros2 launch skintrace_bringup ARGS` (realtools.run_tool); returns (exit code,
    output, exit codes of the processes launch reported as died)."""
    rc, out = run_tool(['ros2', 'launch', 'skintrace_bringup', *args], env, log_path,
                       timeout_s, interrupt_when=interrupt_when)
    return rc, out, died(out)


def test_ros2_launch_paper_then_whatif_end_by_themselves_with_complete_bags(tmp_path):
    env = tool_env(ros_env(fresh_domain_id()), tmp_path)
    bag = tmp_path / 'bag'
    rc, out, dead = ros2_launch(['paper.launch.yaml', f'duration_s:={STEPS * 10}',
                                 'record:=true', f'record_dir:={bag}'], env,
                                tmp_path / 'paper.log')
    assert rc == 0 and not dead, out[-4000:]
    assert 'process[pipe_plant-1] was required: shutting down launched system' in out
    assert out.count('process has finished cleanly') == 4, out[-4000:]
    stamps = mcap_stamps(bag)
    want = [k * 10 * 10**9 for k in range(STEPS)]
    for topic in ('/pipe/temperature', '/pipe/state', '/heating/power', '/heating/frequency',
                  '/ladrc_controller/state', '/clock'):
        assert sorted(set(stamps[topic])) == want, topic

    out_dir = tmp_path / 'whatif'
    rc, out, dead = ros2_launch(['whatif.launch.yaml', f'bag:={bag}', 'tuning:=fast',
                                 'record:=true', f'record_dir:={out_dir}'], env,
                                tmp_path / 'whatif.log')
    assert rc == 0 and not dead, out[-4000:]
    assert 'process[bag_player-1] was required: shutting down launched system' in out
    replay = mcap_stamps(out_dir)
    # the player replays the recorded temperatures as recorded (a lockstep sample the
    # plant published twice is there twice) and the what-if controller answers every
    # sample, and nothing else
    assert replay['/pipe/temperature'] == stamps['/pipe/temperature']
    assert sorted(set(replay['/heating/power'])) == want


@pytest.mark.parametrize('extra', [[], ['container:=true']], ids=['nodes', 'container'])
def test_ctrl_c_in_the_terminal_every_process_exits_0(tmp_path, extra):
    # README's `paper.launch.yaml duration_s:=0  # until Ctrl-C`, recording; Ctrl-C once
    # the loop runs (the controller has left init on its first sample)
    env = tool_env(ros_env(fresh_domain_id()), tmp_path)
    bag = tmp_path / 'bag'
    rc, out, dead = ros2_launch(['paper.launch.yaml', 'duration_s:=0', 'record:=true',
                                 f'record_dir:={bag}', *extra], env, tmp_path / 'launch.log',
                                timeout_s=180,
                                interrupt_when=lambda o: 'mode init -> run' in o)
    assert rc == 0 and not dead and 'Traceback' not in out, out[-6000:]
    assert out.count('process has finished cleanly') == (1 if extra else 4), out[-4000:]
    assert list(bag.glob('*.mcap')) and (bag / 'metadata.yaml').exists(), out[-3000:]


def test_ros2_launch_commission_experiment_ends_by_itself_with_every_command(tmp_path):
    # the experiment graph of `./skintrace commission` under ros2 launch, with the two
    # parameter files the command writes: it ends when the exciter has ended (it ran until
    # Ctrl-C: nothing was marked on_exit, the recorder lived on), and the plant waited
    # for the exciter and the recorder (start_paused was true by default: the plant
    # waited forever for a paused:=false only the project's runner sends)
    import yaml
    samples = 40
    env = tool_env(ros_env(fresh_domain_id()), tmp_path)
    plant, exciter, bag = tmp_path / 'plant.yaml', tmp_path / 'exciter.yaml', tmp_path / 'bag'
    plant.write_text(yaml.safe_dump({'/**/pipe_plant': {'ros__parameters': {
        'preset': 'physical', 'sample_period_s': 10.0, 'f_max_hz': 300.0,
        'mode': 'lockstep'}}}))
    exciter.write_text(yaml.safe_dump({'/**/exciter': {'ros__parameters': {
        'use_sim_time': True, 'experiment': 'open_loop', 'sample_period_s': 10.0,
        'f_max_hz': 300.0, 'setpoint_c': 80.0, 'max_temperature_c': 90.0,
        'max_samples': samples, 'status_file': str(tmp_path / 'status.json')}}}))
    rc, out, dead = ros2_launch(['commission.launch.yaml', f'plant_config:={plant}',
                                 f'exciter_config:={exciter}', f'record_dir:={bag}'], env,
                                tmp_path / 'launch.log', timeout_s=180)
    assert rc == 0 and not dead, out[-4000:]
    assert 'process[exciter-2] was required: shutting down launched system' in out, out[-4000:]
    assert out.count('process has finished cleanly') == 3, out[-4000:]
    stamps = mcap_stamps(bag)
    want = [k * 10 * 10**9 for k in range(samples)]
    # (the plant may have published the sample after the exciter's last command)
    assert sorted(set(stamps['/pipe/temperature']))[:samples] == want
    # every sample's command is in the bag (the identification refuses a bag without)
    assert sorted(set(stamps['/heating/frequency'])) == want
