"""Supervision: sample kinds, stale data, safe modes, alarms with hysteresis,
the latched trip, the power override, config checks, and a property test.

Conventions pinned here (module doc of ``skintrace_control.supervision``):
alarms set strictly beyond their limit (T < low, T > high) and clear at the
edge of the hysteresis band inclusive (T >= low + hyst, T <= high - hyst); the
trip sets at T >= trip_c and may be reset when T < trip_c - hyst; data is
stale after MORE than stale_periods * h without a valid sample.
"""

import ast
import math

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest


from skintrace_control import supervision  # noqa: E402
from skintrace_control.supervision import (  # noqa: E402
    KINDS, MODES, Alarms, SupervisionConfig, Supervisor, Verdict)

H = 10 * 10 ** 9           # sample period [ns]
STALE = 3 * H              # default stale_periods * h [ns]


def started(config=None, temperature=80.0):
    """A supervisor that has seen one valid sample at t = 0 (mode 'run')."""
    sup = Supervisor(config or SupervisionConfig())
    v = sup.check_sample(0, temperature)
    assert v.kind == 'ok'
    return sup


def feed(sup, temperatures, k0=1):
    """Samples k0, k0+1, ... one period apart; the list of verdicts."""
    return [sup.check_sample((k0 + i) * H, t) for i, t in enumerate(temperatures)]


# --- first sample, kinds ----------------------------------------------------------
def test_init_then_first_valid_sample_runs_without_reinit():
    sup = Supervisor(SupervisionConfig())
    assert sup.mode == 'init'
    assert sup.alarms == Alarms()
    assert sup.power_override(500.0, 400.0) == (0.0, 'init')
    v = sup.check_sample(0, 80.0)
    assert isinstance(v, Verdict)
    assert (v.kind, v.use_measurement, v.reinit, v.mode, v.message) == ('ok', True, False,
                                                                        'run', '')
    assert v.measurement_c == 80.0
    assert sup.mode == 'run' and not sup.needs_reinit
    assert sup.last_valid_c == 80.0 and sup.last_valid_stamp_ns == 0


BAD = [
    (math.nan, 'nan'),
    (math.inf, 'inf'),
    (-math.inf, 'inf'),
    (-40.001, 'out_of_range'),
    (250.001, 'out_of_range'),
    (1e308, 'out_of_range'),
    (-1e308, 'out_of_range'),
    (10 ** 400, 'out_of_range'),        # an int too large for a float
    (None, 'nan'),
    ('80.0', 'nan'),                    # a string is not a number, even a numeric one
    (b'80', 'nan'),
    ([80.0, 81.0], 'nan'),
    (object(), 'nan'),
    (True, 'nan'),
    (complex(80, 1), 'nan'),
]


@pytest.mark.parametrize('safe_mode, mode', [('hold', 'safe_hold'), ('zero', 'safe_zero')])
@pytest.mark.parametrize('value, kind', BAD, ids=[f'{k}-{i}' for i, (_, k) in enumerate(BAD)])
def test_R7_bad_sample_kinds_raise_sensor_failure(value, kind, safe_mode, mode):
    sup = started(SupervisionConfig(safe_mode=safe_mode))
    v = sup.check_sample(H, value)
    assert v.kind == kind
    assert not v.use_measurement and not v.reinit
    assert v.mode == mode == sup.mode
    assert v.alarms.sensor_failure and sup.alarms.sensor_failure
    assert v.message and '\n' not in v.message and kind in v.message
    assert sup.last_valid_c == 80.0          # the bad value is not remembered


@pytest.mark.parametrize('value', [-40.0, 250.0])
def test_range_bounds_are_valid(value):
    v = started().check_sample(H, value)
    assert v.kind == 'ok' and not v.alarms.sensor_failure


@pytest.mark.parametrize('stamp, kind', [(H, 'duplicate'), (H - 1, 'out_of_order'),
                                         (0, 'out_of_order'), (-5 * H, 'out_of_order')])
def test_R13_duplicate_and_out_of_order_change_nothing(stamp, kind):
    sup = started()
    assert sup.check_sample(H, 70.0).kind == 'ok'
    before = (sup.mode, sup.alarms, sup.last_valid_c, sup.last_valid_stamp_ns)
    v = sup.check_sample(stamp, 50.0)        # 50 would raise the low alarm if it were used
    assert v.kind == kind
    assert not v.use_measurement and not v.reinit
    assert v.message
    assert (sup.mode, sup.alarms, sup.last_valid_c, sup.last_valid_stamp_ns) == before
    assert not v.alarms.sensor_failure and not v.alarms.low


def test_duplicate_of_a_rejected_sample_is_a_duplicate():
    sup = started()
    assert sup.check_sample(H, math.nan).kind == 'nan'
    assert sup.check_sample(H, 80.0).kind == 'duplicate'
    assert sup.mode == 'safe_hold'                      # the duplicate did not recover it
    v = sup.check_sample(2 * H, 80.0)
    assert v.kind == 'ok' and v.reinit and sup.mode == 'run'


@pytest.mark.parametrize('stamp', [math.nan, math.inf, -math.inf, None, '10', 1.5j, True])
def test_R7_bad_stamp_is_a_nan_sample(stamp):
    sup = started()
    v = sup.check_sample(stamp, 80.0)
    assert v.kind == 'nan' and not v.use_measurement and v.alarms.sensor_failure
    assert 'stamp' in v.message
    assert sup.check_sample(H, 80.0).reinit                # next good sample recovers


def test_float_stamp_is_accepted_as_ns():
    sup = started()
    assert sup.check_sample(float(H), 80.0).kind == 'ok'
    assert sup.check_sample(H, 80.0).kind == 'duplicate'


# --- stale data ---------------------------------------------------------------------
@pytest.mark.parametrize('safe_mode, mode', [('hold', 'safe_hold'), ('zero', 'safe_zero')])
def test_R8_stale_via_tick(safe_mode, mode):
    sup = started(SupervisionConfig(safe_mode=safe_mode))
    assert sup.tick(H) is None
    assert sup.tick(STALE) is None                      # exactly 3 h: still fresh
    v = sup.tick(STALE + 1)
    assert v.kind == 'stale' and v.mode == mode and v.alarms.sensor_failure
    assert not v.use_measurement and not v.reinit
    assert v.message and 'stale' in v.message
    again = sup.tick(STALE + H)
    assert again.kind == 'stale' and again.message == ''    # logged once
    back = sup.check_sample(4 * H, 80.0)
    assert back.kind == 'ok' and back.reinit and back.use_measurement and back.mode == 'run'
    assert sup.tick(4 * H + 1) is None
    assert not sup.check_sample(5 * H, 80.0).reinit


def test_stale_before_any_sample():
    sup = Supervisor(SupervisionConfig())
    assert sup.tick(7 * H) is None                      # first time seen
    assert sup.tick(7 * H + STALE) is None
    v = sup.tick(7 * H + STALE + 1)
    assert v.kind == 'stale' and sup.mode == 'safe_hold'
    assert sup.power_override(300.0, 300.0) == (0.0, 'safe_hold')    # nothing good to hold
    assert sup.check_sample(11 * H, 80.0).reinit


@pytest.mark.parametrize('gap, stale', [(STALE, False), (STALE + 1, True), (10 * H, True)])
def test_R8_stale_by_stamp_gap(gap, stale):
    sup = started()
    v = sup.check_sample(gap, 80.0)
    assert v.kind == 'ok' and v.use_measurement and v.mode == 'run'
    assert v.reinit is stale
    assert ('stale' in v.message) is stale


def test_stale_gap_with_slow_recovery_enters_safe_mode():
    sup = started(SupervisionConfig(recovery_samples=2))
    v = sup.check_sample(10 * H, 80.0)
    assert v.kind == 'ok' and not v.use_measurement and v.mode == 'safe_hold'
    v = sup.check_sample(11 * H, 80.0)
    assert v.use_measurement and v.reinit and v.mode == 'run'


def test_only_out_of_order_samples_go_stale():
    sup = started()
    assert sup.check_sample(H, 80.0).kind == 'ok'
    for k in range(2, 6):
        assert sup.check_sample(0, 80.0).kind == 'out_of_order'
        sup.tick(k * H)
    assert sup.mode == 'safe_hold'


@pytest.mark.parametrize('now', [math.nan, None, 'x', math.inf])
def test_tick_ignores_bad_times(now):
    sup = started()
    assert sup.tick(now) is None
    assert sup.mode == 'run'


# --- mode transitions and reinit -----------------------------------------------------
@pytest.mark.parametrize('safe_mode, mode', [('hold', 'safe_hold'), ('zero', 'safe_zero')])
@pytest.mark.parametrize('recovery', [1, 2, 4])
def test_R11_run_safe_run_reinit_exactly_once(safe_mode, mode, recovery):
    sup = started(SupervisionConfig(safe_mode=safe_mode, recovery_samples=recovery))
    verdicts = feed(sup, [80.0, math.nan, math.inf] + [80.0] * (recovery + 3))
    modes = [v.mode for v in verdicts]
    assert modes[:3] == ['run', mode, mode]
    assert modes[3:3 + recovery - 1] == [mode] * (recovery - 1)
    assert modes[3 + recovery - 1:] == ['run'] * 4
    reinits = [i for i, v in enumerate(verdicts) if v.reinit]
    assert reinits == [3 + recovery - 1]
    assert all(v.use_measurement == (v.mode == 'run') for v in verdicts)
    assert not verdicts[-1].alarms.sensor_failure
    assert 'recovered' in verdicts[3 + recovery - 1].message


def test_R11_bad_sample_during_recovery_restarts_the_count():
    sup = started(SupervisionConfig(recovery_samples=3))
    vs = feed(sup, [math.nan, 80.0, 80.0, -math.inf, 80.0, 80.0, 80.0])
    assert [v.mode for v in vs] == ['safe_hold'] * 6 + ['run']
    assert [v.reinit for v in vs] == [False] * 6 + [True]


def test_R11_duplicates_do_not_count_towards_recovery():
    sup = started(SupervisionConfig(recovery_samples=2))
    sup.check_sample(H, math.nan)
    assert sup.check_sample(2 * H, 80.0).mode == 'safe_hold'
    assert sup.check_sample(2 * H, 80.0).kind == 'duplicate'
    assert sup.mode == 'safe_hold'
    assert sup.check_sample(3 * H, 80.0).mode == 'run'


def test_failure_from_init_recovers_with_reinit():
    sup = Supervisor(SupervisionConfig(safe_mode='zero'))
    v = sup.check_sample(0, math.nan)
    assert v.mode == 'safe_zero' and sup.needs_reinit
    v = sup.check_sample(H, 80.0)
    assert v.mode == 'run' and v.reinit and not sup.needs_reinit


# --- power override ------------------------------------------------------------------
@pytest.mark.parametrize('safe_mode, expected', [('hold', (400.0, 'safe_hold')),
                                                 ('zero', (0.0, 'safe_zero'))])
def test_power_override_hold_vs_zero(safe_mode, expected):
    sup = started(SupervisionConfig(safe_mode=safe_mode))
    assert sup.power_override(500.0, 400.0) == (500.0, 'run')
    sup.check_sample(H, math.nan)
    assert sup.power_override(500.0, 400.0) == expected


@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf, -5.0, -0.0, None, 'x'])
def test_R16_power_override_never_sends_bad_power(bad):
    sup = started()
    p, mode = sup.power_override(bad, 100.0)
    assert (p, mode) == (0.0, 'run') and math.copysign(1.0, p) == 1.0
    sup.check_sample(H, math.nan)
    p, mode = sup.power_override(100.0, bad)
    assert (p, mode) == (0.0, 'safe_hold') and math.copysign(1.0, p) == 1.0


def test_R16_power_override_tripped_is_zero_in_every_safe_mode():
    for safe_mode in ('hold', 'zero'):
        sup = started(SupervisionConfig(safe_mode=safe_mode))
        sup.check_sample(H, 112.0)
        assert sup.power_override(800.0, 800.0) == (0.0, 'tripped')
        sup.check_sample(2 * H, math.nan)               # sensor fails while tripped
        assert sup.mode == 'tripped'
        assert sup.power_override(800.0, 800.0) == (0.0, 'tripped')


# --- alarms with hysteresis ---------------------------------------------------------
# (temperature, expected low, expected high) after each sample, hysteresis 1 K
LOW_SEQ = [(70.0, False), (60.0, False), (59.999, True), (59.0, True), (60.0, True),
           (60.999, True), (61.0, False), (60.5, False), (60.0, False), (59.9, True)]
HIGH_SEQ = [(80.0, False), (95.0, False), (95.001, True), (96.0, True), (95.0, True),
            (94.001, True), (94.0, False), (94.5, False), (95.0, False), (95.1, True)]


@pytest.mark.parametrize('which, seq', [('low', LOW_SEQ), ('high', HIGH_SEQ)])
def test_R17_alarm_edges_with_hysteresis(which, seq):
    sup = started()
    previous = False
    for k, (t, expected) in enumerate(seq, start=1):
        v = sup.check_sample(k * H, t)
        assert getattr(v.alarms, which) is expected, (k, t)
        assert bool(v.message) is (expected != previous), (k, t, v.message)
        assert v.mode == 'run' and v.use_measurement
        previous = expected


@pytest.mark.parametrize('which, limit', [('low', 60.0), ('high', 95.0)])
def test_zero_hysteresis_clears_exactly_at_the_limit(which, limit):
    sup = started(SupervisionConfig(hysteresis_c=0.0))
    beyond = limit - 0.5 if which == 'low' else limit + 0.5
    assert getattr(sup.check_sample(H, beyond).alarms, which)
    assert not getattr(sup.check_sample(2 * H, limit).alarms, which)


def test_cold_start_raises_low_alarm_and_alarms_hold_while_sensor_failed():
    sup = Supervisor(SupervisionConfig())
    assert sup.check_sample(0, 20.0).alarms.low
    v = sup.check_sample(H, math.nan)
    assert v.alarms.low and v.alarms.sensor_failure
    v = sup.check_sample(2 * H, 70.0)
    assert not v.alarms.low and not v.alarms.sensor_failure


# --- trip -------------------------------------------------------------------------
def test_R12_trip_latches_and_resets_only_below_the_band():
    sup = started()
    v = sup.check_sample(H, 110.0)                      # exactly trip_c trips
    assert v.mode == 'tripped' and v.alarms.trip and v.alarms.high
    assert not v.use_measurement and 'TRIP' in v.message
    for k, t in enumerate([105.0, 100.0, 90.0], start=2):   # stays latched while cooling
        v = sup.check_sample(k * H, t)
        assert v.mode == 'tripped' and v.alarms.trip and not v.use_measurement
    assert not v.alarms.high                            # the high alarm itself cleared
    sup.check_sample(5 * H, 109.5)
    ok, msg = sup.reset_trip('operator')
    assert not ok and 'refused' in msg and '109' in msg and sup.mode == 'tripped'
    sup.check_sample(6 * H, 109.0)                      # exactly trip_c - hysteresis: refused
    ok, msg = sup.reset_trip('operator')
    assert not ok and sup.alarms.trip
    sup.check_sample(7 * H, 108.9)
    ok, msg = sup.reset_trip('operator: pump restarted')
    assert ok and 'cleared' in msg and 'pump restarted' in msg
    assert sup.mode == 'run' and not sup.alarms.trip and sup.needs_reinit
    # after a reset there is no good power to hold until the controller has run
    assert sup.power_override(0.0, 900.0) == (0.0, 'run')
    v = sup.check_sample(8 * H, 108.0)
    assert v.use_measurement and v.reinit and v.mode == 'run'
    assert not sup.check_sample(9 * H, 108.5).reinit
    v = sup.check_sample(10 * H, 110.5)                 # re-exceeded: trips again
    assert v.mode == 'tripped' and v.alarms.trip


def test_reset_without_trip_succeeds_and_changes_nothing():
    sup = started()
    ok, msg = sup.reset_trip('test')
    assert ok and 'no trip' in msg and sup.mode == 'run' and not sup.needs_reinit


def test_R12_reset_refused_while_sensor_failed():
    sup = started()
    sup.check_sample(H, 111.0)
    sup.check_sample(2 * H, 50.0)
    sup.check_sample(3 * H, math.nan)
    ok, msg = sup.reset_trip('test')
    assert not ok and 'sensor' in msg and sup.mode == 'tripped'
    sup.check_sample(4 * H, 50.0)
    assert sup.reset_trip(None)[0]                      # a non-str reason does not raise
    assert sup.mode == 'run'


def test_reset_with_sensor_failed_after_trip_leaves_safe_mode_pending():
    sup = started(SupervisionConfig(recovery_samples=2))
    sup.check_sample(H, 115.0)
    sup.check_sample(2 * H, 50.0)
    sup.check_sample(3 * H, math.inf)
    assert not sup.reset_trip('x')[0]
    sup.check_sample(4 * H, 50.0)                       # 1 of 2 recovery samples
    assert not sup.reset_trip('x')[0]
    v = sup.check_sample(5 * H, 50.0)
    assert v.mode == 'tripped' and not v.alarms.sensor_failure
    assert sup.reset_trip('x')[0]


def test_trip_dominates_sensor_failure_and_is_seen_during_recovery():
    sup = started(SupervisionConfig(recovery_samples=3, safe_mode='hold'))
    sup.check_sample(H, math.nan)
    v = sup.check_sample(2 * H, 120.0)                  # valid, still recovering: trips
    assert v.mode == 'tripped' and v.alarms.trip and v.alarms.sensor_failure


def test_trip_on_first_sample_and_at_valid_max():
    sup = Supervisor(SupervisionConfig())
    v = sup.check_sample(0, 250.0)
    assert v.kind == 'ok' and v.mode == 'tripped'
    assert sup.power_override(100.0, 100.0) == (0.0, 'tripped')


# --- config ----------------------------------------------------------------------
@pytest.mark.parametrize('kwargs, field', [
    ({'sample_period_s': 0.0}, 'sample_period_s'),
    ({'sample_period_s': -10.0}, 'sample_period_s'),
    ({'sample_period_s': math.nan}, 'sample_period_s'),
    ({'sample_period_s': 1e300}, 'sample_period_s'),
    ({'sample_period_s': '10'}, 'sample_period_s'),
    ({'valid_min_c': 60.0}, 'valid_min_c'),
    ({'valid_min_c': -math.inf}, 'valid_min_c'),
    ({'low_alarm_c': 95.0}, 'low_alarm_c'),
    ({'high_alarm_c': 110.0}, 'high_alarm_c'),
    ({'trip_c': 251.0}, 'valid_max_c'),
    ({'valid_max_c': 100.0}, 'valid_max_c'),
    ({'hysteresis_c': -0.1}, 'hysteresis_c'),
    ({'hysteresis_c': 35.0}, 'hysteresis_c'),
    ({'hysteresis_c': None}, 'hysteresis_c'),
    ({'stale_periods': 0}, 'stale_periods'),
    ({'stale_periods': 2.5}, 'stale_periods'),
    ({'stale_periods': True}, 'stale_periods'),
    ({'recovery_samples': 0}, 'recovery_samples'),
    ({'recovery_samples': '1'}, 'recovery_samples'),
    ({'safe_mode': 'off'}, 'safe_mode'),
])
def test_config_rejected_with_reason(kwargs, field):
    with pytest.raises(ValueError, match=field):
        SupervisionConfig(**kwargs)


def test_config_trip_may_equal_valid_max_and_describe():
    cfg = SupervisionConfig(trip_c=250.0)
    assert cfg.describe()['trip_c'] == 250.0
    assert SupervisionConfig().stale_after_ns == STALE
    with pytest.raises(TypeError):
        SupervisionConfig(10.0)                         # keyword-only
    with pytest.raises(ValueError, match='SupervisionConfig'):
        Supervisor({'trip_c': 100.0})


def test_module_is_pure():
    """No ROS and no clock: only the standard library's math, numbers, dataclasses and
    the infra's number check."""
    with open(supervision.__file__, encoding='utf-8') as f:
        tree = ast.parse(f.read())
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            imported.update(a.name.split('.')[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            imported.add((node.module or '').split('.')[0])
    assert imported == {'dataclasses', 'math', 'numbers', 'skintrace_infra'}


# --- property test ---------------------------------------------------------------
_values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-60.0, max_value=270.0),
    st.sampled_from([59.0, 60.0, 61.0, 94.0, 95.0, 96.0, 109.0, 110.0, 111.0]),
    st.integers(min_value=-10 ** 400, max_value=10 ** 400),
    st.none(), st.text(max_size=3))
_stamps = st.one_of(
    st.integers(min_value=-2 ** 70, max_value=2 ** 70),
    st.integers(min_value=-2, max_value=40).map(lambda k: k * H),
    st.floats(allow_nan=True, allow_infinity=True))
_ops = st.one_of(
    st.tuples(st.just('sample'), _stamps, _values),
    st.tuples(st.just('tick'), _stamps, st.none()),
    st.tuples(st.just('reset'), st.none(), st.one_of(st.text(max_size=5), st.none())),
    st.tuples(st.just('power'), _values, _values))


@settings(max_examples=300, deadline=None)
@given(ops=st.lists(_ops, max_size=40),
       safe_mode=st.sampled_from(['hold', 'zero']),
       recovery=st.integers(min_value=1, max_value=3))
def test_property_never_raises_and_stays_consistent(ops, safe_mode, recovery):
    sup = Supervisor(SupervisionConfig(safe_mode=safe_mode, recovery_samples=recovery))
    for op, a, b in ops:
        v = None
        if op == 'sample':
            v = sup.check_sample(a, b)
        elif op == 'tick':
            v = sup.tick(a)
        elif op == 'reset':
            ok, msg = sup.reset_trip(b)
            assert isinstance(ok, bool) and isinstance(msg, str) and '\n' not in msg
            assert ok is not sup.alarms.trip
        else:
            p, mode = sup.power_override(a, b)
            assert isinstance(p, float) and math.isfinite(p) and p >= 0.0
            assert math.copysign(1.0, p) == 1.0
            assert mode == sup.mode
            if mode in ('init', 'safe_zero', 'tripped'):
                assert p == 0.0
        assert sup.mode in MODES
        if v is not None:
            assert v.kind in KINDS and v.mode in MODES and v.mode == sup.mode
            assert v.alarms == sup.alarms
            assert isinstance(v.message, str) and '\n' not in v.message
            assert not v.reinit or v.use_measurement
            assert not v.use_measurement or (v.kind == 'ok' and v.mode == 'run')
            if v.kind in ('nan', 'inf', 'out_of_range', 'stale'):
                assert v.alarms.sensor_failure and not v.use_measurement
        assert (sup.mode == 'tripped') is sup.alarms.trip
        assert (sup.mode in ('safe_hold', 'safe_zero')) is (sup.alarms.sensor_failure
                                                            and not sup.alarms.trip)


# --- stuck sensor (flatline) ------------------------------------------------------------
def _feed(sup, values, powers, k0=0):
    """Samples ``values`` at k0.., each followed by power_override(request) = powers[i]."""
    kinds = []
    for i, (y, p) in enumerate(zip(values, powers)):
        v = sup.check_sample((k0 + i) * H, y)
        kinds.append(v.kind)
        sup.power_override(p, p)
    return kinds


def test_R9_flat_reading_with_steady_heating_is_not_stuck():
    """A noise-free pipe at steady state repeats its value exactly: not a failure."""
    sup = Supervisor(SupervisionConfig())
    kinds = _feed(sup, [80.0] * 500, [17_779.7] * 500)
    assert set(kinds) == {'ok'} and sup.mode == 'run'


def test_R9_flat_reading_while_the_heating_ramps_is_stuck_until_the_value_moves():
    """Hand count (stuck_samples 12, band 0, 1000 W): powers 0, 100, 200 ... W; the
    first half of a run of r samples holds the powers of samples 0 .. r//2 - 1, whose
    span is 100 (r//2 - 1) W >= 1000 W first at r//2 = 11, r = 22: the 22nd sample
    (index 21) is 'stuck'; the sensor stays failed while flat, then recovers."""
    sup = Supervisor(SupervisionConfig(recovery_samples=1))
    n = 30
    kinds = _feed(sup, [76.2] * n, [100.0 * i for i in range(n)])
    assert kinds[:21] == ['ok'] * 21 and kinds[21:] == ['stuck'] * (n - 21)
    assert sup.mode == 'safe_hold' and sup.alarms.sensor_failure
    events = sup.take_events()
    assert sum(e.kind == 'sensor_failure' for e in events) == 0   # taken by the verdicts
    # the value moves (the transmitter repaired): valid again, recovered
    (kind,) = _feed(sup, [75.9], [0.0], k0=n)
    assert kind == 'ok' and sup.mode == 'run'


def test_R9_stuck_window_and_band():
    """Shorter than stuck_samples never trips however big the change; values inside
    stuck_band_c count as flat; stuck_samples 0 switches the check off."""
    sup = Supervisor(SupervisionConfig(stuck_samples=40))
    assert set(_feed(sup, [50.0] * 39, [1e4 * (i % 2) for i in range(39)])) == {'ok'}
    assert _feed(sup, [50.0], [0.0], k0=39) == ['stuck']
    banded = Supervisor(SupervisionConfig(stuck_band_c=0.05))
    vals = [50.0 + 0.04 * (i % 2) for i in range(30)]
    assert 'stuck' in _feed(banded, vals, [500.0 * i for i in range(30)])
    off = Supervisor(SupervisionConfig(stuck_samples=0))
    assert set(_feed(off, [50.0] * 100, [100.0 * i for i in range(100)])) == {'ok'}


def test_flatline_waits_for_the_known_dead_time():
    """Hand count (stuck_samples 12, band 0, 1000 W): a step of the heating 36 kW,
    20 kW, then 12 kW held, on a pipe with d = 13. The power sent after the run's
    sample j shows first at sample j + 14, so at a run of r samples only the first
    min(r // 2, r - 14) powers count. A healthy sensor that moves at sample 14 (the
    first response) is never stuck; unknown d (0) calls it stuck at sample 11 (a run of
    12, first half 36 / 20 / 12 kW). A truly stuck one is caught at a run of 16 (index
    15): the first two powers, 36 and 20 kW, are then due."""
    powers = [36_000.0, 20_000.0] + [12_000.0] * 30
    healthy = [20.0] * 14 + [20.0 + 0.1 * i for i in range(1, 18)]
    known = Supervisor(SupervisionConfig())
    known.plant_delay_samples = 13
    assert set(_feed(known, healthy, powers)) == {'ok'} and known.mode == 'run'
    unknown = Supervisor(SupervisionConfig())
    kinds = _feed(unknown, healthy, powers)
    assert kinds[:11] == ['ok'] * 11 and kinds[11:14] == ['stuck'] * 3
    frozen = Supervisor(SupervisionConfig())
    frozen.plant_delay_samples = 13
    kinds = _feed(frozen, [20.0] * 20, powers)
    assert kinds[:15] == ['ok'] * 15 and kinds[15:] == ['stuck'] * 5


@pytest.mark.parametrize('bad', [-1, 2.5, True, '13'])
def test_plant_delay_samples_rejected(bad):
    sup = Supervisor(SupervisionConfig())
    with pytest.raises(ValueError, match='plant_delay_samples'):
        sup.plant_delay_samples = bad
    assert sup.plant_delay_samples == 0


@pytest.mark.parametrize('field, bad', [('stuck_samples', 1), ('stuck_samples', -3),
                                        ('stuck_samples', 2.5), ('stuck_band_c', -0.1),
                                        ('stuck_power_change_w', 0.0)])
def test_flatline_config_rejected(field, bad):
    with pytest.raises(ValueError, match=field):
        SupervisionConfig(**{field: bad})


# --- stuck sensor (noise flatline) ------------------------------------------------------
def _feed_verdicts(sup, values, powers, k0=0):
    out = []
    for i, (y, p) in enumerate(zip(values, powers)):
        out.append(sup.check_sample((k0 + i) * H, y))
        sup.power_override(p, p)
    return out


def test_R10_repeat_probability_matches_a_monte_carlo_count():
    """Outside oracle: the share of runs of n equal quantised readings counted over
    400 000 draws of numpy's generator agrees with the closed sum (worst offset, so it
    may only be above the count)."""
    rng = np.random.default_rng(7)
    for s, q, n in [(0.1, 0.1, 2), (0.1, 0.1, 3), (0.2, 0.1, 2)]:
        r = np.round((0.0 + rng.normal(0.0, s, size=(400_000, n))) / q)
        share = float(np.mean(np.all(r == r[:, :1], axis=1)))
        p = supervision.repeat_probability(s, q, n)
        assert share <= p + 0.003 and p - share < 0.02, (s, q, n, share, p)
    assert supervision.repeat_probability(0.2, 0.0, 2) == 0.0
    assert supervision.repeat_probability(0.0, 0.1, 5) == 1.0


def test_R10_flatline_check_is_set_from_the_noise_and_off_below_the_resolution():
    assert SupervisionConfig().flatline_samples == 0                    # no noise expected
    assert SupervisionConfig(expected_noise_c=0.2).flatline_samples == 3  # continuous reading
    assert SupervisionConfig(expected_noise_c=0.05, sensor_resolution_c=0.1).flatline_samples == 0
    n = SupervisionConfig(expected_noise_c=0.1, sensor_resolution_c=0.1).flatline_samples
    assert supervision.repeat_probability(0.1, 0.1, n) <= supervision.FLATLINE_FALSE_ALARM
    assert supervision.repeat_probability(0.1, 0.1, n - 1) > supervision.FLATLINE_FALSE_ALARM


@pytest.mark.parametrize('noise_c, resolution_c', [(0.05, 0.1), (0.1, 0.1), (0.3, 0.1)])
def test_R10_a_noisy_quantised_transmitter_gives_no_false_alarm(noise_c, resolution_c):
    """A steady pipe read by a 0.1 K transmitter for 30 000 samples: never stuck, whether
    the check is off (noise below the resolution) or on."""
    rng = np.random.default_rng(3)
    sup = Supervisor(SupervisionConfig(expected_noise_c=noise_c, sensor_resolution_c=resolution_c))
    ys = np.round((80.03 + rng.normal(0.0, noise_c, 30_000)) / resolution_c) * resolution_c
    kinds = _feed(sup, ys.tolist(), [17_000.0] * len(ys))
    assert set(kinds) == {'ok'} and sup.mode == 'run'


@pytest.mark.parametrize('noise_c, resolution_c', [(0.2, 0.0), (0.1, 0.1)])
def test_R10_a_reading_that_stops_varying_is_a_stuck_sensor_until_it_moves(noise_c,
                                                                          resolution_c):
    cfg = SupervisionConfig(expected_noise_c=noise_c, sensor_resolution_c=resolution_c,
                            recovery_samples=1)
    n = cfg.flatline_samples
    rng = np.random.default_rng(5)
    sup = Supervisor(cfg)
    noisy = (80.0 + rng.normal(0.0, noise_c, 50)).tolist()
    if resolution_c:
        noisy = [round(y / resolution_c) * resolution_c for y in noisy]
    assert set(_feed(sup, noisy, [17_000.0] * 50)) == {'ok'}
    frozen = [noisy[-1] + 0.5] * (n + 5)      # steady heating: only the flatline can see it
    verdicts = _feed_verdicts(sup, frozen, [17_000.0] * len(frozen), k0=50)
    kinds = [v.kind for v in verdicts]
    assert kinds[:n - 1] == ['ok'] * (n - 1) and set(kinds[n - 1:]) == {'stuck'}
    (ev,) = [e for v in verdicts for e in v.events if e.kind == 'sensor_failure']
    assert ev.cause == 'stuck_flatline' and ev.stamp_ns == (50 + n - 1) * H
    assert sup.mode == 'safe_hold' and sup.alarms.sensor_failure
    assert _feed(sup, [frozen[0] + 0.4], [17_000.0], k0=50 + len(frozen)) == ['ok']
    assert sup.mode == 'run'


def test_R9_the_model_check_files_its_cause():
    sup = Supervisor(SupervisionConfig(recovery_samples=1))
    verdicts = _feed_verdicts(sup, [76.2] * 30, [100.0 * i for i in range(30)])
    assert [e.cause for v in verdicts for e in v.events
            if e.kind == 'sensor_failure'] == ['stuck_model']


@pytest.mark.parametrize('field', ['expected_noise_c', 'sensor_resolution_c'])
def test_R10_flatline_config_rejected(field):
    with pytest.raises(ValueError, match=field):
        SupervisionConfig(**{field: -0.1})
