"""The live Foxglove view: foxglove_bridge serves the circuit's topics over the
Foxglove WebSocket protocol on loopback.

A WebSocket client (the `websockets` package) speaks the protocol as the
Foxglove app does: it reads the server's channel advertisements, subscribes
the temperature and the /diagnostics channels, decodes message-data frames
(opcode 0x01, uint32 subscription id, uint64 log time, CDR payload) with
rclpy's deserializer, and sees the close frame (code 1000) when the bridge is
stopped with SIGINT. Waits have deadlines. The test with Foxglove's own npm
client against a whole circuit is tests/test_foxglove_client.py.
"""

import json
import re
import socket
import struct
import time

import pytest

from rosgraph import NodeProcess, free_port, fresh_domain_id, ros_env, run_cli, wait_for

ws_client = pytest.importorskip('websockets.sync.client',
                                reason='websockets is not installed: no Foxglove bridge')
from websockets.exceptions import ConnectionClosed  # noqa: E402

import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from rclpy.qos import QoSProfile, qos_profile_sensor_data  # noqa: E402
from rclpy.serialization import deserialize_message  # noqa: E402
from sensor_msgs.msg import Temperature  # noqa: E402

SUBPROTOCOLS = ['foxglove.sdk.v1', 'foxglove.websocket.v1']


def test_bridge_serves_cdr_with_ros_schemas_and_closes_cleanly(tmp_path):
    domain = fresh_domain_id()
    env = ros_env(domain)
    bridge = NodeProcess('skintrace_bringup', 'foxglove_bridge', env, tmp_path,
                         params={'port': 0, 'topics': ['pipe/temperature', '/diagnostics'],
                                 'discovery_period_s': 0.2})
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node('fox_probe', context=ctx)
    pub = node.create_publisher(Temperature, 'pipe/temperature', qos_profile_sensor_data)
    diag = node.create_publisher(DiagnosticArray, '/diagnostics', QoSProfile(depth=10))
    try:
        port = {}

        def logged_port():
            m = re.search(r'ws://127\.0\.0\.1:(\d+)', bridge.output())
            if m:
                port['p'] = int(m.group(1))
            return bool(port) or bridge.poll() is not None

        wait_for(logged_port, 30.0, what='the bridge to log its port')
        assert bridge.poll() is None, bridge.output()
        wait_for(lambda: pub.get_subscription_count() >= 1 and diag.get_subscription_count() >= 1,
                 30.0, spin=lambda: time.sleep(0.02),
                 what='the bridge to subscribe the temperature and /diagnostics')
        with ws_client.connect(f'ws://127.0.0.1:{port["p"]}', subprotocols=SUBPROTOCOLS,
                               open_timeout=10) as ws:
            assert ws.subprotocol in SUBPROTOCOLS
            channels = {}
            deadline = time.monotonic() + 20.0
            while len(channels) < 2:
                assert time.monotonic() < deadline, f'advertised only {sorted(channels)}'
                frame = ws.recv(timeout=5.0)
                if isinstance(frame, str):
                    op = json.loads(frame)
                    if op.get('op') == 'advertise':
                        channels.update({ch['topic']: ch for ch in op['channels']})
            temp, dch = channels['/pipe/temperature'], channels['/diagnostics']
            assert (temp['encoding'], temp['schemaName'], temp['schemaEncoding']) == (
                'cdr', 'sensor_msgs/msg/Temperature', 'ros2msg')
            # the full definition, nested types included (as rosbag2 writes it into MCAP)
            assert temp['schema'].count('MSG: ') == 2   # std_msgs/Header, its Time
            assert 'MSG: builtin_interfaces/Time' in temp['schema']
            assert 'float64 temperature' in temp['schema']
            assert 'MSG: diagnostic_msgs/KeyValue' in dch['schema']
            ws.send(json.dumps({'op': 'subscribe',
                                'subscriptions': [{'id': 7, 'channelId': temp['id']},
                                                  {'id': 8, 'channelId': dch['id']}]}))
            got = {}
            k = 0
            deadline = time.monotonic() + 20.0
            while len(got) < 2:
                assert time.monotonic() < deadline, f'message data only for {sorted(got)}'
                msg = Temperature()
                msg.header.stamp.sec, msg.header.stamp.nanosec = 130 + k, 5
                msg.temperature = float('nan') if k % 2 else 79.25
                pub.publish(msg)
                d = DiagnosticArray()
                d.header.stamp.sec = 140 + k
                d.status = [DiagnosticStatus(level=DiagnosticStatus.WARN, name='ladrc_controller',
                                             message='high temperature alarm')]
                diag.publish(d)
                k += 1
                try:
                    frame = ws.recv(timeout=0.2)
                except TimeoutError:
                    continue
                if isinstance(frame, bytes) and frame[0] == 0x01:
                    sub_id, log_time = struct.unpack_from('<IQ', frame, 1)
                    cls = Temperature if sub_id == 7 else DiagnosticArray
                    m = deserialize_message(frame[13:], cls)
                    if sub_id == 8 or m.temperature == 79.25:
                        got[sub_id] = (log_time, m)
            # the log time is the message's stamp (sim time on the Foxglove timeline)
            log_time, m = got[7]
            assert m.temperature == 79.25 and m.header.stamp.nanosec == 5
            assert log_time == m.header.stamp.sec * 1_000_000_000 + 5
            log_time, m = got[8]
            assert m.status[0].message == 'high temperature alarm'
            assert log_time == m.header.stamp.sec * 1_000_000_000
            # SIGINT: a close frame with code 1000, and the process gone within 2 s
            t0 = time.monotonic()
            bridge.proc.send_signal(2)
            with pytest.raises(ConnectionClosed):
                while True:
                    ws.recv(timeout=5.0)
            assert ws.close_code == 1000
            assert bridge.wait(5.0) is not None
            stopped_s = time.monotonic() - t0
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        code = bridge.stop()
    assert code == 0, bridge.output()
    print(f'foxglove_bridge: close 1000 and exit {stopped_s:.2f} s after SIGINT')
    assert stopped_s < 2.0, f'bridge took {stopped_s:.2f} s to stop after SIGINT'


def test_up_with_foxglove_view_runs_and_exits_cleanly(tmp_path):
    env = ros_env(fresh_domain_id())
    res, summary = run_cli(['up', '--duration-s', '300', '--foxglove', str(free_port()),
                            '--json', '--log-dir', str(tmp_path / 'logs')], env)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    assert summary['exit_codes'].get('foxglove_bridge') == 0, summary['exit_codes']
    assert summary['steps'] == 30


def test_foxglove_port_out_of_range_is_a_clear_error(tmp_path):
    env = ros_env(fresh_domain_id())
    res, _ = run_cli(['up', '--foxglove', '70000', '--json',
                      '--log-dir', str(tmp_path / 'logs')], env)
    assert res.returncode != 0
    assert '--foxglove must lie in [1, 65535], got 70000' in res.stderr + res.stdout
    assert 'Traceback' not in res.stderr


def test_busy_port_is_one_line_and_exit_2(tmp_path):
    env = ros_env(fresh_domain_id())
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        s.listen()
        bridge = NodeProcess('skintrace_bringup', 'foxglove_bridge', env, tmp_path,
                             params={'port': s.getsockname()[1]})
        code = bridge.wait(60.0)
        out = bridge.output()
    bridge.stop()
    assert code == 2, out
    assert 'foxglove_bridge: error:' in out and 'address already in use' in out.lower(), out


def test_parameters_through_the_nodes_services_without_npm(tmp_path):
    """getParameters / setParameters / pushed updates against a node's own parameter
    services (a probe node in this process, with a range and a validator); the npm
    client test does the same against the whole circuit."""
    import threading

    from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    domain = fresh_domain_id()
    env = ros_env(domain)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node('fox_tuned', context=ctx)
    node.declare_parameter('gain', 2.0, ParameterDescriptor(floating_point_range=[
        FloatingPointRange(from_value=0.0, to_value=10.0)]))
    node.declare_parameter('mode', 'run')
    node.add_on_set_parameters_callback(lambda ps: SetParametersResult(
        successful=all(p.name != 'mode' or p.value in ('run', 'hold') for p in ps),
        reason='mode: must be one of run, hold'))
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    spinner = threading.Thread(target=ex.spin, daemon=True)
    spinner.start()
    bridge = NodeProcess('skintrace_bringup', 'foxglove_bridge', env, tmp_path,
                         params={'port': 0, 'topics': ['pipe/temperature'],
                                 'discovery_period_s': 0.2})
    try:
        port = {}

        def logged_port():
            m = re.search(r'ws://127\.0\.0\.1:(\d+)', bridge.output())
            if m:
                port['p'] = int(m.group(1))
            return bool(port) or bridge.poll() is not None

        wait_for(logged_port, 30.0, what='the bridge to log its port')
        assert bridge.poll() is None, bridge.output()
        with ws_client.connect(f'ws://127.0.0.1:{port["p"]}',
                               subprotocols=['foxglove.websocket.v1'], open_timeout=10) as ws:
            def reply(request_id, timeout_s=10.0):
                statuses = []
                deadline = time.monotonic() + timeout_s
                while True:
                    left = deadline - time.monotonic()
                    assert left > 0, f'no parameterValues {request_id}'
                    try:
                        op = json.loads(ws.recv(timeout=left))
                    except TimeoutError:
                        continue
                    if op.get('op') == 'status':
                        statuses.append(op)
                    if op.get('op') == 'parameterValues' and op.get('id') == request_id:
                        return {p['name']: p.get('value') for p in op['parameters']}, statuses

            # before any read: an integral JSON number for a double parameter is set as a
            # double (the bridge reads the type first; asked again until the bridge has
            # discovered the node's parameter services)
            deadline = time.monotonic() + 30.0
            k = 0
            while True:
                ws.send(json.dumps({'op': 'setParameters', 'id': f'first{k}', 'parameters': [
                    {'name': '/fox_tuned.gain', 'value': 3}]}))
                values, statuses = reply(f'first{k}')
                if '/fox_tuned.gain' in values:
                    break
                assert time.monotonic() < deadline, f'no /fox_tuned.gain in {statuses}'
                k += 1
                time.sleep(0.3)
            assert values == {'/fox_tuned.gain': 3.0}, (values, statuses)
            assert not statuses, statuses
            assert node.get_parameter('gain').value == 3.0
            assert node.get_parameter('gain').type_ == Parameter.Type.DOUBLE
            node.set_parameters([Parameter('gain', value=2.0)])
            # the bridge finds the node once its parameter services are discovered
            deadline = time.monotonic() + 30.0
            k = 0
            while True:
                ws.send(json.dumps({'op': 'getParameters', 'parameterNames': [],
                                    'id': f'all{k}'}))
                values, _ = reply(f'all{k}')
                if '/fox_tuned.gain' in values:
                    break
                assert time.monotonic() < deadline, f'no /fox_tuned.gain in {sorted(values)}'
                k += 1
                time.sleep(0.3)
            assert values['/fox_tuned.gain'] == 2.0 and values['/fox_tuned.mode'] == 'run'
            ws.send(json.dumps({'op': 'subscribeParameterUpdates',
                                'parameterNames': ['/fox_tuned.gain']}))
            # out of the descriptor's range; refused by the node's callback: old values kept
            ws.send(json.dumps({'op': 'setParameters', 'id': 'bad', 'parameters': [
                {'name': '/fox_tuned.gain', 'value': 50},
                {'name': '/fox_tuned.mode', 'value': 'fast'}]}))
            values, statuses = reply('bad')
            assert values == {'/fox_tuned.gain': 2.0, '/fox_tuned.mode': 'run'}
            text = ' | '.join(s['message'] for s in statuses)
            assert 'rejected by /fox_tuned' in text and 'must be one of run, hold' in text, text
            assert 'gain = 50.0 rejected' in text, text
            assert node.get_parameter('gain').value == 2.0
            # an integer JSON value for a double parameter is set as a double
            ws.send(json.dumps({'op': 'setParameters', 'id': 'ok', 'parameters': [
                {'name': '/fox_tuned.gain', 'value': 4}]}))
            values, statuses = reply('ok')
            assert values == {'/fox_tuned.gain': 4.0} and not statuses, statuses
            assert node.get_parameter('gain').value == 4.0
            # someone else changes it: pushed to the subscribed client
            node.set_parameters([Parameter('gain', value=6.5)])
            deadline = time.monotonic() + 10.0
            while True:
                left = deadline - time.monotonic()
                assert left > 0, 'no pushed parameterValues for gain = 6.5'
                try:
                    op = json.loads(ws.recv(timeout=left))
                except TimeoutError:
                    continue
                if op.get('op') == 'parameterValues' and 'id' not in op and any(
                        p['name'] == '/fox_tuned.gain' and p.get('value') == 6.5
                        for p in op['parameters']):
                    break
    finally:
        code = bridge.stop()
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    assert code == 0, bridge.output()
