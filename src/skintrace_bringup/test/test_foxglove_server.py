"""The Foxglove WebSocket server without ROS: a fake backend, a `websockets` client.

Checks the handshake for each accepted subprotocol (and the 400 for none or a
foreign one), serverInfo, advertise/subscribe/message data, time frames,
parameter get/set/subscribe with the backend's answers and reasons, service
calls and their failures, protocol errors as status messages, and the close
(close frame with code 1000, thread gone within the deadline). Every wait has
a deadline.
"""

import concurrent.futures
import json
import struct
import threading
import time

import pytest

ws_client = pytest.importorskip('websockets.sync.client',
                                reason='websockets is not installed: the Foxglove server '
                                       'cannot be tested')
from websockets.exceptions import ConnectionClosed, InvalidStatus  # noqa: E402

from skintrace_bringup.foxglove_ws import protocol as fp  # noqa: E402
from skintrace_bringup.foxglove_ws.server import FoxgloveServer  # noqa: E402


class FakeBackend:
    """Parameters in a dict; 'limit' must stay in [0, 10] (the node's validation)."""

    def __init__(self):
        self.values = {'/n.limit': (fp.DOUBLE, 5.0), '/n.mode': (fp.STRING, 'run')}
        self.calls = []
        self.lock = threading.Lock()

    def _entries(self, names):
        return [fp.to_foxglove_parameter(n, *self.values[n]) for n in names if n in self.values]

    def get_parameters(self, names):
        names = names or sorted(self.values)
        missing = [f'{n}: unknown' for n in names if n not in self.values]
        return self._entries(names), missing

    def set_parameters(self, entries):
        fut = concurrent.futures.Future()   # answered from another thread, like the node

        def work():
            errors = []
            for e in entries:
                ptype, value = fp.from_foxglove_parameter(e, self.values[e['name']][0])
                if e['name'] == '/n.limit' and not 0 <= value <= 10:
                    errors.append(f'{e["name"]} rejected: must lie in [0, 10]')
                    continue
                with self.lock:
                    self.values[e['name']] = (ptype, value)
            fut.set_result((self._entries([e['name'] for e in entries]), errors))
        threading.Thread(target=work).start()
        return fut

    def call_service(self, name, encoding, payload):
        self.calls.append((name, encoding, payload))
        if payload == b'fail':
            raise RuntimeError('refused')
        return b'ok:' + payload


@pytest.fixture
def server():
    srv = FoxgloveServer('test server', port=0, backend=FakeBackend(),
                         metadata={'ROS_DISTRO': 'jazzy'}, request_timeout_s=2.0)
    srv.start()
    yield srv
    srv.stop()


def recv_until(ws, predicate, timeout_s=5.0):
    """Frames until ``predicate(frame)`` is true; returns that frame (JSON decoded)."""
    deadline = time.monotonic() + timeout_s
    while True:
        left = deadline - time.monotonic()
        assert left > 0, 'expected frame not received in time'
        frame = ws.recv(timeout=left)
        if isinstance(frame, str):
            frame = json.loads(frame)
        if predicate(frame):
            return frame


def is_op(op):
    return lambda f: isinstance(f, dict) and f.get('op') == op


@pytest.mark.parametrize('subprotocol', fp.SUBPROTOCOLS)
def test_each_subprotocol_is_accepted_and_gets_server_info(server, subprotocol):
    with ws_client.connect(f'ws://127.0.0.1:{server.port}', subprotocols=[subprotocol],
                           open_timeout=5) as ws:
        assert ws.subprotocol == subprotocol
        info = recv_until(ws, is_op('serverInfo'))
        assert set(info['capabilities']) == {'parameters', 'parametersSubscribe', 'time',
                                             'services'}
        assert info['supportedEncodings'] == ['cdr']
        assert info['metadata']['ROS_DISTRO'] == 'jazzy'
        adv = recv_until(ws, is_op('advertise'))
        assert adv['channels'] == []


def test_no_or_a_foreign_subprotocol_is_refused(server):
    for offered in (None, ['chat.v2']):
        with pytest.raises(InvalidStatus) as err:
            ws_client.connect(f'ws://127.0.0.1:{server.port}', subprotocols=offered,
                              open_timeout=5)
        assert err.value.response.status_code == 400


def test_subscribe_gets_message_data_with_the_log_time_and_time_frames(server):
    cid = server.add_channel('/pipe/temperature', 'cdr', 'sensor_msgs/msg/Temperature',
                             'float64 temperature', 'ros2msg')
    with ws_client.connect(f'ws://127.0.0.1:{server.port}', subprotocols=['foxglove.websocket.v1'],
                           open_timeout=5) as ws:
        adv = recv_until(ws, lambda f: is_op('advertise')(f) and f['channels'])
        ch = adv['channels'][0]
        assert (ch['id'], ch['topic'], ch['encoding'], ch['schemaName'], ch['schemaEncoding']) == (
            cid, '/pipe/temperature', 'cdr', 'sensor_msgs/msg/Temperature', 'ros2msg')
        ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [{'id': 42, 'channelId': cid}]}))
        deadline = time.monotonic() + 5.0
        got = None
        while got is None:
            assert time.monotonic() < deadline, 'no message data'
            server.broadcast_time(1_000_000_000)
            server.publish(cid, 1_000_000_005, b'\x00\x01\x00\x00abcd')
            try:
                frame = ws.recv(timeout=0.2)
            except TimeoutError:
                continue
            if isinstance(frame, bytes) and frame[0] == fp.OP_MESSAGE_DATA:
                got = frame
        sub, log_time = struct.unpack_from('<IQ', got, 1)
        assert (sub, log_time, got[13:]) == (42, 1_000_000_005, b'\x00\x01\x00\x00abcd')
        t = recv_until(ws, lambda f: isinstance(f, bytes) and f[0] == fp.OP_TIME)
        assert struct.unpack_from('<Q', t, 1)[0] == 1_000_000_000
        # a second subscription of the same channel, or to no channel, is an error status
        ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [{'id': 43, 'channelId': cid},
                                                                 {'id': 44, 'channelId': 999}]}))
        st = recv_until(ws, is_op('status'))
        assert st['level'] == fp.STATUS_ERROR
        assert 'already subscribed' in st['message'] and 'no channel 999' in st['message']


def test_parameters_get_set_reject_and_subscribe(server):
    url = f'ws://127.0.0.1:{server.port}'
    with ws_client.connect(url, subprotocols=['foxglove.sdk.v1'], open_timeout=5) as ws, \
            ws_client.connect(url, subprotocols=['foxglove.websocket.v1'], open_timeout=5) as other:
        ws.send(json.dumps({'op': 'getParameters', 'parameterNames': [], 'id': 'all'}))
        vals = recv_until(ws, is_op('parameterValues'))
        assert vals['id'] == 'all'
        assert {p['name']: p['value'] for p in vals['parameters']} == {'/n.limit': 5.0,
                                                                      '/n.mode': 'run'}
        # a value the backend (the node) rejects: the reason as a warning, the old value back
        ws.send(json.dumps({'op': 'setParameters', 'id': 's1',
                            'parameters': [{'name': '/n.limit', 'value': 50}]}))
        st = recv_until(ws, is_op('status'))
        assert st['level'] == fp.STATUS_WARNING and 'must lie in [0, 10]' in st['message']
        vals = recv_until(ws, is_op('parameterValues'))
        assert vals['id'] == 's1' and vals['parameters'][0]['value'] == 5.0
        # a valid one; pushed to a client subscribed to it, not to one that is not
        other.send(json.dumps({'op': 'subscribeParameterUpdates', 'parameterNames': ['/n.limit']}))
        time.sleep(0.05)   # let the subscription land before the update below (no data race)
        ws.send(json.dumps({'op': 'setParameters', 'id': 's2',
                            'parameters': [{'name': '/n.limit', 'value': 7}]}))
        vals = recv_until(ws, is_op('parameterValues'))
        assert vals['parameters'][0] == {'name': '/n.limit', 'value': 7.0, 'type': 'float64'}
        server.publish_parameter_values([fp.to_foxglove_parameter('/n.limit', fp.DOUBLE, 7.0),
                                         fp.to_foxglove_parameter('/n.mode', fp.STRING, 'x')])
        pushed = recv_until(other, is_op('parameterValues'))
        assert [p['name'] for p in pushed['parameters']] == ['/n.limit']
        assert 'id' not in pushed


def test_service_calls_answer_or_fail_with_the_reason(server):
    sid = server.add_service('/ladrc_controller/reset_trip', 'skintrace_msgs/srv/ResetTrip',
                             ('skintrace_msgs/srv/ResetTrip_Request', 'string reason'),
                             ('skintrace_msgs/srv/ResetTrip_Response', 'bool success'))
    with ws_client.connect(f'ws://127.0.0.1:{server.port}', subprotocols=['foxglove.websocket.v1'],
                           open_timeout=5) as ws:
        adv = recv_until(ws, is_op('advertiseServices'))
        svc = adv['services'][0]
        assert svc['id'] == sid and svc['request']['encoding'] == 'cdr'
        assert svc['requestSchema'] == 'string reason'

        def call(call_id, payload, encoding=b'cdr'):
            ws.send(struct.pack('<BIII', 0x02, sid, call_id, len(encoding)) + encoding + payload)

        call(1, b'hello')
        resp = recv_until(ws, lambda f: isinstance(f, bytes)
                          and f[0] == fp.OP_SERVICE_CALL_RESPONSE)
        s, c, n = struct.unpack_from('<III', resp, 1)
        assert (s, c, resp[13:13 + n], resp[13 + n:]) == (sid, 1, b'cdr', b'ok:hello')
        call(2, b'fail')
        fail = recv_until(ws, is_op('serviceCallFailure'))
        assert fail['callId'] == 2 and 'refused' in fail['message']
        call(3, b'x', encoding=b'json')
        fail = recv_until(ws, is_op('serviceCallFailure'))
        assert fail['callId'] == 3 and "encoding 'json' not supported" in fail['message']


def test_unsupported_operations_are_error_status_not_a_disconnect(server):
    with ws_client.connect(f'ws://127.0.0.1:{server.port}', subprotocols=['foxglove.websocket.v1'],
                           open_timeout=5) as ws:
        ws.send('not json')
        assert recv_until(ws, is_op('status'))['level'] == fp.STATUS_ERROR
        ws.send(json.dumps({'op': 'advertise', 'channels': []}))
        st = recv_until(ws, is_op('status'))
        assert "unsupported operation 'advertise'" in st['message']
        ws.send(b'\x01\x00\x00\x00\x00')
        st = recv_until(ws, is_op('status'))
        assert 'clientPublish' in st['message']
        ws.send(json.dumps({'op': 'getParameters', 'parameterNames': ['/n.mode'], 'id': 'q'}))
        assert recv_until(ws, is_op('parameterValues'))['parameters'][0]['value'] == 'run'


def test_stop_closes_with_code_1000_within_the_deadline():
    srv = FoxgloveServer('test', port=0, backend=FakeBackend())
    srv.start()
    with ws_client.connect(f'ws://127.0.0.1:{srv.port}',
                           subprotocols=['foxglove.websocket.v1'], open_timeout=5) as ws:
        recv_until(ws, is_op('serverInfo'))
        t0 = time.monotonic()
        assert srv.stop(timeout_s=1.5)
        elapsed = time.monotonic() - t0
        with pytest.raises(ConnectionClosed):
            while True:
                ws.recv(timeout=2.0)
        assert ws.close_code == 1000
    assert elapsed < 1.6


def test_a_busy_port_is_an_os_error():
    first = FoxgloveServer('a', port=0)
    port = first.start()
    try:
        with pytest.raises(OSError):
            FoxgloveServer('b', port=port).start()
    finally:
        first.stop()


def test_a_slow_client_loses_the_oldest_data_never_control_messages():
    from skintrace_bringup.foxglove_ws.server import _Connection
    conn = _Connection(ws=None, data_limit=4)
    conn.push_control('advertise')
    for i in range(10):
        conn.push_data(fp.time_frame(i))
    conn.push_control('parameterValues')
    assert [struct.unpack_from('<Q', f, 1)[0] for f in conn.data] == [6, 7, 8, 9]
    assert conn.dropped == 6
    (warning,) = [json.loads(c) for c in conn.control if c.startswith('{')]
    assert warning['level'] == fp.STATUS_WARNING and 'dropped' in warning['message']
    assert conn.control[0] == 'advertise' and conn.control[-1] == 'parameterValues'
