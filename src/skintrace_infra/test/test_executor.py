"""SampleExecutor keeps rclpy's executor contract for what skintrace nodes use.

Every behaviour test runs with both SampleExecutor and rclpy's
SingleThreadedExecutor: the reference for "correct" is rclpy's own executor.
Each test has its own context and ROS domain; waits have deadlines.
"""

import os
import threading

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('FASTDDS_BUILTIN_TRANSPORTS', 'UDPv4')

rclpy = pytest.importorskip('rclpy')

from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult  # noqa: E402
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.parameter_client import AsyncParameterClient  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from rclpy.task import Future  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402

from skintrace_infra.executor import SampleExecutor, make_executor  # noqa: E402

KINDS = ('sample', 'single_threaded')


from rosgraph import fresh_domain_id as _next_domain, spin_until  # noqa: E402  (the harness)


@pytest.fixture
def ctx():
    c = rclpy.Context()
    rclpy.init(context=c, domain_id=_next_domain())
    yield c
    rclpy.try_shutdown(context=c)


def test_make_executor_kinds(ctx, monkeypatch):
    assert isinstance(make_executor('sample', context=ctx), SampleExecutor)
    assert isinstance(make_executor('single_threaded', context=ctx), SingleThreadedExecutor)
    monkeypatch.setenv('SKINTRACE_EXECUTOR', 'single_threaded')
    assert isinstance(make_executor(context=ctx), SingleThreadedExecutor)
    monkeypatch.setenv('SKINTRACE_EXECUTOR', 'events')
    with pytest.raises(ValueError, match='SKINTRACE_EXECUTOR'):
        make_executor(context=ctx)


@pytest.mark.parametrize('kind', KINDS)
def test_subscription_gets_every_message_in_order(ctx, kind):
    node = rclpy.create_node('ex_sub', context=ctx)
    ex = make_executor(kind, context=ctx)
    ex.add_node(node)
    got = []
    qos = QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(Float64, 'x', lambda m: got.append(m.data), qos)
    pub = node.create_publisher(Float64, 'x', qos)
    spin_until(ex, lambda: pub.get_subscription_count() >= 1)
    for i in range(100):
        pub.publish(Float64(data=float(i)))
    spin_until(ex, lambda: len(got) >= 100)
    assert got == [float(i) for i in range(100)]
    ex.shutdown()
    node.destroy_node()


@pytest.mark.parametrize('kind', KINDS)
def test_timer_fires_and_self_destroying_timer_fires_once(ctx, kind):
    node = rclpy.create_node('ex_timer', context=ctx)
    ex = make_executor(kind, context=ctx)
    ex.add_node(node)
    ticks, once = [], []
    node.create_timer(0.005, lambda: ticks.append(1))

    def one_shot():
        once.append(1)
        node.destroy_timer(t1)

    t1 = node.create_timer(0.001, one_shot)
    spin_until(ex, lambda: len(ticks) >= 5)
    assert once == [1]
    ex.shutdown()
    node.destroy_node()


@pytest.mark.parametrize('kind', KINDS)
def test_entity_created_in_a_callback_is_served(ctx, kind):
    node = rclpy.create_node('ex_dyn', context=ctx)
    ex = make_executor(kind, context=ctx)
    ex.add_node(node)
    got, made = [], []
    qos = QoSProfile(depth=10)

    def make():
        if not made:
            made.append(node.create_subscription(Float64, 'late', lambda m: got.append(m.data),
                                                 qos))

    node.create_timer(0.001, make)
    pub = node.create_publisher(Float64, 'late', qos)
    spin_until(ex, lambda: made and pub.get_subscription_count() >= 1)
    pub.publish(Float64(data=7.0))
    spin_until(ex, lambda: got == [7.0])
    ex.shutdown()
    node.destroy_node()


@pytest.mark.parametrize('kind', KINDS)
def test_parameter_services_answer_and_reject(ctx, kind):
    """The standard parameter services through the executor: get, set, a rejected set."""
    server = rclpy.create_node('ex_param_server', context=ctx)
    server.declare_parameter('gain', 1.0, ParameterDescriptor(description='test gain'))

    def check(params):
        for p in params:
            if p.name == 'gain' and p.value < 0:
                return SetParametersResult(successful=False, reason='gain must be >= 0')
        return SetParametersResult(successful=True)

    server.add_on_set_parameters_callback(check)
    ex = make_executor(kind, context=ctx)
    ex.add_node(server)
    client_node = rclpy.create_node('ex_param_client', context=ctx)
    cex = SingleThreadedExecutor(context=ctx)
    cex.add_node(client_node)
    client = AsyncParameterClient(client_node, 'ex_param_server')
    spin_until(ex, lambda: client.services_are_ready(), others=(cex,))

    f = client.set_parameters([Parameter('gain', Parameter.Type.DOUBLE, -1.0)])
    spin_until(ex, f.done, others=(cex,))
    res = f.result().results[0]
    assert not res.successful and res.reason == 'gain must be >= 0'
    f = client.set_parameters([Parameter('gain', Parameter.Type.DOUBLE, 2.5)])
    spin_until(ex, f.done, others=(cex,))
    assert f.result().results[0].successful
    f = client.get_parameters(['gain'])
    spin_until(ex, f.done, others=(cex,))
    assert f.result().values[0].double_value == 2.5
    assert server.get_parameter('gain').value == 2.5
    cex.shutdown()
    ex.shutdown()
    client_node.destroy_node()
    server.destroy_node()


@pytest.mark.parametrize('kind', KINDS)
def test_spin_until_future_complete_and_coroutine_callbacks(ctx, kind):
    node = rclpy.create_node('ex_future', context=ctx)
    ex = make_executor(kind, context=ctx)
    ex.add_node(node)
    done = Future()
    gate = Future()
    trace = []

    async def waits_for_gate():
        trace.append('start')
        value = await gate
        trace.append(value)

    state = {'n': 0}

    def tick():
        state['n'] += 1
        if state['n'] == 1:
            ex.create_task(waits_for_gate)
        elif state['n'] == 5:
            gate.set_result('gate')
        elif state['n'] == 10:
            done.set_result(42)

    node.create_timer(0.002, tick)
    rclpy.spin_until_future_complete(node, done, executor=ex, timeout_sec=10.0)
    assert done.result() == 42
    spin_until(ex, lambda: trace == ['start', 'gate'])
    ex.shutdown()
    node.destroy_node()


@pytest.mark.parametrize('kind', KINDS)
def test_context_shutdown_ends_spin(kind):
    """rclpy.spin returns (or raises ExternalShutdownException) once the context shuts
    down from inside a callback; checked in a thread joined with a deadline."""
    c = rclpy.Context()
    rclpy.init(context=c, domain_id=_next_domain())
    node = rclpy.create_node('ex_shutdown', context=c)
    ex = make_executor(kind, context=c)
    node.create_timer(0.01, lambda: rclpy.try_shutdown(context=c))
    outcome = []

    def run():
        try:
            rclpy.spin(node, executor=ex)
            outcome.append('returned')
        except ExternalShutdownException:
            outcome.append('external shutdown')

    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(10.0)
    assert not t.is_alive(), 'spin did not end after the context shut down'
    assert outcome in (['returned'], ['external shutdown'])
    assert not c.ok()
