"""The limiter's logic, its credential, ground fault, heater health (pure, milliseconds)."""

import math

import pytest

from skintrace_protection.credential import (CredentialGuard, hash_credential, parse_stored,
                                             verify_credential)
from skintrace_protection.ground_fault import GroundFaultSupervisor
from skintrace_protection.heater_health import HeaterHealth
from skintrace_protection.limiter import LimiterConfig, LimiterInputs, TemperatureLimiter
from skintrace_protection.limiter_status import limiter_status

H_NS = 10_000_000_000
SALT = bytes(range(16))
#: small scrypt cost in the tests (the default is checked once below)
STORED = hash_credential('open sesame', salt=SALT, n=16, r=1, p=1)


def lim(**kw):
    return TemperatureLimiter(LimiterConfig(credential_hash=STORED, **kw))


def feed(limiter, k, t_c, **kw):
    return limiter.step(LimiterInputs(k * H_NS, t_c, **kw))


def test_credential_round_trip_and_salt():
    assert verify_credential('open sesame', STORED)
    assert not verify_credential('open sesam', STORED)
    assert not verify_credential('', STORED)
    other = hash_credential('open sesame', salt=bytes(16), n=16, r=1, p=1)
    assert other != STORED and verify_credential('open sesame', other)
    # the stored form holds neither the credential nor an unsalted digest of it
    assert 'open sesame' not in STORED
    n, r, p, salt, digest = parse_stored(STORED)
    assert (n, r, p, salt) == (16, 1, 1, SALT) and len(digest) == 32


def test_credential_default_cost_and_bad_hashes():
    s = hash_credential('x')
    assert s.startswith('scrypt$16384$8$1$') and verify_credential('x', s)
    for bad in ('', 'sha1$1$1$1$00$00', 'scrypt$15$8$1$' + '00' * 16 + '$' + '00' * 32,
                'scrypt$16$1$1$zz$00'):
        with pytest.raises(ValueError):
            parse_stored(bad)
    with pytest.raises(ValueError):
        hash_credential('')


def test_waits_for_a_first_reading_then_arms():
    L = lim()
    assert L.mode == 'waiting'
    d = feed(L, 0, 20.0)
    assert d.enable and d.mode == 'armed'


def test_trips_at_its_limit_and_latches():
    L = lim(limit_c=120.0)
    assert feed(L, 0, 119.999).enable
    d = feed(L, 1, 120.0)                  # at the limit: trips on this very sample
    assert not d.enable and d.mode == 'tripped' and d.cause == 'over_limit'
    assert [(e.stamp_ns, e.cause, e.value) for e in L.trips] == [(H_NS, 'over_limit', 120.0)]
    assert not feed(L, 2, 20.0).enable     # latched: cooling down does not clear it
    assert len(L.trips) == 1
    assert any('TRIP' in m for _, m in L.take_events())


@pytest.mark.parametrize('reading, cause', [
    (math.nan, 'sensor_nan'), (math.inf, 'sensor_nan'), (-math.inf, 'sensor_nan'),
    (850.0, 'sensor_open'), (1e6, 'sensor_open'),
    (-41.0, 'sensor_out_of_range'), (401.0, 'sensor_out_of_range')])
def test_sensor_failure_trips(reading, cause):
    L = lim()
    feed(L, 0, 50.0)
    d = feed(L, 1, reading)
    assert (d.enable, d.mode, d.cause) == (False, 'tripped', cause)


def test_stale_sensor_trips_and_needs_a_reading_to_reset():
    L = lim(stale_timeout_s=5.0)
    feed(L, 0, 50.0)
    assert not L.on_silence(H_NS, 4.9)
    assert L.on_silence(H_NS, 5.0)
    assert L.last.cause == 'sensor_stale' and not L.last.enable
    ok, why = L.reset('open sesame', H_NS)
    assert not ok and 'no reading' in why
    feed(L, 2, 50.0)
    assert L.reset('open sesame', 2 * H_NS) == (True, 'reset (was: sensor_stale)')
    assert feed(L, 3, 50.0).enable


def test_reset_refusals_and_acceptance():
    L = lim(limit_c=120.0, hysteresis_k=10.0)
    feed(L, 0, 121.0)
    ok, why = L.reset('wrong')
    assert not ok and why.startswith('credential refused')
    ok, why = L.reset('open sesame')              # still above the limit
    assert not ok and 'not below limit - hysteresis = 110' in why
    feed(L, 1, 110.0)                             # at limit - hysteresis: still refused
    assert not L.reset('open sesame')[0]
    feed(L, 2, 109.9)
    assert not L.reset('')[0] and not L.reset(None)[0]
    assert L.mode == 'tripped'
    ok, why = L.reset('open sesame', 2 * H_NS)
    assert ok and 'over_limit' in why and L.mode == 'armed'
    assert feed(L, 3, 109.9).enable
    msgs = [m for _, m in L.take_events()]
    assert sum('refused' in m for m in msgs) == 5 and any('reset by the operator' in m
                                                          for m in msgs)


def test_no_credential_configured_means_no_reset():
    L = TemperatureLimiter(LimiterConfig())
    feed(L, 0, 130.0)
    feed(L, 1, 20.0)
    ok, why = L.reset('anything')
    assert not ok and 'no credential hash is configured' in why


def test_reset_with_nothing_latched_is_a_no_op():
    L = lim()
    feed(L, 0, 20.0)
    assert L.reset('wrong') == (True, 'nothing latched (mode armed)')


def test_ground_fault_alarm_trip_and_reset():
    L = lim(ground_fault_alarm_ma=20.0, ground_fault_trip_ma=30.0)
    assert feed(L, 0, 50.0, leakage_ma=5.0).alarms == ()
    d = feed(L, 1, 50.0, leakage_ma=20.0)
    assert d.enable and d.alarms == ('ground_fault',)
    d = feed(L, 2, 50.0, leakage_ma=30.0)
    assert not d.enable and d.cause == 'ground_fault' and not d.test
    ok, why = L.reset('open sesame')
    assert not ok and 'earth leakage 30 mA' in why
    feed(L, 3, 50.0, leakage_ma=3.0)
    assert L.reset('open sesame')[0]


def test_ground_fault_test_button_trips_and_is_reported_as_a_test():
    L = lim(ground_fault_trip_ma=30.0, test_leakage_ma=45.0)
    feed(L, 0, 50.0, leakage_ma=2.0)
    L.request_ground_fault_test()
    d = feed(L, 1, 50.0, leakage_ma=2.0)
    assert not d.enable and d.cause == 'ground_fault_test' and d.test
    assert d.reason == 'tripped: ground_fault_test (test)'
    assert L.trips[-1].test and L.trips[-1].value == 47.0
    assert d.alarms == ()                    # a test is not a ground-fault alarm
    assert L.reset('open sesame')[0]         # the real leakage is low: it may be reset
    assert feed(L, 2, 50.0, leakage_ma=2.0).enable


def test_current_while_off_alarm_does_not_trip():
    L = lim(current_off_alarm_a=0.5)
    assert feed(L, 0, 50.0, current_a=0.4, output_on=False).alarms == ()
    d = feed(L, 1, 50.0, current_a=0.6, output_on=False)
    assert d.alarms == ('current_while_off',) and d.enable
    assert feed(L, 2, 50.0, current_a=50.0, voltage_v=100.0, output_on=True).alarms == ()


def test_ground_fault_and_health_validation():
    with pytest.raises(ValueError):
        GroundFaultSupervisor(30.0, 20.0)
    with pytest.raises(ValueError):
        GroundFaultSupervisor(20.0, 30.0, 25.0)      # a test that cannot trip
    g = GroundFaultSupervisor(20.0, 30.0)
    assert g.assess(math.nan).level == 'unknown'
    with pytest.raises(ValueError):
        HeaterHealth(current_off_alarm_a=0.0)


def test_resistance_trend_and_drift_alarm():
    hh = HeaterHealth(min_current_a=1.0, drift_pct=10.0, smoothing_samples=1,
                      reference_samples=3)
    for _ in range(3):
        a = hh.update(True, 10.0, 20.0)          # 2 ohm
    assert a.reference_ohm == pytest.approx(2.0) and not a.resistance_drift
    assert not hh.update(True, 0.5, 20.0).resistance_drift   # too little current: ignored
    assert hh.resistance_ohm == pytest.approx(2.0)
    assert not hh.update(True, 10.0, 21.0).resistance_drift  # 2.1 ohm: 5 %
    assert hh.update(True, 10.0, 23.0).resistance_drift      # 2.3 ohm: 15 %


@pytest.mark.parametrize('kw', [dict(limit_c=math.nan), dict(hysteresis_k=0.0),
                                dict(limit_c=500.0), dict(valid_min_c=115.0),
                                dict(credential_hash='plain text'),
                                dict(ground_fault_alarm_ma=40.0)])
def test_config_refuses_bad_settings(kw):
    with pytest.raises(ValueError):
        LimiterConfig(**kw)


# --- lockout after repeated wrong credentials ---------------------------------------------------
def test_guard_locks_out_after_attempts_in_a_row_doubling_up_to_the_ceiling():
    g = CredentialGuard(attempts=3, lockout_s=10.0, max_lockout_s=25.0)
    assert g.check('a', STORED, 0.0) == (False, 'credential refused (2 more before a lockout)')
    assert g.check('b', STORED, 1.0)[1] == 'credential refused (1 more before a lockout)'
    ok, why = g.check('c', STORED, 2.0)
    assert not ok and 'locked out for 10 s' in why and g.remaining_s(2.0) == 10.0
    # inside the lockout nothing is checked: the right credential is refused, not counted
    ok, why = g.check('open sesame', STORED, 11.9)
    assert not ok and why.startswith('locked out for') and g.failures == 3
    assert g.remaining_s(11.9) == pytest.approx(0.1)
    # after it: two more wrong ones are allowed, the third locks out twice as long
    assert g.check('d', STORED, 12.0)[1].endswith('(2 more before a lockout)')
    g.check('e', STORED, 12.0)
    assert 'locked out for 20 s' in g.check('f', STORED, 12.0)[1]
    assert g.remaining_s(31.9) > 0 and g.remaining_s(32.0) == 0.0
    for _ in range(3):
        why = g.check('g', STORED, 40.0)[1]
    assert 'locked out for 25 s' in why           # 40 s capped at the ceiling
    assert g.failures == 9 and g.wrong_total == 9 and g.lockouts == 3
    # the right credential outside a lockout clears the count and the doubling
    assert g.check('open sesame', STORED, 65.0) == (True, '')
    assert (g.failures, g.lockouts, g.remaining_s(65.0), g.wrong_total) == (0, 0, 0.0, 9)
    for _ in range(3):
        why = g.check('h', STORED, 70.0)[1]
    assert 'locked out for 10 s' in why


@pytest.mark.parametrize('kw', [dict(attempts=0), dict(lockout_s=0.0),
                                dict(lockout_s=10.0, max_lockout_s=5.0),
                                dict(max_lockout_s=math.inf)])
def test_guard_refuses_bad_settings(kw):
    with pytest.raises(ValueError):
        CredentialGuard(**kw)


def test_limiter_reset_lockout_is_logged_and_on_diagnostics():
    L = lim(reset_lockout_attempts=2, reset_lockout_s=60.0, reset_lockout_max_s=600.0)
    feed(L, 0, 125.0)
    feed(L, 1, 50.0)
    L.take_events()
    assert not L.reset('x', H_NS, wall_s=100.0)[0]
    ok, why = L.reset('y', H_NS, wall_s=101.0)
    assert not ok and 'locked out for 60 s' in why
    errors = [m for lvl, m in L.take_events() if lvl == 'error']
    assert len(errors) == 1 and 'locked out for 60 s' in errors[0] and '2 wrong' in errors[0]
    ok, why = L.reset('open sesame', H_NS, wall_s=130.0)   # right, but inside the lockout
    assert not ok and 'locked out for 31 s more' in why and L.mode == 'tripped'
    st = limiter_status('temperature_limiter', 'pipe', L, 0, 130.0)
    values = dict(st.values)
    assert values['reset_failures'] == '2' and values['reset_locked_s'] == '31'
    assert 'reset locked out for 31 s' in st.message
    assert dict(limiter_status('temperature_limiter', 'pipe', L, 0, 161.0).values)[
        'reset_locked_s'] == '0'
    ok, why = L.reset('open sesame', H_NS, wall_s=161.0)
    assert ok and L.mode == 'armed' and L.guard.failures == 0


def test_the_status_carries_the_limiters_own_modbus_link():
    from skintrace_field.link import LinkStats
    L = TemperatureLimiter(LimiterConfig())
    L.step(LimiterInputs(0, 60.0))
    stats = LinkStats(requests=40, errors=2, reconnects=1, last_error='timeout')
    stats.round_trips_s.extend([0.001] * 90 + [0.004] * 10)
    up = dict(limiter_status('temperature_limiter', 'pipe', L, 3, 0.0, (True, stats)).values)
    assert (up['link'], up['requests'], up['errors'], up['reconnects']) == ('up', '40', '2', '1')
    assert up['round_trip_p99_ms'] == '4' and up['last_error'] == 'timeout'
    st = limiter_status('temperature_limiter', 'pipe', L, 3, 0.0, (False, stats))
    assert dict(st.values)['link'] == 'down' and 'link is down (timeout)' in st.message
    assert 'link' not in dict(limiter_status('temperature_limiter', 'pipe', L, 3, 0.0).values)


def test_limiter_config_refuses_a_bad_lockout():
    with pytest.raises(ValueError, match='reset_lockout'):
        LimiterConfig(reset_lockout_attempts=0)
