"""skintrace_msgs: every type round-trips through rclpy serialization, and a
publisher and a subscriber in two processes exchange each message type."""

import math
import os
import subprocess
import sys
import textwrap

import pytest

rclpy = pytest.importorskip('rclpy')
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402
from skintrace_msgs.msg import (AppliedHeating, ControllerState, FlowMeasurement,  # noqa: E402
                                FrequencyCommand, HeatingEnable, HeatingPower, LimiterInputs,
                                LimiterState, PlantState)
from skintrace_msgs.srv import ResetTrip  # noqa: E402


def sample(cls):
    """A message of ``cls`` with every field set to a non-default value."""
    m = cls()
    m.header.stamp.sec = 1234
    m.header.stamp.nanosec = 567_000_000
    m.header.frame_id = 'circuit_3'
    for name, kind in m.get_fields_and_field_types().items():
        if name == 'header':
            continue
        if kind == 'double':
            setattr(m, name, 1.5 + len(name))
        elif kind == 'boolean':
            setattr(m, name, True)
        elif kind == 'string':
            setattr(m, name, f'value_of_{name}')
        elif kind == 'uint64':
            setattr(m, name, 2**40 + len(name))
        elif kind == 'uint32':
            setattr(m, name, 70000 + len(name))
        elif kind == 'sequence<string>':
            setattr(m, name, ['ground_fault', 'current_while_off'])
        elif kind == 'sequence<double>':
            setattr(m, name, [0.25, -3.0, 1e6])
        else:  # pragma: no cover - a new field type needs a case here
            raise AssertionError(f'no sample value for {name}: {kind}')
    return m


TYPES = [HeatingPower, FrequencyCommand, ControllerState, PlantState, AppliedHeating,
         FlowMeasurement, HeatingEnable, LimiterInputs, LimiterState]


@pytest.mark.ros
@pytest.mark.parametrize('cls', TYPES, ids=lambda c: c.__name__)
def test_round_trip(cls):
    m = sample(cls)
    back = deserialize_message(serialize_message(m), cls)
    assert back == m
    assert back != cls()  # the sample really differs from the default


@pytest.mark.ros
def test_units_in_every_field_comment():
    from ament_index_python.packages import get_package_share_directory
    share = get_package_share_directory('skintrace_msgs')
    for sub in ('msg', 'srv'):
        for name in os.listdir(os.path.join(share, sub)):
            if not name.endswith(('.msg', '.srv')):
                continue
            for line in open(os.path.join(share, sub, name), encoding='utf-8'):
                line = line.strip()
                if not line or line.startswith('#') or line == '---':
                    continue
                assert '#' in line, f'{name}: field without a comment: {line!r}'


@pytest.mark.ros
def test_reset_service_types():
    req = ResetTrip.Request(reason='operator')
    assert deserialize_message(serialize_message(req), ResetTrip.Request).reason == 'operator'
    resp = ResetTrip.Response(success=True, message='cleared')
    assert deserialize_message(serialize_message(resp), ResetTrip.Response) == resp


PUBLISHER = textwrap.dedent('''
    import sys, time
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy, DurabilityPolicy
    from test_interfaces import sample, TYPES
    rclpy.init()
    node = rclpy.create_node('interface_publisher')
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    pubs = [(node.create_publisher(c, '/test/' + c.__name__, qos), c) for c in TYPES]
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        for p, c in pubs:
            p.publish(sample(c))
        rclpy.spin_once(node, timeout_sec=0.1)
    ''')


@pytest.mark.ros
@pytest.mark.graph
def test_exchange_between_processes():
    from rosgraph import fresh_domain_id, ros_env, wait_for
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    did = fresh_domain_id()
    # the child imports this module (sample, TYPES) from its folder: PYTHONPATH
    env = ros_env(did)
    env['PYTHONPATH'] = os.pathsep.join([os.path.dirname(os.path.abspath(__file__))]
                                        + [p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p])
    proc = subprocess.Popen([sys.executable, '-c', PUBLISHER], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=did)
    try:
        node = rclpy.create_node('interface_subscriber', context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        got = {}
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
        for c in TYPES:
            node.create_subscription(c, '/test/' + c.__name__,
                                     lambda m, c=c: got.setdefault(c.__name__, m), qos)
        wait_for(lambda: len(got) == len(TYPES), 25.0, spin=lambda: ex.spin_once(0.05),
                 what='one message of every type from the other process')
        for c in TYPES:
            assert got[c.__name__] == sample(c)
        ex.shutdown()
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
        proc.kill()
        proc.wait(5)
    assert not math.isnan(got['ControllerState'].setpoint_c)
