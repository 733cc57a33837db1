"""The node container (skintrace_bringup.container) in this test's process: two
circuits of the paper launch on one executor, one of them with a node whose
callback raises. The faulting node's circuit is stopped and reported; the other
circuit runs to its end and equals the in-process simulation."""

import os
import threading

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')

from rclpy.node import Node  # noqa: E402
from skintrace_infra.executor import SampleExecutor  # noqa: E402
from skintrace_bringup import container as container_mod  # noqa: E402
from skintrace_bringup.container import EXIT_FAULT, EXIT_OK, Container, spec_to_dict  # noqa: E402
from skintrace_bringup.launch_file import NodeSpec, load, resolve_launch_path  # noqa: E402
from skintrace_bringup.scenario import load_scenario  # noqa: E402
from skintrace_msgs.msg import PlantState  # noqa: E402
from skintrace_bringup.graph import STATE_READER_QOS as STATE_QOS  # noqa: E402  (every sample)

from rosgraph import fresh_domain_id, wait_for  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.graph]


class Boom(Node):
    """A node whose first timer callback raises (a programming error in a node)."""

    def __init__(self, **kwargs):
        super().__init__('boom', **kwargs)
        self.create_timer(0.05, self._tick)

    def _tick(self):
        raise ZeroDivisionError('boom')


def circuit_specs(ns, duration_s='300.0'):
    specs, resolved = load(resolve_launch_path('paper.launch.yaml'), {'duration_s': duration_s})
    for s in specs:
        s.namespace = ns + s.namespace
        s.remaps.append(('/clock', ns + '/clock'))
    return specs, resolved


def test_fault_of_one_circuit_does_not_stop_the_other(monkeypatch):
    monkeypatch.setitem(container_mod.NODE_CLASSES, ('tests', 'boom'), 'test_container:Boom')
    good, resolved = circuit_specs('/circuit_1')
    bad, _ = circuit_specs('/circuit_2')
    bad.append(NodeSpec(package='tests', executable='boom', name='boom', namespace='/circuit_2'))
    entries = [spec_to_dict(s) for s in good + bad]
    did = fresh_domain_id()
    monkeypatch.setenv('ROS_DOMAIN_ID', str(did))
    rclpy.init(domain_id=did)
    logs = []
    c = Container(entries, log=logs.append)
    ex, stop, spinner = SampleExecutor(), threading.Event(), None
    try:
        c.build()
        # the same names and namespaces as separate processes
        names = {(n.get_namespace(), n.get_name()) for n in (m.node for m in c.members)}
        assert ('/circuit_1', 'pipe_plant') in names and ('/circuit_2', 'boom') in names
        # one executor and thread per circuit
        assert sorted(c.circuits) == ['circuit_1', 'circuit_2']
        watcher = rclpy.create_node('container_watcher')
        states = {}
        watcher.create_subscription(PlantState, '/circuit_1/pipe/state',
                                    lambda m: states.__setitem__(m.step, m), STATE_QOS)
        ex.add_node(watcher)
        spinner = threading.Thread(target=lambda: [ex.spin_once(timeout_sec=0.05)
                                                   for _ in iter(stop.is_set, True)])
        spinner.start()
        c.spin()
        status = c.status()
        ref = load_scenario(resolved['config']).simulate(300.0)
        wait_for(lambda: len(states) >= len(ref), 10.0, what='the last PlantState of circuit 1')
    finally:
        stop.set()
        if spinner is not None:
            spinner.join()
        c.close()
        ex.shutdown()
        rclpy.try_shutdown()
    assert status['circuit_2/boom'] == EXIT_FAULT
    assert any('circuit_2/boom raised ZeroDivisionError' in t for t in logs), logs
    assert all(status[k] == EXIT_OK for k in status if k.startswith('circuit_1/'))
    # circuit 2 was stopped at once: its plant never reached its end, and the
    # unharmed circuit 1 ran every sample of its 300 s, equal to the in-process loop
    assert sorted(states) == list(range(len(ref)))
    true = np.array([states[k].true_temperature_c for k in sorted(states)])
    np.testing.assert_allclose(true, ref.true_c, rtol=0, atol=1e-9)


def test_ros2_launch_container_true_runs_one_process_equal_to_simulate(tmp_path):
    """The real `ros2 launch` with the launch argument container:=true: one process
    (node_container) runs the plant, controller, commander and recorder, ends by itself
    (on_exit: shutdown), and its bag holds every sample, equal to the in-process loop."""
    from realtools import missing, run_tool, tool_env
    from rosgraph import ros_env
    why = missing()
    if why:
        pytest.skip(f'ros2 launch container:=true not run: {why}')
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    steps = 30
    bag = tmp_path / 'bag'
    env = tool_env(ros_env(fresh_domain_id()), tmp_path)
    rc, out = run_tool(['ros2', 'launch', 'skintrace_bringup', 'paper.launch.yaml',
                        'container:=true', f'duration_s:={steps * 10}', 'record:=true',
                        f'record_dir:={bag}'], env, tmp_path / 'launch.log', 300)
    assert rc == 0, out[-4000:]
    started = sorted(set(__import__('re').findall(r'\[INFO\] \[(\w+)-\d+\]: process started', out)))
    assert started == ['node_container'], out[-4000:]
    assert 'process[node_container-1] was required: shutting down launched system' in out
    assert out.count('process has finished cleanly') == 1, out[-4000:]
    (path,) = bag.glob('*.mcap')
    true_c = {}
    with open(path, 'rb') as fh:
        for _s, channel, _m, msg in make_reader(fh, decoder_factories=[DecoderFactory()]) \
                .iter_decoded_messages(topics=['/pipe/state']):
            true_c[msg.step] = msg.true_temperature_c
    _, resolved = load(resolve_launch_path('paper.launch.yaml'), {})
    ref = load_scenario(resolved['config']).simulate(steps * 10.0)
    assert sorted(true_c) == list(range(len(ref)))
    np.testing.assert_allclose([true_c[k] for k in sorted(true_c)], ref.true_c, rtol=0, atol=1e-9)


def test_up_container_two_circuits_record_complete_bags(tmp_path):
    """`skintrace up --container --circuits 2 --record DIR`: both circuits in one process
    (one executor each), each with its own recorder, each bag complete and equal to the
    in-process loop (the recording graph test of the processes mode, in the container)."""
    import json
    import subprocess
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosgraph import ros_env
    steps = 30
    top = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    rec = tmp_path / 'rec'
    res = subprocess.run([os.path.join(top, 'skintrace'), 'up', '--container', '--circuits', '2',
                          '--record', str(rec), '--duration-s', str(steps * 10), '--json',
                          '--log-dir', str(tmp_path / 'logs')],
                         env=ros_env(fresh_domain_id()), capture_output=True, text=True,
                         timeout=300, cwd=top)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    summary = json.loads(res.stdout.strip().splitlines()[-1])
    assert summary['container'] and summary['ok'] and summary['steps'] == 2 * steps
    assert set(summary['exit_codes']) == {'node_container'} | {
        f'circuit_{i}/{n}' for i in (1, 2)
        for n in ('pipe_plant', 'ladrc_controller', 'frequency_commander', 'temperature_limiter',
                  'bag_recorder')}
    assert set(summary['exit_codes'].values()) == {0}
    ref = load_scenario(summary['config']).simulate(steps * 10.0)
    for i in (1, 2):
        (path,) = (rec / f'circuit_{i}').glob('*.mcap')
        true_c, counts = {}, {}
        with open(path, 'rb') as fh:
            for _s, channel, _m, msg in make_reader(
                    fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
                counts[channel.topic] = counts.get(channel.topic, 0) + 1
                if channel.topic.endswith('/pipe/state'):
                    true_c[msg.step] = msg.true_temperature_c
        assert sorted(true_c) == list(range(steps)), (i, counts)
        np.testing.assert_allclose([true_c[k] for k in sorted(true_c)], ref.true_c, rtol=0,
                                   atol=1e-9)
        for topic in ('pipe/temperature', 'heating/power', 'heating/frequency'):
            assert counts[f'/circuit_{i}/{topic}'] >= steps, (i, counts)
