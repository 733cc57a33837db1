"""The OPC UA gateway's pure core: users file, roles, login throttle, address-space
layout, status-code mapping, alarm transitions; and ``skintrace opcua user add``.
No asyncua, no ROS: milliseconds (the hashes use few PBKDF2 iterations)."""

import hashlib
import os
import stat
import subprocess
import sys
import types

import pytest
import yaml

from skintrace_bringup import opcua_space as sp
from skintrace_bringup import opcua_users as us

FAST = 1000     # PBKDF2 iterations in these tests


def test_a_stored_hash_checks_the_password_and_is_not_the_password():
    stored = us.hash_password('s3cret pw', FAST)
    assert 's3cret' not in stored
    scheme, iterations, salt, digest = stored.split('$')
    assert (scheme, int(iterations)) == ('pbkdf2_sha256', FAST)
    # an outside oracle: the digest is hashlib's PBKDF2 of the password with that salt
    import base64
    assert base64.b64decode(digest) == hashlib.pbkdf2_hmac(
        'sha256', b's3cret pw', base64.b64decode(salt), FAST)
    assert us.check_password('s3cret pw', stored)
    assert not us.check_password('s3cret pX', stored)
    assert not us.check_password('s3cret pw', 'plain text')
    # salted: the same password twice gives two different hashes
    assert us.hash_password('s3cret pw', FAST) != stored


def test_the_users_file_holds_roles_and_hashes_only(tmp_path):
    path = str(tmp_path / 'sub' / 'users.yaml')
    us.add_user(path, 'alice', 'operator', 'pw-a', FAST)
    us.add_user(path, 'bob', 'viewer', 'pw-b', FAST)
    text = open(path).read()
    assert 'pw-a' not in text and 'pw-b' not in text
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o600
    users = us.load_users(path)
    assert {n: r for n, (r, _) in users.items()} == {'alice': 'operator', 'bob': 'viewer'}
    assert us.authenticate(users, 'alice', 'pw-a') == 'operator'
    assert us.authenticate(users, 'bob', 'pw-b') == 'viewer'
    assert us.authenticate(users, 'bob', 'pw-a') is None
    assert us.authenticate(users, 'mallory', 'pw-a') is None
    # replacing a user changes the role and the password
    us.add_user(path, 'bob', 'operator', 'new', FAST)
    users = us.load_users(path)
    assert us.authenticate(users, 'bob', 'new') == 'operator'
    assert us.authenticate(users, 'bob', 'pw-b') is None


@pytest.mark.parametrize('content, words', [
    ('users: {eve: {role: admin, password: "pbkdf2_sha256$1$a$b"}}', 'role'),
    ('users: {eve: {role: viewer, password: "plain"}}', 'hash'),
    ('users: [1, 2]', 'mapping'),
    ('users: {eve: [1]}', 'mapping'),
])
def test_a_bad_users_file_is_one_clear_error(tmp_path, content, words):
    path = tmp_path / 'u.yaml'
    path.write_text(content)
    with pytest.raises(us.UserFileError, match=words):
        us.load_users(str(path))


def test_a_missing_users_file_says_so(tmp_path):
    with pytest.raises(us.UserFileError, match='does not exist'):
        us.load_users(str(tmp_path / 'none.yaml'))


@pytest.mark.parametrize('name, role, password', [
    ('bad name', 'viewer', 'x'), ('ok', 'admin', 'x'), ('ok', 'viewer', '')])
def test_add_user_refuses_bad_input(tmp_path, name, role, password):
    with pytest.raises(us.UserFileError):
        us.add_user(str(tmp_path / 'u.yaml'), name, role, password, FAST)
    assert not (tmp_path / 'u.yaml').exists()


def test_roles():
    for action in ('read', 'browse', 'subscribe'):
        assert us.may('viewer', action) and us.may('operator', action)
    assert not us.may('viewer', 'write') and not us.may('viewer', 'call')
    assert us.may('operator', 'write') and us.may('operator', 'call')
    for role in ('viewer', 'operator', None, 'admin'):
        for action in ('add_nodes', 'delete_nodes', 'add_references', 'delete_references'):
            assert not us.may(role, action)
    assert not us.may(None, 'read')


def test_failed_logins_are_counted_and_slowed_down():
    th = us.LoginThrottle(base_delay_s=1.0, max_delay_s=4.0)
    checks = []

    def wrong():
        checks.append(1)
        return False
    t = 100.0
    assert not th.attempt('op', t, wrong)
    assert th.failed_total == 1 and th.streak('op') == 1 and len(checks) == 1
    # inside the 1 s window: refused unchecked (a right password too), still counted
    assert not th.attempt('op', t + 0.5, lambda: True)
    assert th.failed_total == 2 and th.throttled_total == 1 and len(checks) == 1
    # after the window: checked again; the next window is twice as long, then capped
    assert not th.attempt('op', t + 1.0, wrong)
    assert th.blocked('op', t + 2.9) and not th.blocked('op', t + 3.0)
    assert not th.attempt('op', t + 3.0, wrong)
    assert th.delay_s('op') == 4.0
    # another name is not slowed down by op's failures
    assert th.attempt('vi', t + 3.1, lambda: True)
    # a success after the window resets op
    assert th.attempt('op', t + 7.0, lambda: True)
    assert th.streak('op') == 0 and not th.blocked('op', t + 7.0)
    assert th.failed_total == 4 and th.last_failed_user == 'op'


def test_circuit_browse_names_and_endpoint():
    assert sp.circuit_browse_name('/') == 'circuit'
    assert sp.circuit_browse_name('') == 'circuit'
    assert sp.circuit_browse_name('/circuit_1') == 'circuit_1'
    assert sp.circuit_browse_name('/plant/circuit_2') == 'plant_circuit_2'
    assert sp.endpoint_url('127.0.0.1', 4840) == 'opc.tcp://127.0.0.1:4840/skintrace'


def test_unece_unit_ids_match_part_8():
    # OPC UA Part 8 5.6.3 works the degree Celsius example: 'CEL' -> 4408652
    assert sp.unece_unit_id('CEL') == 4408652
    assert sp.unece_unit_id('WTT') == (ord('W') << 16) | (ord('T') << 8) | ord('T')
    assert sp.unece_unit_id('HTZ') == 4740186


def test_the_layout_has_the_issue_variables_with_units():
    names = sp.VARIABLE_NAMES
    for n in ('Temperature', 'Setpoint', 'HeatingPower', 'Frequency', 'Mode', 'Tripped',
              'Alarms', 'LastError', 'SimTime'):
        assert n in names
    analog = {v.name: v.unit for v in sp.CIRCUIT_VARIABLES if v.analog}
    assert analog == {'Temperature': 'degC', 'Setpoint': 'degC', 'HeatingPower': 'W',
                      'Frequency': 'Hz'}
    assert [v.name for v in sp.CIRCUIT_VARIABLES if v.writable] == ['Setpoint', 'OperatingMode']
    assert sp.WRITE_PARAMETERS == {'Setpoint': 'setpoint_c', 'OperatingMode': 'operating_mode'}


@pytest.mark.parametrize('reason, status', [
    ('setpoint_c: must lie in [-20, 200], got 260', 'BadOutOfRange'),
    ('Parameter setpoint_c out of range', 'BadOutOfRange'),
    ('setpoint_c: must be finite, got nan', 'BadOutOfRange'),
    ("Wrong parameter type, expected 'Type.DOUBLE' got 'Type.INTEGER'", 'BadTypeMismatch'),
    ('parameter setpoint_c cannot be set because it is read-only', 'BadNotWritable'),
    ('no answer within 3 s from /ladrc_controller', 'BadTimeout'),
    ('service /ladrc_controller/set_parameters is not available', 'BadNoCommunication'),
    ('the controller refuses a retune while tripped', 'BadInvalidArgument'),
    ('', 'BadInvalidArgument'),
    ("Setpoint must be a number, got 'banana'", 'BadTypeMismatch'),
    ("operating_mode: must be one of maintain, shutdown_hold, preheat, got 'x'", 'BadOutOfRange'),
])
def test_a_refusal_maps_to_the_closest_bad_status(reason, status):
    assert sp.status_for_rejection(reason) == status


def test_write_values_are_checked_before_they_are_sent():
    assert sp.check_write_value('Setpoint', 60.0) is None
    assert sp.check_write_value('Setpoint', 60) is None
    assert 'number' in sp.check_write_value('Setpoint', 'sixty')
    assert 'number' in sp.check_write_value('Setpoint', True)
    assert 'finite' in sp.check_write_value('Setpoint', float('nan'))
    assert 'not writable' in sp.check_write_value('Mode', 'run')
    assert sp.check_write_value('OperatingMode', 'preheat') is None
    assert 'string' in sp.check_write_value('OperatingMode', 2.0)
    assert sp.parameter_value('OperatingMode', 'preheat') == 'preheat'
    assert sp.parameter_value('Setpoint', 60) == 60.0 and isinstance(
        sp.parameter_value('Setpoint', 60), float)


def _state(**kw):
    base = dict(measurement_c=80.0, setpoint_c=80.0, power_w=1.0, mode='run',
                alarm_low_temperature=False, alarm_high_temperature=False,
                alarm_sensor_failure=False, trip_over_temperature=False, trip_cause='')
    base.update(kw)
    return types.SimpleNamespace(**base)


def test_alarm_transitions_are_reported_once():
    tr = sp.AlarmTracker()
    assert tr.update(_state()) == []
    out = tr.update(_state(measurement_c=112.5, alarm_high_temperature=True,
                           trip_over_temperature=True, trip_cause='over-temperature 112.5 >= 110'))
    assert [(t.alarm.name, t.active) for t in out] == [('high_temperature', True),
                                                      ('over_temperature_trip', True)]
    assert out[1].alarm.event_type == 'TripAlarmType' and out[1].alarm.severity == 1000
    assert '112.5 >= 110' in out[1].message
    assert tr.update(_state(alarm_high_temperature=True, trip_over_temperature=True)) == []
    out = tr.update(_state())
    assert [(t.alarm.name, t.active) for t in out] == [('high_temperature', False),
                                                      ('over_temperature_trip', False)]
    assert sp.active_alarms(_state(alarm_sensor_failure=True, trip_over_temperature=True)) == [
        'sensor_failure', 'over_temperature_trip']
    v = sp.values_of_state(_state(trip_over_temperature=True, mode='tripped',
                                  operating_mode='preheat'))
    assert v['OperatingMode'] == 'preheat'
    assert v['Tripped'] is True and v['Mode'] == 'tripped' and v['Alarms'] == [
        'over_temperature_trip']


def test_cli_user_add_reads_the_password_from_stdin_and_stores_a_hash(tmp_path):
    users = tmp_path / 'users.yaml'
    cmd = [sys.executable, '-m', 'skintrace_bringup.cli', 'opcua', 'user', 'add',
           '--users', str(users), '--name', 'op1', '--role', 'operator', '--iterations', '1000']
    res = subprocess.run(cmd, input='hunter2\n', capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    assert 'hunter2' not in users.read_text()
    entry = yaml.safe_load(users.read_text())['users']['op1']
    assert entry['role'] == 'operator'
    assert us.check_password('hunter2', entry['password'])
    bad = subprocess.run(cmd[:-4] + ['--role', 'admin'], input='x\n', capture_output=True,
                         text=True, timeout=60)
    assert bad.returncode == 2 and 'admin' in bad.stderr
    empty = subprocess.run(cmd, input='\n', capture_output=True, text=True, timeout=60)
    assert empty.returncode == 2 and 'empty' in empty.stderr
    assert 'Traceback' not in empty.stderr


def _up_args(**kw):
    import argparse
    base = dict(opcua=None, opcua_users=None, opcua_pki=None, opcua_allow_anonymous=False)
    base.update(kw)
    return argparse.Namespace(**base)


def test_up_starts_one_gateway_for_every_circuit(tmp_path):
    from skintrace_bringup import opcua_up
    users = tmp_path / 'users.yaml'
    us.add_user(str(users), 'op', 'operator', 'pw', FAST)
    assert opcua_up.gateway_spec(_up_args(), ['']) is None
    spec = opcua_up.gateway_spec(_up_args(opcua=4840, opcua_users=str(users),
                                          opcua_pki=str(tmp_path / 'pki')),
                                 ['/circuit_1', '/circuit_2'])
    assert (spec.executable, spec.namespace) == ('opcua_gateway', '')
    assert spec.params['circuits'] == ['/circuit_1', '/circuit_2']
    assert spec.params['port'] == 4840 and spec.params['users_file'] == str(users)
    assert spec.params['allow_anonymous'] is False
    assert opcua_up.gateway_spec(_up_args(opcua=0, opcua_users=str(users)), [''])\
        .params['circuits'] == ['/']
    with pytest.raises(ValueError, match='--opcua-users'):
        opcua_up.gateway_spec(_up_args(opcua=4840), [''])
    with pytest.raises(ValueError, match='does not exist'):
        opcua_up.gateway_spec(_up_args(opcua=4840, opcua_users=str(tmp_path / 'no')), [''])
    with pytest.raises(ValueError, match='needs --opcua'):
        opcua_up.gateway_spec(_up_args(opcua_users=str(users)), [''])
    lab = opcua_up.gateway_spec(_up_args(opcua=4841, opcua_allow_anonymous=True), [''])
    assert lab.params['allow_anonymous'] is True and lab.params['users_file'] == ''


def test_the_launch_file_starts_the_gateway_from_its_arguments(tmp_path):
    pytest.importorskip('ament_index_python')
    from skintrace_bringup.launch_file import load, resolve_launch_path
    try:
        path = resolve_launch_path('paper.launch.yaml')
    except Exception as exc:  # noqa: BLE001 - the workspace is not built
        pytest.skip(f'paper.launch.yaml not installed ({exc})')
    nodes, _ = load(path, {})
    assert 'opcua_gateway' not in [n.executable for n in nodes]
    nodes, _ = load(path, {'opcua': 'true', 'opcua_port': '4841',
                           'opcua_users': str(tmp_path / 'u.yaml'), 'opcua_pki': 'pk'})
    gw = [n for n in nodes if n.executable == 'opcua_gateway']
    assert len(gw) == 1
    assert gw[0].params == {'port': 4841, 'users_file': str(tmp_path / 'u.yaml'),
                            'pki_dir': 'pk', 'allow_anonymous': False}
