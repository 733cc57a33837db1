"""The live Foxglove view: foxglove_bridge serves the circuit's topics over the
Foxglove WebSocket protocol on loopback.

A WebSocket client (the `websockets` package) speaks the protocol as the
Foxglove app does: it reads the server's channel advertisements, subscribes the
temperature channel and decodes a message-data frame (opcode 0x01, uint32
subscription id, uint64 log time, JSON payload). Waits have deadlines.
"""

import json
import re
import socket
import struct
import time

import pytest

from rosgraph import NodeProcess, fresh_domain_id, ros_env, run_cli, wait_for

foxglove = pytest.importorskip('foxglove')
ws_client = pytest.importorskip('websockets.sync.client')

import rclpy  # noqa: E402
from rclpy.qos import qos_profile_sensor_data  # noqa: E402
from sensor_msgs.msg import Temperature  # noqa: E402

SUBPROTOCOLS = ['foxglove.sdk.v1', 'foxglove.websocket.v1']


def free_port():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def test_bridge_serves_temperature_over_foxglove_websocket(tmp_path):
    domain = fresh_domain_id()
    env = ros_env(domain)
    bridge = NodeProcess('skintrace_bringup', 'foxglove_bridge', env, tmp_path,
                         params={'port': 0, 'topics': ['pipe/temperature']})
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node('fox_probe', context=ctx)
    pub = node.create_publisher(Temperature, 'pipe/temperature', qos_profile_sensor_data)
    try:
        port = {}

        def logged_port():
            m = re.search(r'ws://127\.0\.0\.1:(\d+)', bridge.output())
            if m:
                port['p'] = int(m.group(1))
            return bool(port) or bridge.poll() is not None

        wait_for(logged_port, 30.0, what='the bridge to log its port')
        assert bridge.poll() is None, bridge.output()
        wait_for(lambda: pub.get_subscription_count() >= 1, 30.0,
                 spin=lambda: time.sleep(0.02), what='the bridge to subscribe the temperature')
        with ws_client.connect(f'ws://127.0.0.1:{port["p"]}', subprotocols=SUBPROTOCOLS,
                               open_timeout=10) as ws:
            channel = None
            deadline = time.monotonic() + 20.0
            while channel is None:
                assert time.monotonic() < deadline, 'no advertisement of /pipe/temperature'
                frame = ws.recv(timeout=5.0)
                if isinstance(frame, str):
                    op = json.loads(frame)
                    if op.get('op') == 'advertise':
                        for ch in op['channels']:
                            if ch['topic'] == '/pipe/temperature':
                                channel = ch
            assert channel['encoding'] == 'json'
            ws.send(json.dumps({'op': 'subscribe',
                                'subscriptions': [{'id': 7, 'channelId': channel['id']}]}))
            got = None
            k = 0
            deadline = time.monotonic() + 20.0
            while got is None:
                assert time.monotonic() < deadline, 'no message data frame'
                msg = Temperature()
                msg.header.stamp.sec, msg.header.stamp.nanosec = 130 + k, 5
                msg.temperature = 79.25
                pub.publish(msg)
                k += 1
                try:
                    frame = ws.recv(timeout=0.2)
                except TimeoutError:
                    continue
                if isinstance(frame, bytes) and frame[0] == 0x01:
                    sub_id, log_time = struct.unpack_from('<IQ', frame, 1)
                    got = (sub_id, log_time, json.loads(frame[13:]))
        sub_id, log_time, payload = got
        assert sub_id == 7
        assert payload['temperature'] == 79.25
        # the log time is the message's stamp (sim time on the Foxglove timeline)
        stamp = payload['header']['stamp']
        assert log_time == stamp['sec'] * 1_000_000_000 + stamp['nanosec']
        assert stamp['sec'] >= 130 and stamp['nanosec'] == 5
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        code = bridge.stop()
    assert code == 0, bridge.output()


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
    assert '--foxglove takes a port 1..65535' in res.stderr + res.stdout
