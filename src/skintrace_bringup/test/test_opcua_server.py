"""The gateway's asyncua server without ROS: a stand-in backend, asyncua's own client.

Seconds, not minutes: two circuits in one server; the events of two alarms of the
same type on the two circuits reach a subscriber on the Server object and one on
each circuit's object, and ConditionRefresh sends both active ones again, each
with its own circuit; a viewer's write and call are refused, the operator's
reach the backend; an operator's OperatingMode write is judged by the
controller's parameter schema (an unknown mode refused with its reason, the
old mode kept; a number refused by the gateway). The independent-client test of the whole graph is
tests/test_opcua_client.py (node-opcua)."""

import asyncio
import concurrent.futures
import time
import types

import pytest

asyncua = pytest.importorskip('asyncua')

from asyncua import Client, ua  # noqa: E402
from asyncua.crypto.cert_gen import setup_self_signed_certificate  # noqa: E402
from asyncua.crypto.security_policies import SecurityPolicyBasic256Sha256  # noqa: E402
from cryptography.x509.oid import ExtendedKeyUsageOID  # noqa: E402

from skintrace_bringup import opcua_server as osv  # noqa: E402
from skintrace_bringup import opcua_users as us  # noqa: E402

RANGES = {'temperature_range_c': (-20, 200), 'power_range_w': (0, 1e5),
          'frequency_range_hz': (0, 1000)}


class Backend:
    def __init__(self):
        self.writes, self.resets = [], []

    def write_parameter(self, circuit, name, value):
        self.writes.append((circuit, name, value))
        f = concurrent.futures.Future()
        f.set_result((True, ''))
        return f

    def reset_trip(self, circuit, reason):
        self.resets.append((circuit, reason))
        f = concurrent.futures.Future()
        f.set_result((True, 'trip cleared'))
        return f


def _state(**kw):
    base = dict(measurement_c=80.0, setpoint_c=80.0, power_w=1.0, mode='run',
                operating_mode='maintain', alarm_low_temperature=False,
                alarm_high_temperature=False, alarm_sensor_failure=False,
                trip_over_temperature=False, trip_cause='', high_alarm_limit_c=95.0,
                low_alarm_limit_c=60.0)
    base.update(kw)
    return types.SimpleNamespace(**base)


class Events:
    def __init__(self):
        self.got = []

    def event_notification(self, event):
        self.got.append({k: v.Value for k, v in event.get_event_props_as_fields_dict().items()})


@pytest.fixture
def gateway(tmp_path):
    users = tmp_path / 'users.yaml'
    us.add_user(str(users), 'op', 'operator', 'op-pw', 1000)
    us.add_user(str(users), 'vi', 'viewer', 'vi-pw', 1000)
    backend = Backend()
    g = osv.GatewayServer('127.0.0.1', 0, ['/circuit_1', '/circuit_2'], backend,
                          us.load_users(str(users)), str(tmp_path / 'pki'), RANGES)
    g.start()
    yield g, backend, tmp_path
    assert g.stop()


async def _client(g, tmp_path, user, password, trust=True):
    key, cert = tmp_path / f'{user}_key.pem', tmp_path / f'{user}_cert.der'
    await setup_self_signed_certificate(key, cert, f'urn:test:{user}', 'localhost',
                                        [ExtendedKeyUsageOID.CLIENT_AUTH], {})
    if trust:
        (g.pki.trusted / cert.name).write_bytes(cert.read_bytes())
    c = Client(f'opc.tcp://127.0.0.1:{g.port}/skintrace', timeout=10)
    c.application_uri = f'urn:test:{user}'
    c.set_user(user)
    c.set_password(password)
    await c.set_security(SecurityPolicyBasic256Sha256, str(cert), str(key),
                         mode=ua.MessageSecurityMode.SignAndEncrypt)
    return c


async def _wait(pred, timeout_s=10.0):
    deadline = time.monotonic() + timeout_s
    while not pred():
        assert time.monotonic() < deadline, 'deadline passed'
        await asyncio.sleep(0.02)


def test_events_reach_the_server_and_the_circuit_and_refresh_keeps_each(gateway):
    g, _, tmp_path = gateway

    async def main():
        c = await _client(g, tmp_path, 'vi', 'vi-pw')
        async with c:
            idx = await c.get_namespace_index('urn:skintrace')
            c1 = await c.nodes.objects.get_child([f'{idx}:Circuits', f'{idx}:circuit_1'])
            on_server, on_c1 = Events(), Events()
            sub = await c.create_subscription(10, on_server)
            await sub.subscribe_events(c.nodes.server, ua.ObjectIds.TripAlarmType)
            sub1 = await c.create_subscription(10, on_c1)
            await sub1.subscribe_events(c1, ua.ObjectIds.TripAlarmType)
            for i, circuit in enumerate(('/circuit_1', '/circuit_2')):
                g.publish_state(circuit, _state(trip_over_temperature=True, mode='tripped',
                                                trip_cause=f'cause {i + 1}'), 10.0, time.time())
            await _wait(lambda: len(on_server.got) >= 2 and len(on_c1.got) >= 1)
            assert sorted(e['SourceName'] for e in on_server.got) == ['circuit_1', 'circuit_2']
            assert [e['SourceName'] for e in on_c1.got] == ['circuit_1']
            assert all(e['Severity'] == 1000 and e['Retain'] for e in on_server.got)
            # ConditionRefresh: both active trips again, each with its own circuit and cause
            on_server.got.clear()
            await c.get_node(ua.ObjectIds.ConditionType).call_method(
                ua.NodeId(ua.ObjectIds.ConditionType_ConditionRefresh),
                ua.Variant(sub.subscription_id, ua.VariantType.UInt32))
            await _wait(lambda: sum(1 for e in on_server.got
                                    if e.get('ConditionName') == 'over_temperature_trip') >= 2)
            trips = sorted((e['SourceName'], e['Message'].Text) for e in on_server.got
                           if e.get('ConditionName') == 'over_temperature_trip')
            assert trips[0][0] == 'circuit_1' and 'cause 1' in trips[0][1], trips
            assert trips[1][0] == 'circuit_2' and 'cause 2' in trips[1][1], trips
    asyncio.run(main())


def test_roles_decide_writes_and_calls(gateway):
    g, backend, tmp_path = gateway

    async def main():
        results = {}
        for user, pw in (('vi', 'vi-pw'), ('op', 'op-pw')):
            c = await _client(g, tmp_path, user, pw)
            async with c:
                idx = await c.get_namespace_index('urn:skintrace')
                obj = await c.nodes.objects.get_child([f'{idx}:Circuits', f'{idx}:circuit_2'])
                sp = await obj.get_child(f'{idx}:Setpoint')
                om = await obj.get_child(f'{idx}:OperatingMode')
                out = {}
                for node, value, vt in ((sp, 61.0, ua.VariantType.Double),
                                        (om, 'preheat', ua.VariantType.String)):
                    res = await c.uaclient.write_attributes(
                        [node.nodeid], [ua.DataValue(ua.Variant(value, vt))],
                        ua.AttributeIds.Value)
                    out[value] = res[0].name
                try:
                    await obj.call_method(f'{idx}:ResetTrip')
                    out['call'] = 'Good'
                except ua.UaStatusCodeError as exc:
                    out['call'] = type(exc).__name__
                out['last_error'] = await (await obj.get_child(f'{idx}:LastError')).read_value()
                results[user] = out
        return results
    r = asyncio.run(main())
    assert r['vi'][61.0] == 'BadUserAccessDenied' and r['vi']['preheat'] == 'BadUserAccessDenied'
    assert r['vi']['call'] == 'BadUserAccessDenied'
    assert 'vi refused' in r['vi']['last_error']
    assert r['op'][61.0] == 'Good' and r['op']['preheat'] == 'Good' and r['op']['call'] == 'Good'
    assert backend.writes == [('/circuit_2', 'setpoint_c', 61.0),
                              ('/circuit_2', 'operating_mode', 'preheat')]
    assert backend.resets == [('/circuit_2', 'OPC UA ResetTrip by op')]
    assert g.refused_writes == 2 and g.refused_calls == 1


class JudgingBackend(Backend):
    """The controller's parameter service as far as the schema judges a set: each value
    through its ParamSpec of the ladrc_controller schema (the first check the node's
    ParameterValidator makes), the reason worded as the node words it."""

    def write_parameter(self, circuit, name, value):
        from skintrace_control.controller_params import LADRC_CONTROLLER
        self.writes.append((circuit, name, value))
        reason = LADRC_CONTROLLER.spec(name, 'ladrc').check(value)
        f = concurrent.futures.Future()
        f.set_result((False, f'{name}: {reason}') if reason else (True, ''))
        return f


def test_an_operator_switches_the_operating_mode_and_a_bad_one_keeps_the_old(tmp_path):
    users = tmp_path / 'users.yaml'
    us.add_user(str(users), 'op', 'operator', 'op-pw', 1000)
    backend = JudgingBackend()
    g = osv.GatewayServer('127.0.0.1', 0, ['/circuit_1'], backend,
                          us.load_users(str(users)), str(tmp_path / 'pki'), RANGES)
    g.start()

    async def main():
        c = await _client(g, tmp_path, 'op', 'op-pw')
        out = []
        async with c:
            idx = await c.get_namespace_index('urn:skintrace')
            obj = await c.nodes.objects.get_child([f'{idx}:Circuits', f'{idx}:circuit_1'])
            om = await obj.get_child(f'{idx}:OperatingMode')
            last = await obj.get_child(f'{idx}:LastError')
            for value, vt in (('shutdown_hold', ua.VariantType.String),
                              ('hold', ua.VariantType.String),
                              (2.0, ua.VariantType.Double)):
                res = await c.uaclient.write_attributes(
                    [om.nodeid], [ua.DataValue(ua.Variant(value, vt))], ua.AttributeIds.Value)
                out.append((res[0].name, await om.read_value(), await last.read_value()))
        return out
    try:
        r = asyncio.run(main())
    finally:
        assert g.stop()
    assert r[0][:2] == ('Good', 'shutdown_hold')
    # the controller's validation refuses an unknown mode: the old one stays, and why
    assert r[1][0] == 'BadOutOfRange' and r[1][1] == 'shutdown_hold', r[1]
    assert "must be one of maintain, shutdown_hold, preheat, got 'hold'" in r[1][2], r[1]
    # a number is no mode: refused by the gateway, never sent to the controller
    assert r[2][0] != 'Good' and r[2][1] == 'shutdown_hold', r[2]
    assert 'string' in r[2][2], r[2]
    assert backend.writes == [('/circuit_1', 'operating_mode', 'shutdown_hold'),
                              ('/circuit_1', 'operating_mode', 'hold')]
    assert g.refused_writes == 2


def test_an_unknown_certificate_is_stored_then_admitted_once_trusted(gateway):
    g, _, tmp_path = gateway

    async def main():
        c = await _client(g, tmp_path, 'op', 'op-pw', trust=False)
        with pytest.raises(ua.UaStatusCodeError) as exc:
            await c.connect()
        assert 'BadCertificateUntrusted' in type(exc.value).__name__
        await c.disconnect()   # the socket of the refused attempt
        rejected = list(g.pki.rejected.glob('*.der'))
        assert len(rejected) == 1
        rejected[0].rename(g.pki.trusted / rejected[0].name)
        c = await _client(g, tmp_path, 'op', 'op-pw', trust=False)
        async with c:
            assert await c.get_namespace_index('urn:skintrace') >= 1
    asyncio.run(main())


def test_a_wrong_password_and_an_unknown_user_are_refused_at_login(gateway):
    """The in-process check of the users file at login (the node-opcua client test covers
    the same through a foreign stack, where npm is installed): a wrong password and an
    unknown user get no session and are counted; the right password still logs in."""
    g, _, tmp_path = gateway

    async def login(user, password):
        c = await _client(g, tmp_path, user, password)
        try:
            await c.connect()
        except Exception as exc:            # asyncua: a refused identity token
            return type(exc).__name__
        await c.disconnect()
        return 'Good'

    async def main():
        return [await login('vi', 'not-the-password'), await login('mallory', 'vi-pw'),
                await login('op', 'op-pw')]
    refused_pw, refused_user, ok = asyncio.run(main())
    assert refused_pw != 'Good' and refused_user != 'Good', (refused_pw, refused_user)
    assert ok == 'Good'
    assert g.throttle.failed_total == 2
