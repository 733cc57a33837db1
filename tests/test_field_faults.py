"""Faults over the wire that need the circuit's state through them, in a file of their
own (pytest-xdist runs it beside tests/test_field_graph.py): a latched drive fault and
its reset service; an open-circuit sensor of three and a killed, respawned converter
bridge. ``./skintrace up --launch field.launch.yaml`` with the simulated field device
(tests/rosgraph.py FieldUp). Never above setpoint + 2 K through a fault.
"""

import os
import signal

import pytest

rclpy = pytest.importorskip('rclpy')

from rosgraph import FieldUp as Up, Listener, node_pid  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.graph, pytest.mark.slow]


def test_latched_fault_waits_for_the_reset_service(tmp_path):
    """A drive fault is latched: the heating stays off (the pipe cools) and no
    automatic reset happens until ~/reset_fault is called; then the circuit recovers."""
    from sensor_msgs.msg import Temperature
    from rclpy.qos import qos_profile_sensor_data
    from skintrace_msgs.srv import ResetTrip
    # at R = 10, as the other fault runs: the reset, the drive's restart and the
    # controller's bumpless restart after the gap are timed in wall seconds, which at 20
    # under the suite's load span samples (a run there tripped after the reset)
    up = Up(tmp_path, 1200, r=10.0, device_args='--fault fault@300:77')
    node = Listener('field_fault_test', up.domain)
    try:
        temps = []
        node.subscribe(Temperature, '/pipe/temperature', lambda m: temps.append(
            (m.header.stamp.sec, m.temperature)), qos_profile_sensor_data)
        # the fault takes the heating off: the pipe falls well below the setpoint
        node.spin_until(lambda: temps and temps[-1][0] > 200 and temps[-1][1] < 70.0, 120.0,
                        'the pipe to cool after the fault')
        t_cool = temps[-1][0]
        # no automatic reset: 10 more samples still cooling
        node.spin_until(lambda: temps[-1][0] >= t_cool + 100, 60.0, '10 more samples')
        assert temps[-1][1] < 70.0
        client = node.node.create_client(ResetTrip, '/converter_bridge/reset_fault')
        node.spin_until(lambda: client.service_is_ready(), 30.0, 'the reset service')
        fut = client.call_async(ResetTrip.Request(reason='test'))
        node.spin_until(fut.done, 30.0, 'the reset answer')
        assert fut.result().success, fut.result().message
        assert 'rising edge' in fut.result().message
    finally:
        node.close()
    s, text = up.finish()
    assert s['ok'], text
    assert abs(s['final_measured_c'] - 80.0) <= 0.5, s
    assert s['max_measured_c'] <= 82.0


def test_open_circuit_sensor_vote_carries_on_and_respawned_bridge(tmp_path):
    """Input 2 of 3 goes open circuit (the median of the other two carries on: no
    invalid sample); the converter bridge is killed and respawned (launch respawn) and
    the circuit keeps 80 C."""
    # at R = 10, as the wire-fault test: the respawned bridge's start-up is wall time, and
    # at 20 under the suite's load it spans several samples
    up = Up(tmp_path, 1200, r=10.0, device_args='--fault open@300:2')
    node = Listener('field_kill_test', up.domain)
    try:
        from sensor_msgs.msg import Temperature
        from rclpy.qos import qos_profile_sensor_data
        temps = []
        node.subscribe(Temperature, '/pipe/temperature', lambda m: temps.append(
            m.header.stamp.sec), qos_profile_sensor_data)
        node.spin_until(lambda: temps and temps[-1] >= 600, 120.0, 'sim time 600 s')
    finally:
        node.close()
    # the converter bridge: a child of the runner on this test's domain (its pid from /proc)
    pid = node_pid('converter_bridge', f'ROS_DOMAIN_ID={up.domain}')
    assert pid is not None, 'converter_bridge process not found'
    os.kill(pid, signal.SIGKILL)
    s, text = up.finish()
    assert s['ok'], text
    assert s['restarts'].get('converter_bridge', 0) >= 1, s['restarts']
    assert s['invalid_samples'] == 0
    assert s['max_measured_c'] <= 82.0
    assert abs(s['final_measured_c'] - 80.0) <= 0.5, s
