"""The OPC UA gateway as a DCS sees it, through an independent client (node-opcua).

``./skintrace up --opcua PORT --opcua-users FILE --opcua-pki DIR --real-time-factor 50``
runs the paper circuit (h = 10 s: a sample every 0.2 s of wall time, a rate a
client follows) with a parameter file whose trip is low (72 degC, high alarm
68 degC, setpoint 50 degC); the safety envelope keeps every setpoint below the trip,
so the trip step's over-temperature is a transmitter reading of 85 degC the test
publishes once the client writes its marker setpoint (55 degC). ``tests/opcua_client/client.cjs`` (node-opcua-client
2.187.26, from the committed lock file) then, phase by phase:

- connects with a certificate the server has never seen: refused
  (BadCertificateUntrusted) and stored in ``rejected/certs/``; the test moves it
  to ``trusted/certs/`` and the next connection (SignAndEncrypt, user name) works;
- finds no security-None endpoint and no anonymous token among the endpoints
  (both are also refused at the protocol level: asyncua's own client tries them);
- five logins of one user with a wrong password: each refused, counted on
  ``/diagnostics``;
- browses ``Objects/Circuits/circuit``, reads ``Temperature`` with its
  EngineeringUnits and EURange (AnalogItemType), subscribes and gets every
  sample (SimTime steps of 10 s) with wall-time SourceTimestamps;
- as operator writes ``Setpoint`` 60 and sees the plant follow; 500 is refused
  with BadOutOfRange, the old value kept and the node's reason in LastError; a
  viewer's write is refused with BadUserAccessDenied; AddNodes and DeleteNodes
  are refused; ``OperatingMode`` is written the same way (an unknown mode
  refused with BadOutOfRange, ``shutdown_hold`` accepted);
- the trip arrives as a TripAlarmType event (severity 1000, active); a viewer's
  ResetTrip is refused, an operator's clears it.

The npm packages are installed with ``npm ci`` from the lock file into
``build/opcua_client`` (never the source tree). Without Node/npm (or the
registry) the test is skipped saying so; with ``CI`` or ``SKINTRACE_REQUIRE_ROS=1``
it fails instead.
"""

import json
import os
import shutil
import signal
import socket
import time
import subprocess
from pathlib import Path

import pytest
import yaml

from rosgraph import (SKINTRACE, TOP, Listener, free_port, fresh_domain_id, install_node_client,
                      ros_env, wait_for)

pytestmark = [pytest.mark.graph, pytest.mark.slow]

CLIENT_SRC = Path(__file__).parent / 'opcua_client'
CLIENT_DIR = Path(TOP) / 'build' / 'opcua_client'
RTF = 50.0
SAMPLE_S = 10.0
PASSWORDS = {'op': 'op-pass-1', 'vi': 'vi-pass-1', 'eve': 'eve-pass-1'}


def _unavailable(reason):
    if os.environ.get('CI') or os.environ.get('SKINTRACE_REQUIRE_ROS') == '1':
        pytest.fail(f'required: {reason}')
    pytest.skip(f'node-opcua client test NOT RUN: {reason}')


def install_client():
    """node_modules from the lock file into build/opcua_client; the node binary."""
    return install_node_client(CLIENT_SRC, CLIENT_DIR, 'node-opcua-client', _unavailable)


#: the setpoint the client writes to start its trip step (inside the safety envelope)
TRIP_MARKER_C = 55.0


def run_phase(node, options, timeout_s):
    """Run one phase of the client; {event: data} of its JSON lines."""
    t0 = time.monotonic()
    res = subprocess.run([node, 'client.cjs', json.dumps(options)], cwd=CLIENT_DIR,
                         capture_output=True, text=True, timeout=timeout_s)
    print(f'client phase {options["phase"]}: {time.monotonic() - t0:.1f} s')
    events = {}
    for line in res.stdout.splitlines():
        try:
            ev = json.loads(line)
        except ValueError:
            continue      # node-opcua's own log lines
        events[ev.pop('event')] = ev
    assert 'error' not in events, (events['error'], res.stderr[-2000:])
    return events


def port_open(port):
    with socket.socket() as s:
        s.settimeout(0.2)
        return s.connect_ex(('127.0.0.1', port)) == 0


def add_user(users, name, role):
    res = subprocess.run([SKINTRACE, 'opcua', 'user', 'add', '--users', str(users), '--name',
                          name, '--role', role, '--iterations', '1000'],
                         input=PASSWORDS[name] + '\n', capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0, res.stderr


def trip_config(path):
    cfg = yaml.safe_load((Path(TOP) / 'config' / 'paper.yaml').read_text())
    cfg['/**/ladrc_controller']['ros__parameters'].update(
        setpoint_c=50.0, trip_c=72.0, high_alarm_c=68.0, high_alarm_above_setpoint_k=0.0,
        low_alarm_c=10.0, low_alarm_below_setpoint_k=0.0)
    path.write_text(yaml.safe_dump(cfg))
    return path


def server_refuses_insecure(url):
    """Security None and anonymous login against the server itself (asyncua's client)."""
    import asyncio
    from asyncua import Client

    async def none():
        c = Client(url, timeout=5)
        try:
            await c.connect()
        except Exception as exc:  # noqa: BLE001 - any refusal
            return type(exc).__name__
        await c.disconnect()
        return None
    return asyncio.run(none())


def hot_reading_on_marker(listener, marker_c, hot_c, stop):
    """A transmitter reading ``hot_c`` [degC], published once the controller's setpoint
    shows ``marker_c`` (the client's signal that its trip step began): the safety envelope
    keeps every setpoint an operator can write below the trip, so the over-temperature
    comes from the sensor, as a real one does. Each reading is stamped just after the
    controller's newest sample, so the plant's next sample is still newer (the stamp
    order the controller keeps). Returns the thread's target; it runs until the trip is
    latched or ``stop`` is set."""
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import Temperature
    from skintrace_infra.qos import STATE_QOS
    from skintrace_infra.stamps import ns_to_time, time_to_ns
    from skintrace_msgs.msg import ControllerState
    pub = listener.node.create_publisher(Temperature, '/pipe/temperature',
                                         qos_profile_sensor_data)
    states = listener.subscribe(ControllerState, '/ladrc_controller/state', qos=STATE_QOS)

    def run():
        answered = None
        while not stop.is_set():
            listener.executor.spin_once(timeout_sec=0.05)
            if not states:
                continue
            st = states[-1]
            if st.trip_over_temperature:
                return
            if st.setpoint_c == marker_c and st.header.stamp != answered:
                answered = st.header.stamp     # one reading per sample the controller took
                msg = Temperature()
                msg.header.stamp = ns_to_time(time_to_ns(st.header.stamp) + 1000)
                msg.header.frame_id = st.header.frame_id
                msg.temperature = float(hot_c)
                pub.publish(msg)
    return run


def gateway_status(msgs):
    for arr in msgs:
        for st in arr.status:
            if st.name.startswith('opcua_gateway'):
                yield {kv.key: kv.value for kv in st.values}


def test_a_dcs_client_connects_securely_and_commands_the_circuit(tmp_path):
    node = install_client()
    domain = fresh_domain_id()
    env = ros_env(domain)
    port = free_port()
    users, pki, cpki = tmp_path / 'users.yaml', tmp_path / 'pki', tmp_path / 'client_pki'
    add_user(users, 'op', 'operator')
    add_user(users, 'vi', 'viewer')
    add_user(users, 'eve', 'viewer')
    assert PASSWORDS['op'] not in users.read_text()
    up = subprocess.Popen(
        [SKINTRACE, 'up', '--opcua', str(port), '--opcua-users', str(users), '--opcua-pki',
         str(pki), '--real-time-factor', str(RTF), '--arg', 'duration_s:=0.0', '--arg',
         f'config:={trip_config(tmp_path / "trip.yaml")}', '--log-dir', str(tmp_path / 'logs')],
        env=env, cwd=TOP, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        start_new_session=True)
    listener = None
    url = f'opc.tcp://127.0.0.1:{port}/skintrace'
    base = {'url': url, 'pki': str(cpki), 'operator': ['op', PASSWORDS['op']],
            'viewer': ['vi', PASSWORDS['vi']]}
    try:
        try:
            wait_for(lambda: port_open(port) or up.poll() is not None, 180.0,
                     what=f'the gateway to listen on port {port}')
        except AssertionError as exc:
            up.send_signal(signal.SIGINT)
            raise AssertionError(f'{exc}: {up.communicate(timeout=60)[0][-3000:]}') from None
        assert up.poll() is None, up.communicate()[0][-3000:]
        from diagnostic_msgs.msg import DiagnosticArray
        from skintrace_infra.diagnostics_ros import DIAGNOSTICS_QOS
        listener = Listener('opcua_test_diag', domain_id=domain)
        diags = listener.subscribe(DiagnosticArray, '/diagnostics', qos=DIAGNOSTICS_QOS)
        assert (pki / 'own' / 'certs' / 'server_cert.der').exists()

        # 1. an unknown client certificate: refused and stored; moved to trusted: admitted
        ev = run_phase(node, dict(base, phase='untrusted'), 120)['untrusted']
        assert not ev['ok'] and 'BadCertificateUntrusted' in ev['error'], ev
        rejected = list((pki / 'rejected' / 'certs').glob('*.der'))
        assert len(rejected) == 1, rejected
        shutil.move(str(rejected[0]), str(pki / 'trusted' / 'certs' / rejected[0].name))

        # 2. no insecure way in: no None endpoint, no anonymous token, refused at the server
        ev = run_phase(node, dict(base, phase='insecure'), 120)['insecure']
        assert ev['endpoints']['ok'], ev
        eps = ev['endpoints']['result']
        assert {e['mode'] for e in eps} == {'SignAndEncrypt'}, eps
        assert {e['policy'].rsplit('#', 1)[1] for e in eps} == {
            'Basic256Sha256', 'Aes128_Sha256_RsaOaep', 'Aes256_Sha256_RsaPss'}, eps
        assert all(e['tokens'] == ['UserName'] for e in eps), eps
        assert not ev['none']['ok'] and not ev['anonymous']['ok'], ev
        assert server_refuses_insecure(url) is not None

        # 3. five wrong passwords: each refused, counted on /diagnostics
        # (as a third user: the refusal window after a failure is per user name)
        ev = run_phase(node, dict(base, phase='badpw', attempts=5, operator=['eve', 'x']),
                       180)['badpw']
        assert [r['ok'] for r in ev['results']] == [False] * 5, ev
        assert all('BadUserAccessDenied' in r['error'] for r in ev['results']), ev
        listener.spin_until(lambda: any(int(s['failed_logins']) >= 5
                                        for s in gateway_status(diags)), 20.0,
                            what='failed_logins >= 5 on /diagnostics')

        # 4. browse, read, subscribe, write, events, calls
        opts = dict(base, phase='main', min_notifications=10, notify_timeout_s=30,
                    setpoint_c=60.0, tolerance_c=3.0, follow_timeout_s=120,
                    trip_setpoint_c=TRIP_MARKER_C, trip_timeout_s=120,
                    after_trip_setpoint_c=40.0, reset_timeout_s=120,
                    operating_mode='shutdown_hold')
        import threading
        stop = threading.Event()
        hot = threading.Thread(target=hot_reading_on_marker(listener, TRIP_MARKER_C, 85.0, stop),
                               daemon=True)
        hot.start()
        try:
            ev = run_phase(node, opts, 600)
        finally:
            stop.set()
            hot.join(timeout=10.0)
        md = ev['metadata']
        assert {'Temperature', 'Setpoint', 'HeatingPower', 'Frequency', 'Mode', 'OperatingMode',
                'Tripped',
                'Alarms', 'LastError', 'SimTime', 'ResetTrip'} <= set(md['children'])
        assert md['typeDef'] == ['ns=0;i=2368']          # AnalogItemType
        assert md['eu'] == {'unitId': 4408652, 'displayName': '°C',
                            'namespaceUri': 'http://www.opcfoundation.org/UA/units/un/cefact'}
        assert md['range'] == {'low': -20, 'high': 200}
        sub = ev['subscription']
        steps = [b - a for a, b in zip(sub['sim'], sub['sim'][1:])]
        assert len(steps) >= 10 and all(s == pytest.approx(SAMPLE_S) for s in steps), sub
        gaps = sorted(b - a for a, b in zip(sub['wall'], sub['wall'][1:]))
        median_s = gaps[len(gaps) // 2] / 1000.0
        assert 0.5 * SAMPLE_S / RTF <= median_s <= 2.0 * SAMPLE_S / RTF, gaps
        for src, at in zip(sub['sources'], sub['arrivals']):
            assert abs(at - src) < 2000.0, (src, at)     # wall time of the sample, not 1970
        sp = ev['setpoint']
        assert (sp['before'], sp['status'], sp['after']) == (50.0, 'Good', 60.0), sp
        assert sp['followed'] is not None, sp
        rf = ev['refusals']
        assert rf['badStatus'] == 'BadOutOfRange' and rf['spKept'] == 60.0, rf
        assert 'out of range' in rf['lastError'] and '500' in rf['lastError'], rf
        assert rf['viewerStatus'] == 'BadUserAccessDenied' and rf['spKept2'] == 60.0, rf
        assert rf['viewerReads'] == 'Good' and 'viewer' in rf['lastError2'], rf
        nm = ev['nodemgmt']
        for key in ('addNodes', 'deleteNodes'):
            assert not nm[key]['ok'] and 'BadUserAccessDenied' in nm[key]['error'], nm
        assert nm['stillThere'] == 'Good'
        tr = ev['trip']
        te = tr['tripEvent']
        assert te is not None, tr['events']
        assert te['EventType'] == 'ns=0;i=10751' and te['Severity'] == 1000, te  # TripAlarmType
        assert te['SourceName'] == 'circuit' and te['Retain'] is True, te
        assert '72' in te['Message'], te
        assert tr['trippedAfter'] is True
        assert tr['viewerReset']['status'] == 'BadUserAccessDenied', tr['viewerReset']
        assert tr['operatorReset']['status'] == 'Good' and tr['cleared'], tr['operatorReset']
        assert tr['trippedEnd'] is False
        assert any(e['ConditionName'] == 'over_temperature_trip' and e['ActiveState.Id'] is False
                   for e in tr['events']), tr['events']
        om = ev['operatingMode']
        assert (om['before'], om['bad'], om['kept']) == ('maintain', 'BadOutOfRange',
                                                        'maintain'), om
        assert 'warp_speed' in om['lastError'], om
        assert om['viewer'] == 'BadUserAccessDenied', om
        assert om['ok'] == 'Good' and om['followed'], om
        print(f'notifications every {median_s:.3f} s wall at RTF {RTF:g}; the trip came '
              f'{len(tr["events"])} events into the subscription')
        log = (tmp_path / 'logs' / 'opcua_gateway.log').read_text()
        assert 'write Setpoint = 55.0 by vi refused' in log
        assert 'Traceback' not in log, log[-3000:]
    finally:
        if listener is not None:
            listener.close()
        if up.poll() is None:
            up.send_signal(signal.SIGINT)
        try:
            out = up.communicate(timeout=60)[0]
        except subprocess.TimeoutExpired:
            os.killpg(up.pid, signal.SIGKILL)
            out = up.communicate()[0]
    assert up.returncode == 130, out[-3000:]     # stopped by SIGINT, every node exit 0
    assert out.count("exit code opcua_gateway: 0") == 1, out[-3000:]


def test_without_a_users_file_it_refuses_to_start(tmp_path):
    """One line and exit 2: from ``up`` before any node starts, and from the node itself."""
    domain = fresh_domain_id()
    env = ros_env(domain)
    res = subprocess.run([SKINTRACE, 'up', '--opcua', '0', '--duration-s', '10'], env=env,
                         cwd=TOP, capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and '--opcua-users' in res.stderr, res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and 'Traceback' not in res.stderr
    from rosgraph import executable
    gw = executable('skintrace_bringup', 'opcua_gateway')
    res = subprocess.run([gw, '--ros-args', '-p', 'port:=0', '-p',
                          f'pki_dir:={tmp_path / "pki"}'], env=env, capture_output=True,
                         text=True, timeout=120)
    assert res.returncode == 2 and 'no users file' in res.stderr, res.stderr
    assert 'Traceback' not in res.stderr
    bad = tmp_path / 'users.yaml'
    bad.write_text('users: {eve: {role: admin, password: x}}\n')
    res = subprocess.run([gw, '--ros-args', '-p', 'port:=0', '-p', f'users_file:={bad}'],
                         env=env, capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and 'admin' in res.stderr, res.stderr
    assert not (tmp_path / 'pki').exists()
