"""The real `ros2 launch` on both launch files, verbatim as docs/running.md shows them: each
ends by itself (on_exit: shutdown) with every process exiting 0 and a complete bag
(record:=true), and the what-if replay of the recorded bag answers every sample once;
a run until Ctrl-C (duration_s:=0) stopped as a terminal stops it (SIGINT to the whole
process group: every node gets it from the terminal and again from launch) ends with
every process exiting 0, without a traceback, and a closed bag; the commissioning
experiment ends by itself with every command recorded; and for every launch file the
project's reader (what `./skintrace up` starts) gives the processes, node names,
namespaces, arguments, parameter files and typed parameters `ros2 launch` gives.
Runs wherever the upstream tools are installed (apt Jazzy, `make test UPSTREAM_ROS=DIR`);
elsewhere one skip line says why."""

import os
import re

import pytest

from realtools import died, missing, run_tool, tool_env
from rosgraph import fresh_domain_id, mcap_stamps, ros_env

pytestmark = [pytest.mark.ros, pytest.mark.graph, pytest.mark.slow]

if missing():
    pytest.skip(f'real-CLI tests not run: {missing()}', allow_module_level=True)

STEPS = 30


#: the processes of paper.launch.yaml (container:=false): plant, controller, commander,
#: the independent temperature limiter and, recording, the recorder
PAPER_PROCESSES = ['bag_recorder', 'frequency_commander', 'ladrc_controller', 'pipe_plant',
                   'temperature_limiter']


def finished_cleanly(out):
    """The names of the processes ``ros2 launch`` reported as finished cleanly (exit 0),
    sorted."""
    return sorted(re.findall(r'\[INFO\] \[(\S+)-\d+\]: process has finished cleanly', out))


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
    assert finished_cleanly(out) == PAPER_PROCESSES, out[-4000:]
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
    # docs/running.md's `paper.launch.yaml duration_s:=0  # until Ctrl-C`, recording; Ctrl-C once
    # the loop runs (the controller has left init on its first sample)
    env = tool_env(ros_env(fresh_domain_id()), tmp_path)
    bag = tmp_path / 'bag'
    rc, out, dead = ros2_launch(['paper.launch.yaml', 'duration_s:=0', 'record:=true',
                                 f'record_dir:={bag}', *extra], env, tmp_path / 'launch.log',
                                timeout_s=180,
                                interrupt_when=lambda o: 'mode init -> run' in o)
    assert rc == 0 and not dead and 'Traceback' not in out, out[-6000:]
    assert finished_cleanly(out) == (['node_container'] if extra else PAPER_PROCESSES), \
        out[-4000:]
    # and each on the SIGINTs: launch never had to escalate to SIGTERM or SIGKILL
    assert "sending signal 'SIGTERM'" not in out and "sending signal 'SIGKILL'" not in out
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


# (launch file, arguments) as docs/running.md and the launch files' headers run them
PARITY_CASES = [
    ('paper.launch.yaml', {}),
    ('paper.launch.yaml', {'duration_s': '0', 'mode': 'realtime', 'real_time_factor': '20.0',
                           'record': 'true', 'record_dir': 'runs/bag', 'rt_priority': '10',
                           'foxglove': 'true', 'start_paused': 'true'}),
    ('paper.launch.yaml', {'container': 'true', 'duration_s': '300', 'record': 'true',
                           'record_dir': 'runs/bag'}),
    ('whatif.launch.yaml', {'bag': 'runs/bag1', 'tuning': 'fast', 'record': 'true',
                            'record_dir': 'runs/whatif1'}),
    # ({tmp}: the test's folder, where the two parameter files are written)
    ('commission.launch.yaml', {'plant_config': '{tmp}/p.yaml',
                                'exciter_config': '{tmp}/e.yaml'}),
    ('commission.launch.yaml', {'plant_config': '{tmp}/p.yaml', 'exciter_config': '{tmp}/e.yaml',
                                'record': 'false', 'duration_s': '1500'}),
    ('field.launch.yaml', {}),
    ('commission_field.launch.yaml', {'config': '{tmp}/p.yaml', 'port': '15098',
                                      'real_time_factor': '20.0', 'duration_s': '600.0',
                                      'device_args': '--sensor-noise-c 0.1 --seed 3'}),
    ('commission_field.launch.yaml', {'config': '{tmp}/p.yaml', 'device': 'false',
                                      'host': '10.0.0.20', 'port': '502', 'sim_clock': 'false',
                                      'record': 'false'}),
    ('field.launch.yaml', {'real_time_factor': '20.0', 'duration_s': '300', 'port': '15099',
                           'device_args': '--fault drop@100:30 --inputs 2',
                           'record': 'true', 'record_dir': 'runs/bag'}),
]


def test_ros2_launch_field_ends_by_itself_with_a_complete_bag(tmp_path):
    # the field circuit under ros2 launch: the simulated device is a process of the
    # launch; temperature_bridge (on_exit: shutdown) ends it at duration_s, every sample
    # of the circuit's sim time in the bag
    import socket
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        port = s.getsockname()[1]
    env = tool_env(ros_env(fresh_domain_id()), tmp_path)
    bag = tmp_path / 'bag'
    rc, out, dead = ros2_launch(['field.launch.yaml', f'duration_s:={STEPS * 10}',
                                 'real_time_factor:=40.0', f'port:={port}', 'record:=true',
                                 f'record_dir:={bag}'], env, tmp_path / 'field.log')
    assert rc == 0 and not dead, out[-4000:]
    assert 'was required: shutting down launched system' in out, out[-4000:]
    stamps = mcap_stamps(bag)
    want = [k * 10 * 10**9 for k in range(STEPS)]
    assert sorted(set(stamps['/pipe/temperature'])) == want


def _launched_commands(tmp_path, launch, args, processes):
    """What `ros2 launch` starts for ``launch`` with ``args``: {(executable, node name,
    namespace): (arguments before --ros-args, parameter files, {parameter: value})}; the
    root namespace is '' (launch_ros passes ``__ns:=/`` for a ``namespace`` that is
    empty, the project's reader passes none: the same node). Every process
    is replaced by a prefix (launch's --launch-prefix) that writes its command line and
    waits; once launch has started as many as it reported and at least ``processes``,
    Ctrl-C ends them (their exit codes say nothing here). The parameters launch_ros
    passes are read from the launch_params_* files it writes into TMPDIR."""
    import yaml
    env = tool_env(ros_env(fresh_domain_id()), tmp_path)
    argv_dir = tmp_path / 'argv'
    argv_dir.mkdir()
    prefix = tmp_path / 'record_argv.sh'
    prefix.write_text('#!/bin/sh\nprintf "%s\\n" "$@" > "$ARGV_DIR/$$.tmp"\n'
                      'mv "$ARGV_DIR/$$.tmp" "$ARGV_DIR/$$.argv"\nexec sleep 120\n')
    prefix.chmod(0o755)
    env['ARGV_DIR'] = str(argv_dir)

    def all_written(out):
        n = len(list(argv_dir.glob('*.argv')))
        return n >= processes and n == out.count('process started with pid')
    rc, out, _dead = ros2_launch([launch, *(f'{k}:={v}' for k, v in args.items()),
                                  '--launch-prefix', str(prefix)], env,
                                 tmp_path / 'launch.log', timeout_s=120,
                                 interrupt_when=all_written)
    assert all_written(out), out[-3000:]
    got = {}
    for path in argv_dir.glob('*.argv'):
        argv = path.read_text().splitlines()
        cut = argv.index('--ros-args')
        name, namespace, files, params, keys = None, '', [], {}, []
        ros = argv[cut + 1:]
        for flag, value in zip(ros[::2], ros[1::2]):
            if flag == '-r' and value.startswith('__node:='):
                name = value.split(':=', 1)[1]
            elif flag == '-r' and value.startswith('__ns:='):
                namespace = _namespace(value.split(':=', 1)[1])
            elif flag == '--params-file' and os.path.basename(value).startswith('launch_params_'):
                # keyed '/**', or by the node's full name when the node has a namespace
                with open(value, encoding='utf-8') as fh:
                    (key, body), = yaml.safe_load(fh).items()
                params.update(body['ros__parameters'])
                keys.append(key)
            elif flag == '--params-file':
                files.append(value)
            else:
                raise AssertionError(f'unexpected {flag} {value} in {argv}')
        assert set(keys) <= {'/**', f'{namespace}/{name}'}, (keys, argv)
        got[(os.path.basename(argv[0]), name, namespace)] = (argv[1:cut], files, params)
    return got


def _namespace(ns):
    """``ns`` as '/a/b', the root namespace as ''."""
    ns = (ns or '').strip('/')
    return '/' + ns if ns else ''


def _typed(params):
    return {k: (type(v).__name__, v) for k, v in params.items()}


@pytest.mark.parametrize('launch, args', PARITY_CASES,
                         ids=[f'{f}-{i}' for i, (f, _a) in enumerate(PARITY_CASES)])
def test_the_project_reader_starts_what_ros2_launch_starts(tmp_path, launch, args):
    # the same processes, node names, namespaces, arguments, parameter files and typed
    # parameters under `./skintrace up` (the project's launch reader) as under `ros2 launch`
    from skintrace_bringup.launch_file import load, resolve_launch_path
    args = {k: v.format(tmp=tmp_path) for k, v in args.items()}
    for name in ('p.yaml', 'e.yaml'):
        (tmp_path / name).write_text('/**:\n  ros__parameters: {use_sim_time: true}\n')
    specs, _ = load(resolve_launch_path(launch), args)
    real = _launched_commands(tmp_path, launch, args, len(specs))
    ours = {(s.executable, s.name, _namespace(s.namespace)):
            (list(s.args), list(s.param_files), s.params) for s in specs}
    assert sorted(ours) == sorted(real)
    for key, (argv, files, params) in real.items():
        o_argv, o_files, o_params = ours[key]
        assert o_argv == argv, key
        assert o_files == files, key
        assert _typed(o_params) == _typed(params), key
