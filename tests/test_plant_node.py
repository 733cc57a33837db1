"""pipe_plant as a separate process: lockstep temperatures equal the simulator's
(same seed, same commands), ground truth on /pipe/state, clean exit at duration."""

import pytest

rclpy = pytest.importorskip('rclpy')

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import qos_profile_sensor_data  # noqa: E402
from sensor_msgs.msg import Temperature  # noqa: E402
from skintrace_msgs.msg import FrequencyCommand, PlantState  # noqa: E402
from skintrace_infra.qos import COMMAND_QOS, STATE_QOS  # noqa: E402
from skintrace_infra.stamps import time_to_ns  # noqa: E402
from skintrace_plant.simulator import PlantConfig, PlantSimulator  # noqa: E402

from skintrace_bringup.graph import ParamClient, graph_ready  # noqa: E402

from rosgraph import NodeProcess, fresh_domain_id, ros_env, wait_for  # noqa: E402


def schedule_hz(k):
    return 120.0 + 15.0 * (k % 7)


@pytest.fixture
def ros_context():
    did = fresh_domain_id()
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=did)
    yield did, ctx
    rclpy.try_shutdown(context=ctx)


@pytest.mark.ros
@pytest.mark.graph
@pytest.mark.parametrize('disturbance', ['input', 'output_noise'])
def test_lockstep_plant_matches_simulator(ros_context, tmp_path, disturbance):
    did, ctx = ros_context
    steps = 40
    params = dict(preset='paper', noise_std_c=0.3, noise_seed=11, disturbance=disturbance,
                  duration_s=10.0 * steps, republish_period_s=0.2, paused=True)
    node = rclpy.create_node('plant_tester', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    temps, states = {}, {}
    pub = node.create_publisher(FrequencyCommand, '/heating/frequency', COMMAND_QOS)

    def on_temp(msg):
        t = time_to_ns(msg.header.stamp)
        k = t // 10_000_000_000
        temps.setdefault(k, msg.temperature)
        cmd = FrequencyCommand()
        cmd.header.stamp = msg.header.stamp
        cmd.frequency_hz = schedule_hz(k)
        pub.publish(cmd)

    node.create_subscription(Temperature, '/pipe/temperature', on_temp, qos_profile_sensor_data)
    node.create_subscription(PlantState, '/pipe/state',
                             lambda m: states.setdefault(m.step, m), STATE_QOS)
    plant = NodeProcess('skintrace_plant', 'pipe_plant', ros_env(did), tmp_path, params=params)
    try:
        expect = {'/pipe/temperature': (1, 1), '/pipe/state': (1, 1), '/heating/frequency': (1, 1)}
        wait_for(lambda: graph_ready(node, expect), 20.0, spin=lambda: ex.spin_once(0.05),
                 what='the plant and the tester to discover each other')
        result = ParamClient(node, ex, '/pipe_plant').set({'paused': False})
        assert result == {'paused': (True, '')}
        wait_for(lambda: plant.poll() is not None, 60.0, spin=lambda: ex.spin_once(0.05),
                 what='pipe_plant to finish its duration')
        wait_for(lambda: len(states) >= steps, 5.0, spin=lambda: ex.spin_once(0.05),
                 what='all PlantState messages')
    finally:
        code = plant.stop()
        ex.shutdown()
        node.destroy_node()
    assert code == 0, plant.output()
    sim = PlantSimulator(PlantConfig(preset='paper', noise_std_c=0.3, seed=11,
                                     disturbance=disturbance))
    for k in range(steps):
        assert temps[k] == pytest.approx(sim.measurement(), abs=1e-12), k
        rec = sim.step(schedule_hz(k))
        assert states[k].true_temperature_c == pytest.approx(rec.true_temperature_c, abs=1e-12)
        assert states[k].applied_power_w == pytest.approx(rec.power_w, rel=1e-12)
    # the simulated temperatures really are noisy and delayed (not a constant)
    assert len({round(v, 6) for v in temps.values()}) > steps // 2


@pytest.mark.ros
@pytest.mark.graph
def test_lockstep_plant_logs_and_holds_without_commands(ros_context, tmp_path):
    """No command for the current sample: after command_timeout_s of wall time the
    plant logs it and keeps holding (sim time stands still, nothing is applied);
    it keeps re-publishing the sample it waits on."""
    did, ctx = ros_context
    node = rclpy.create_node('hold_tester', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    temps, states = [], []
    node.create_subscription(Temperature, '/pipe/temperature', temps.append,
                             qos_profile_sensor_data)
    node.create_subscription(PlantState, '/pipe/state', states.append, STATE_QOS)
    plant = NodeProcess('skintrace_plant', 'pipe_plant', ros_env(did), tmp_path,
                        params=dict(command_timeout_s=0.5, republish_period_s=0.2))
    try:
        wait_for(lambda: 'holding the loop' in plant.output(), 30.0,
                 spin=lambda: ex.spin_once(0.05), what='the plant to log that it holds')
        wait_for(lambda: len(temps) >= 3, 10.0, spin=lambda: ex.spin_once(0.05),
                 what='the waiting sample to be re-published')
        assert plant.poll() is None
        assert not states                                  # nothing was applied
        assert {time_to_ns(t.header.stamp) for t in temps} == {0}   # sim time stands still
    finally:
        code = plant.stop()
        ex.shutdown()
        node.destroy_node()
    assert code == 0
