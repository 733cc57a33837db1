"""The supervised loop core against hand recursions.

The oracle in each test is a second controller driven by hand with the
documented calls (``update``, ``set_applied_power``, ``reset(y, p, setpoint_c=r)``)
and the supervision rules of ``skintrace_control.supervision`` (stale after
MORE than stale_periods * h, trip at T >= trip_c, ...): the loop must give
the same powers, bit for bit, and the same modes.
"""

import math

import numpy as np
import pytest

from skintrace_control.closed_loop import build, simulate
from skintrace_control.supervised_loop import SupervisedLoop, WallStaleWatch, earliest_ns
from skintrace_control.supervision import SupervisionConfig
from skintrace_plant.faults import Fault, FaultInjector, parse_fault
from skintrace_plant.simulator import PlantConfig

H = 10 * 10 ** 9     # sample period [ns]
R = 80.0             # setpoint [degC]


def pair(kind='ladrc'):
    """(loop, its commander, a twin controller for the hand recursion)."""
    ctl, cmd = build(kind, 'robust', PlantConfig())
    twin, _ = build(kind, 'robust', PlantConfig())
    return SupervisedLoop(ctl, SupervisionConfig(), setpoint_c=R,
                          applied_power_timeout_s=1.0), cmd, twin


def run_samples(loop, cmd, twin, temps, k0=0):
    """Valid samples k0.. through loop and twin; the echo is the commander's power."""
    for i, y in enumerate(temps):
        (ans,) = loop.on_sample((k0 + i) * H, y)
        ref = twin.update(y, R)
        assert ans.mode == 'run' and ans.power_w == ref.power_w
        p = cmd.command(ans.power_w).expected_power_w
        assert loop.on_applied(ans.stamp_ns, p) == []
        twin.set_applied_power(p)
    return ans


def modes(loop):
    return [c['mode'] for c in loop.mode_changes]


@pytest.mark.parametrize('kind', ['ladrc', 'pid'])
@pytest.mark.parametrize('notice_echoed', [True, False])
def test_R8_stale_data_holds_then_R11_returns_bumplessly(kind, notice_echoed):
    loop, cmd, twin = pair(kind)
    temps = [20.0 + 3 * k for k in range(10)]
    last = run_samples(loop, cmd, twin, temps)
    held = last.power_w
    # no samples: ticks at t_10 .. t_12 are still fresh (gap <= 3 h), t_13 is stale
    for k in (10, 11, 12):
        assert loop.on_tick(k * H) is None and loop.mode == 'run'
    notice = loop.on_tick(13 * H)
    assert notice.notice and notice.mode == 'safe_hold' and notice.power_w == held
    assert notice.stamp_ns == 13 * H and notice.output is None
    assert notice.verdict.alarms.sensor_failure
    if notice_echoed:   # the commander answered the notice: the held power is applied
        assert loop.on_applied(notice.stamp_ns, cmd.command(held).expected_power_w) == []
        restart = cmd.command(held).expected_power_w
    else:               # nothing came back: the far side's watchdog has switched off
        restart = 0.0
    again = loop.on_tick(14 * H)          # still stale: a notice on every tick, no new event
    assert again.mode == 'safe_hold'
    # data back: recovered, re-initialised from (y, restart power), then the law
    y = 48.0
    earlier = loop.earlier_power_w(15 * H)
    # the history: the echoes of samples 0..9, nothing reached the far side for
    # 10..12 (taken as 0 W), sample 13's notice (echoed or not: 0 W)
    assert len(earlier) == 14 and all(p > 0.0 for p in earlier[:10])
    assert earlier[10:13] == [0.0, 0.0, 0.0]
    assert earlier[13] == (restart if notice_echoed else 0.0)
    (ans,) = loop.on_sample(15 * H, y)
    twin.reset(y, restart, setpoint_c=R, earlier_power_w=earlier)
    ref = twin.update(y, R)
    assert ans.mode == 'run' and ans.power_w == ref.power_w
    assert ans.restart_power_w == restart
    # bumpless: the first request after the return is the restart power (before limits)
    assert ans.output.unlimited_power_w == pytest.approx(restart, abs=1e-6)
    assert modes(loop) == ['run', 'safe_hold', 'run']
    kinds = [e.kind for e in loop.take_events()]
    assert kinds.count('sensor_failure') == 1 and kinds.count('sensor_recovered') == 1
    assert kinds.count('restart') == 1


def test_R12_trip_latches_on_the_measured_value_and_resets():
    loop, cmd, twin = pair()
    run_samples(loop, cmd, twin, [70.0, 71.0, 72.0])
    (ans,) = loop.on_sample(3 * H, 115.0)
    assert ans.mode == 'tripped' and ans.power_w == 0.0 and ans.output is None
    assert ans.trip_value_c == 115.0 and '115' in ans.trip_cause and '110' in ans.trip_cause
    loop.on_applied(ans.stamp_ns, cmd.zero().expected_power_w)
    (ans,) = loop.on_sample(4 * H, 80.0)                 # cooled: still latched
    assert ans.mode == 'tripped' and ans.power_w == 0.0 and ans.trip_value_c == 115.0
    loop.on_applied(ans.stamp_ns, 0.0)
    ok, msg = loop.reset_trip('test')
    assert ok and '115' in msg and loop.mode == 'run'
    earlier = loop.earlier_power_w(5 * H)
    (ans,) = loop.on_sample(5 * H, 75.0)
    twin.reset(75.0, 0.0, setpoint_c=R, earlier_power_w=earlier)   # the trip's 0 W was applied
    assert ans.mode == 'run' and ans.power_w == twin.update(75.0, R).power_w
    assert math.isnan(ans.trip_value_c) and ans.trip_cause == ''
    assert loop.trips == 1 and modes(loop) == ['run', 'tripped', 'run']
    events = loop.take_events()
    trip = [e for e in events if e.kind == 'trip']
    assert len(trip) == 1 and trip[0].value == 115.0 and trip[0].level == 'error'
    assert [e.kind for e in events].count('trip_reset') == 1


@pytest.mark.parametrize('bad', [math.nan, math.inf, 1e6, 2.1e-128 * 1e300 * 1e300])
def test_R12_a_trip_never_latches_on_an_invalid_measurement(bad):
    loop, cmd, twin = pair()
    run_samples(loop, cmd, twin, [70.0])
    (ans,) = loop.on_sample(H, bad)
    assert ans.mode == 'safe_hold' and not ans.verdict.alarms.trip and loop.trips == 0
    assert math.isnan(ans.trip_value_c)


def test_R3_restart_from_the_converter_measurement():
    """The converter's own report wins over the echo (source='converter')."""
    loop, cmd, twin = pair()
    run_samples(loop, cmd, twin, [50.0, 52.0, 54.0])
    (bad,) = loop.on_sample(3 * H, math.nan)
    assert bad.mode == 'safe_hold'
    loop.on_applied(bad.stamp_ns, cmd.command(bad.power_w).expected_power_w)   # echo
    loop.on_applied(bad.stamp_ns, 1234.5, source='converter')                 # measured
    assert loop.applied_power_w == 1234.5 and loop.applied_source == 'converter'
    loop.on_applied(bad.stamp_ns, 999.0)    # a later echo does not override the measurement
    assert loop.applied_power_w == 1234.5
    earlier = loop.earlier_power_w(4 * H)
    assert len(earlier) == 3 and 1234.5 not in earlier   # samples 0..2; 3's is the restart power
    (ans,) = loop.on_sample(4 * H, 56.0)
    twin.reset(56.0, 1234.5, setpoint_c=R, earlier_power_w=earlier)
    assert ans.restart_power_w == 1234.5 and ans.power_w == twin.update(56.0, R).power_w


def test_R15_a_sample_waits_for_the_applied_power_of_the_previous_one():
    loop, cmd, twin = pair()
    (a0,) = loop.on_sample(0, 30.0, wall_ns=0)
    twin.update(30.0, R)
    assert loop.on_sample(H, 31.0, wall_ns=1) == []            # overtook the echo: waits
    assert loop.on_sample(H, 31.0, wall_ns=2) == [] and loop.buffered == 1
    p0 = cmd.command(a0.power_w).expected_power_w
    (a1,) = loop.on_applied(0, p0)                              # released, in order
    twin.set_applied_power(p0)
    assert a1.stamp_ns == H and a1.power_w == twin.update(31.0, R).power_w
    # no echo for sample 1: sample 2 waits until the wall timeout, then the request
    # is taken as applied
    assert loop.on_sample(2 * H, 32.0, wall_ns=10) == []
    assert loop.poll(wall_ns=10 + 999_999_999) == []
    (a2,) = loop.poll(wall_ns=10 + 1_000_000_000)
    assert a2.power_w == twin.update(32.0, R).power_w
    assert [e.kind for e in loop.take_events()].count('applied_timeout') == 1
    # a repeated stamp gets the cached answer, an older one nothing
    (rep,) = loop.on_sample(2 * H, 32.0)
    assert rep.repeated and rep.power_w == a2.power_w
    assert loop.on_sample(H, 31.0) == []


MS = 10 ** 6   # 1 ms of wall time [ns]


def test_R15_next_deadline_is_the_applied_timeout_of_the_oldest_buffered_sample():
    """The node arms its wall timer for next_deadline_ns instead of polling: None while
    nothing waits; the oldest buffered sample's arrival + applied_power_timeout_s (1 s
    here); poll before it releases nothing, at it the timeout acts; a report that
    releases the buffer, or a changed timeout, moves it."""
    loop, cmd, twin = pair()
    assert loop.next_deadline_ns() is None
    (a0,) = loop.on_sample(0, 30.0, wall_ns=5 * MS)
    assert loop.next_deadline_ns() is None           # awaiting the echo, no sample waits
    assert loop.on_sample(H, 31.0, wall_ns=7 * MS) == []
    assert loop.on_sample(2 * H, 32.0, wall_ns=9 * MS) == [] and loop.buffered == 2
    assert loop.next_deadline_ns() == 7 * MS + 1000 * MS   # the oldest one's wait
    loop.applied_power_timeout_s = 0.25
    assert loop.next_deadline_ns() == 7 * MS + 250 * MS
    assert loop.poll(7 * MS + 250 * MS - 1) == [] and loop.buffered == 2
    # the echo of sample 0 releases sample 1; sample 2 now waits for sample 1's echo,
    # from its own arrival
    (a1,) = loop.on_applied(0, cmd.command(a0.power_w).expected_power_w)
    assert a1.stamp_ns == H and loop.next_deadline_ns() == 9 * MS + 250 * MS
    (a2,) = loop.poll(9 * MS + 250 * MS)
    assert a2.stamp_ns == 2 * H and loop.next_deadline_ns() is None
    assert [e.kind for e in loop.take_events()].count('applied_timeout') == 1
    assert loop.poll(10_000 * MS) == []                     # nothing due: nothing happens


def test_R15_no_deadline_without_an_applied_timeout():
    loop, cmd, twin = pair()
    loop.applied_power_timeout_s = 0.0
    loop.on_sample(0, 30.0, wall_ns=MS)
    assert loop.on_sample(H, 31.0, wall_ns=2 * MS) != []    # not buffered: never waits
    assert loop.next_deadline_ns() is None and loop.buffered == 0


def test_R8_wall_stale_watch_deadlines():
    """Hand-computed: stale_wall_s 10 ms, no grace; due 10 ms after the last sample,
    then every 10 ms after the last notice; a sample moves it; 0 turns it off."""
    w = WallStaleWatch(0.010, grace_s=0.0)
    assert w.due_ns() is None and not w.check(10 ** 12)   # before any sample: nothing
    w.on_sample(5 * MS)
    assert w.due_ns() == 15 * MS
    assert not w.check(15 * MS - 1) and w.check(15 * MS)
    assert w.due_ns() == 25 * MS and not w.check(20 * MS)
    assert w.check(40 * MS) and w.due_ns() == 50 * MS     # a late timer: from the notice
    w.on_sample(41 * MS)
    assert w.due_ns() == 51 * MS
    w.stale_wall_s = 0.0
    assert w.due_ns() is None and not w.check(10 ** 12)
    with pytest.raises(ValueError):
        w.stale_wall_s = -1.0
    assert earliest_ns(None, 7, 3) == 3 and earliest_ns(None, None) is None


def test_R8_wall_stale_grace_lets_a_sample_due_at_the_same_moment_win():
    """stale_wall_s equal to the sample period (1x, h 10 s): the next sample, 3 ms late,
    comes before the check (default grace 50 ms, the old poll's period) and moves it;
    a sample 60 ms late is stale."""
    w = WallStaleWatch(10.0)
    w.on_sample(0)
    assert w.due_ns() == 10_000 * MS + 50 * MS
    assert not w.check(10_000 * MS + 3 * MS)       # the sample is not there yet: not due
    w.on_sample(10_000 * MS + 3 * MS)              # ... and here it is
    assert w.due_ns() == 20_053 * MS
    assert w.check(20_053 * MS) and w.due_ns() == 30_103 * MS   # none came: stale
    with pytest.raises(ValueError):
        WallStaleWatch(1.0, grace_s=-0.1)


def test_R8_wall_stale_at_a_slow_pace_waits_as_many_periods_as_the_sim_time_check():
    """stale_wall_s 10 s, 3 periods: samples 10 s apart (1x, h 10 s) make the limit 30 s;
    one long gap among them does not stretch it (the shortest of the last 3 intervals);
    samples 0.5 s apart (20x) leave it at stale_wall_s."""
    w = WallStaleWatch(10.0, grace_s=0.0, periods=3.0, sample_period_ns=H)
    for k in range(4):
        w.on_sample(k * 10_000 * MS, k * H)
    assert w.limit_ns == 30_000 * MS and w.due_ns() == 60_000 * MS
    w.on_sample(100_000 * MS, 4 * H)                   # 70 s after the last one
    assert w.limit_ns == 30_000 * MS
    w.on_sample(100_500 * MS, 5 * H)
    w.on_sample(101_000 * MS, 7 * H)                   # two periods in 0.5 s: 0.25 s each
    assert w.limit_ns == 10_000 * MS
    fast = WallStaleWatch(10.0, periods=3.0, sample_period_ns=H)
    for k in range(5):
        fast.on_sample(k * 500 * MS, k * H)
    assert fast.limit_ns == 10_000 * MS
    fast.on_sample(2_500 * MS, 4 * H)                   # a repeated stamp sets no pace
    assert fast.limit_ns == 10_000 * MS


def test_R8_wall_clock_stale_without_a_faked_tick():
    loop, cmd, twin = pair()
    last = run_samples(loop, cmd, twin, [60.0, 61.0])
    notice = loop.on_data_stale('no temperature sample for 10 s of wall time')
    assert notice.mode == 'safe_hold' and notice.power_w == last.power_w
    assert notice.stamp_ns == H          # filed at the last stamp: sim time stood still
    assert loop.supervisor.last_valid_stamp_ns == H
    assert 'wall time' in loop.mode_changes[-1]['reason']


def test_R17_alarms_follow_the_setpoint():
    """A setpoint of 60 C at steady state logs no low alarm (the limits move with the
    setpoint); the trip stays absolute."""
    ctl, cmd = build('ladrc', 'robust', PlantConfig())
    loop = SupervisedLoop(ctl, SupervisionConfig(), setpoint_c=60.0)
    for k in range(5):
        (a,) = loop.on_sample(k * H, 60.0)
        loop.on_applied(a.stamp_ns, cmd.command(a.power_w).expected_power_w)
    assert not a.verdict.alarms.low and (a.low_alarm_limit_c, a.high_alarm_limit_c) == (40.0, 75.0)
    assert not [e for e in loop.take_events() if 'alarm' in e.kind]
    loop.setpoint_c = 80.0                  # the limits move with it: 60 C is now low
    (a,) = loop.on_sample(5 * H, 59.0)
    assert a.verdict.alarms.low and a.low_alarm_limit_c == 60.0
    (ev,) = [e for e in loop.take_events() if e.kind == 'low_alarm']
    assert '59' in ev.message and '60' in ev.message and ev.value == 59.0
    # absolute limits where the relative ones are 0 (the old parameters keep working)
    sup = SupervisionConfig(low_alarm_below_setpoint_k=0.0, high_alarm_above_setpoint_k=0.0)
    assert sup.alarm_limits_c(60.0) == (60.0, 95.0)


def test_simulate_supervised_equals_bare_loop_without_faults():
    """Nothing to supervise on the paper scenario: the supervised in-process loop
    gives the bare loop's numbers bit for bit (so the graph equality holds for both)."""
    pc = PlantConfig(disturbance='input')
    bare = simulate(pc, *build('ladrc', 'robust', pc), 80.0, 2000.0)
    sup = simulate(pc, *build('ladrc', 'robust', pc), 80.0, 2000.0, supervision='node')
    assert np.array_equal(bare.true_c, sup.true_c)
    assert np.array_equal(bare.frequency_hz, sup.frequency_hz)
    assert [c['mode'] for c in sup.mode_changes] == ['run'] and sup.trips == 0


def test_simulate_faults_hand_checked_mode_sequence():
    pc = PlantConfig()
    tr = simulate(pc, *build('ladrc', 'robust', pc), 80.0, 2000.0,
                  faults=['sensor_nan@600:100', 'link_cut@1000:100',
                          'over_temperature@1600:20'])
    got = [(c['t_s'], c['mode']) for c in tr.mode_changes]
    # nan at 600 s: hold at once; back at 700. Cut at 1000: last valid 990, stale once
    # the gap exceeds 30 s, i.e. at the tick at 1030; back at 1100. Over-temperature
    # reading at 1600: trip, latched to the end.
    assert got == [(0.0, 'run'), (600.0, 'safe_hold'), (700.0, 'run'), (1030.0, 'safe_hold'),
                   (1100.0, 'run'), (1600.0, 'tripped')]
    assert tr.trips == 1
    k = np.arange(len(tr))
    assert not tr.delivered[(k >= 100) & (k < 110)].any() and tr.delivered[k < 100].all()
    # cut before stale (1000..1020 s): no command, the converter holds 0 Hz
    assert np.all(tr.frequency_hz[100:103] == 0.0)
    # stale: hold the last good power
    assert tr.power_request_w[103] == tr.power_request_w[99]
    assert np.all(tr.frequency_hz[160:] == 0.0)      # tripped: heater off
    assert tr.true_c.max() < 110.0


def test_fault_parsing_and_injection():
    assert parse_fault('link_cut@100:50') == Fault('link_cut', 100.0, 50.0)
    assert parse_fault('sensor_nan@5').duration_s == math.inf
    for bad in ('nope@1', 'link_cut', 'link_cut@x', 'link_cut@-1', 'link_cut@1:0'):
        with pytest.raises(ValueError):
            parse_fault(bad)
    inj = FaultInjector(['sensor_stuck@20:20', 'over_temperature@50:10'], over_temperature_c=115)
    seen = [inj.sensor(t, float(t)) for t in range(0, 70, 10)]
    assert seen == [(True, 0.0), (True, 10.0), (True, 10.0), (True, 10.0), (True, 40.0),
                    (True, 115.0), (True, 60.0)]


@pytest.mark.parametrize('history', [True, False])
def test_R4_restart_expects_a_heater_gap_still_inside_the_dead_time(history):
    """A link cut (as between two network namespaces, tests/test_distributed.py): the
    converter holds 0 Hz for 5 samples while neither the samples nor its reports cross
    the link; the link comes back, the reports of the gap arrive late (reliable
    re-sends), say the converter's watchdog acted, and the controller restarts while
    the gap is still inside the paper plant's dead time (d = 6 plus the hold).
    Restarted from the newest power as if it had been applied for ever, the controller
    takes the dip for a disturbance and overheats to a trip; restarted at once with the
    history (the ESO told of the gap), it still half-answers the dip, about +2.5 K (its
    integrator model is not the plant's fast first-order lag). So the loop
    bridges the gap: the power before it (steady, the pipe at the setpoint) is held
    until the dip has shown and the pipe is back in the 2 % band, then the restart:
    no overshoot (the timing by hand: the last 0 W interval is t_26, in the
    measurement from t_26+7 = t_33 on; the sample at t_37 is back within 1.6 K of
    the setpoint, the restart then)."""
    from skintrace_plant.simulator import PlantSimulator
    pc = PlantConfig(disturbance='input')
    ctl, cmd = build('ladrc', 'robust', pc)
    loop = SupervisedLoop(ctl, SupervisionConfig(), setpoint_c=R, applied_power_timeout_s=0.0,
                          history_samples=32 if history else 1)
    sim = PlantSimulator(pc)
    ctl.reset(sim.measurement(), 0.0)
    temps, late, f_sent = [], [], 0.0
    for k in range(100):
        stamp = k * H
        if 20 < k < 27:     # cut after the answer to t_20: nothing crosses the link
            if k == 21:     # /clock does not cross either: the wall-clock watchdog
                loop.on_data_stale('no temperature sample for 1 s of wall time')
            # the converter: the last command once more, then its watchdog's 0 Hz
            rec = sim.step(f_sent if k == 21 else 0.0)
            late.append((stamp, rec.power_w))
        else:
            if k == 28:     # the gap's reports arrive; its watchdog acted
                for st, p in late:
                    loop.on_applied(st, p, source='converter')
                loop.request_restart("the converter's own watchdog acted")
            (ans,) = loop.on_sample(stamp, sim.measurement())
            f_sent = cmd.command(ans.power_w).frequency_hz
            rec = sim.step(f_sent)
            loop.on_applied(stamp, rec.power_w, source='converter')
        temps.append(rec.true_temperature_c)
    events = loop.take_events()
    restarts = [e.stamp_ns // H for e in events if e.kind == 'restart']
    bridges = [e.stamp_ns // H for e in events if e.kind == 'bridge']
    peak = max(temps[21:])
    if history:
        # bridged from the first restart request (t_27); the request at t_28 finds
        # the same gap in the history and bridges on
        assert bridges and bridges[0] == 27 and restarts == [37], (bridges, restarts)
        assert peak <= R + 0.05 and loop.trips == 0, peak
        assert abs(temps[-1] - R) <= 0.02 * R
        assert all(abs(temps[k] - R) <= 0.02 * R for k in range(38, 100)), temps[38:]
    else:
        assert restarts == [27, 28] and not bridges
        assert peak > R + 10.0 and loop.trips == 1, peak   # the failure the history removes


def test_R5_heater_gap_by_hand():
    """heater_gap on hand-made histories (d = 2: the newest 3 intervals are unseen)."""
    from skintrace_control.heater_gap import heater_gap
    steady = [10.0] * 6
    # a gap in the unseen intervals t_(k-3), t_(k-2): the newest low one is window
    # index 1, shown in the measurement at t_(k+1): 2 samples from the restart's on
    assert heater_gap(steady + [0.0, 0.0, 10.0], 2) == (2, 10.0)
    assert heater_gap(steady + [10.0, 10.0, 0.0], 2) == (3, 10.0)
    assert heater_gap(steady + [10.0, 4.9, 10.0], 2) == (2, 10.0)   # below half of 10 W
    assert heater_gap(steady + [10.0, 5.0, 10.0], 2) is None        # not below half
    assert heater_gap(steady + [10.0] * 3, 2) is None               # no gap
    # a gap already seen (older than the unseen intervals) is not bridged
    assert heater_gap([10.0, 10.0, 10.0, 0.0, 10.0, 10.0, 10.0, 10.0, 10.0], 2) is None
    # heating up (range 4 W > 0.2 x 10 W), the converter idle before, too short, no d
    assert heater_gap([2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 0.0, 0.0, 12.0], 2) is None
    assert heater_gap([0.0] * 6 + [5.0, 0.0, 5.0], 2) is None
    assert heater_gap([10.0, 10.0, 0.0, 0.0, 10.0], 2) is None
    assert heater_gap(steady + [0.0], 0) is None


@pytest.mark.parametrize('republished', [True, False])
def test_R13_a_converter_that_restarted_behind_the_loop_is_followed(republished):
    """A plant restarted behind the loop (a killed lockstep plant resumed two samples
    back; a plant respawned at step 0): its samples are older than the
    last one answered. One such sample is ignored (a late duplicate); three in a
    row (the same one published again while its plant waits, or new ones) say its
    clock went back: the loop restarts on the new time, from the newest power."""
    from skintrace_control.supervised_loop import TIME_BACK_SAMPLES
    loop, cmd, twin = pair()
    last = run_samples(loop, cmd, twin, [79.0 + 0.1 * k for k in range(12)])
    p_last = loop.applied_power_w
    assert last.stamp_ns == 11 * H
    back = [9 * H] * TIME_BACK_SAMPLES if republished else [
        (7 + i) * H for i in range(TIME_BACK_SAMPLES)]
    for s in back[:-1]:
        assert loop.on_sample(s, 80.0) == []                 # ignored, for now
    (ans,) = loop.on_sample(back[-1], 80.0)
    assert ans.stamp_ns == back[-1] and ans.mode == 'run'
    assert ans.restart_power_w == p_last                     # from the newest power
    msgs = [e.message for e in loop.take_events() if e.kind == 'restart']
    assert any('went back in time from t = 110 s' in m for m in msgs), msgs
    # the loop goes on in the new time: the next sample is answered
    loop.on_applied(ans.stamp_ns, cmd.command(ans.power_w).expected_power_w)
    (nxt,) = loop.on_sample(back[-1] + H, 80.0)
    assert nxt.stamp_ns == back[-1] + H and nxt.mode == 'run'
    # a single old sample later is still ignored (a late duplicate)
    assert loop.on_sample(back[-1] - 5 * H, 80.0) == []


@pytest.mark.parametrize('converter_since', [None, 33])
def test_R5_a_first_start_beside_a_converter_that_held_0_hz_bridges_the_gap(converter_since):
    """A controller killed at steady state and started again (a new process: a new
    loop): the converter's watchdog held 0 Hz for the samples without a controller.
    Its first start (initialise, from the converter's history) finds that gap inside
    the dead time and bridges it like a restart: no overshoot after the dip (without
    the bridge at the first start the dip's answer overshoots by about 3 K).
    ``converter_since``: the converter itself restarted at that sample (0 W over its
    first interval) and the new controller receives only its reports since then."""
    from skintrace_plant.simulator import PlantSimulator
    pc = PlantConfig(disturbance='input')
    ctl, cmd = build('ladrc', 'robust', pc)
    loop = SupervisedLoop(ctl, SupervisionConfig(), setpoint_c=R, applied_power_timeout_s=0.0)
    sim = PlantSimulator(pc)
    ctl.reset(sim.measurement(), 0.0)
    temps, reports = [], []
    for k in range(40):          # settle at the setpoint
        (ans,) = loop.on_sample(k * H, sim.measurement())
        rec = sim.step(0.0 if k == converter_since else cmd.command(ans.power_w).frequency_hz)
        loop.on_applied(k * H, rec.power_w, source='converter')
        reports.append((k * H, rec.power_w))
        temps.append(rec.true_temperature_c)
    if converter_since is not None:
        reports = [r for r in reports if r[0] >= converter_since * H]
    for k in range(40, 43):      # the controller is dead: 0 Hz from the converter's watchdog
        rec = sim.step(0.0)
        reports.append((k * H, rec.power_w))
        temps.append(rec.true_temperature_c)
    ctl2, cmd2 = build('ladrc', 'robust', pc)
    new = SupervisedLoop(ctl2, SupervisionConfig(), setpoint_c=R, applied_power_timeout_s=0.0)
    for st, p in reports:        # the converter's history, received at the new start
        new.note_applied(st, p)
    new.initialise(43 * H, sim.measurement(), reports[-1][1])
    assert [e.kind for e in new.take_events()] == ['bridge']
    for k in range(43, 100):
        (ans,) = new.on_sample(k * H, sim.measurement())
        rec = sim.step(cmd2.command(ans.power_w).frequency_hz)
        new.on_applied(k * H, rec.power_w, source='converter')
        temps.append(rec.true_temperature_c)
    assert max(temps[40:]) <= R + 0.05, max(temps[40:])
    assert abs(temps[-1] - R) <= 0.02 * R
    assert 'restart' in [e.kind for e in new.take_events()]


def run_with_gaps(gaps, n=900, velocity_m_s=0.5, restarts=(), temps=None):
    """The paper plant in-process under the loop, the converter reporting what it applied:
    0 Hz over the intervals in ``gaps`` (the commander's watchdog before a late answer)
    whatever the loop asked; before the samples in ``restarts`` the node asks for a restart
    (the converter's report said its watchdog acted). Returns (peak true temperature from
    sample 300 on [degC], events); ``temps``, a list, gets every true temperature."""
    from skintrace_plant.simulator import PlantSimulator
    from skintrace_control.supervision import Supervisor
    pc = PlantConfig(flow_velocity_m_s=velocity_m_s)
    ctl, com = build('ladrc', 'robust', pc)     # designed for 0.5 m/s, whatever the flow
    sim = PlantSimulator(pc)
    loop = SupervisedLoop(ctl, Supervisor(SupervisionConfig()), setpoint_c=R,
                          applied_power_timeout_s=0.0, sample_period_s=10.0)
    ctl.reset(sim.measurement(), 0.0)
    com.reset(0.0)
    peak, events = -math.inf, []
    for k in range(n):
        if k in restarts:
            loop.request_restart("the converter's own watchdog acted")
        (ans,) = loop.on_sample(k * H, sim.measurement())
        c = com.command(ans.power_w)
        f, p = (0.0, 0.0) if k in gaps else (c.frequency_hz, c.expected_power_w)
        loop.on_applied(k * H, p, source='converter')
        sim.step(f)
        events += loop.take_events()
        if temps is not None:
            temps.append(sim.true_temperature_c())
        if k >= 300:
            peak = max(peak, sim.true_temperature_c())
    return peak, events


def test_R6_a_heater_gap_in_mid_run_is_bridged_not_answered():
    """One interval at 0 Hz that the loop did not ask for (the commander's watchdog fired
    before a late answer, in real time under load), reported by the converter: the
    paper plant dips (60 K: its time constant is short against its 6-sample dead time)
    whatever the controller does; answered by the LADRC (told the metered 0 W) the
    dip was followed by 82.23 C (measured before the bridge); bridged, the loop holds
    the power before the gap until the dip has shown and the pipe is back in band."""
    peak, events = run_with_gaps({400})
    assert peak <= R + 0.05, peak
    bridges = [e for e in events if e.kind == 'bridge']
    assert len(bridges) == 1 and 'the converter applied 0 W over t = 4000 s' in bridges[0].message


@pytest.mark.parametrize('missed, late_report', [({401}, False), ({400, 401}, False),
                                                 ({401}, True)])
def test_R6_a_heater_gap_over_an_interval_the_loop_did_not_answer_is_bridged(missed,
                                                                            late_report):
    """Real time under load: the loop's process misses the samples in ``missed`` (no
    answer), the converter goes on with the last command, and the commander's watchdog
    sends 0 Hz, applied over interval 401, which the loop never answered; the converter
    reports it (``late_report``: only after the loop has answered sample 402). Judged only
    against the answer to the same sample, that report was no gap: the LADRC answered the
    dip (18.46 C) and the pipe went to 112.4 C, an over-temperature trip (the live 20x
    circuit of test_commission_live: 18.5 C, then 93.4 C). Bridged like any other
    mid-run gap: no overshoot."""
    from skintrace_plant.simulator import PlantSimulator
    from skintrace_control.supervision import Supervisor
    pc = PlantConfig()
    ctl, com = build('ladrc', 'robust', pc)
    sim = PlantSimulator(pc)
    loop = SupervisedLoop(ctl, Supervisor(SupervisionConfig()), setpoint_c=R,
                          applied_power_timeout_s=0.0, sample_period_s=10.0)
    ctl.reset(sim.measurement(), 0.0)
    com.reset(0.0)
    f, p = 0.0, 0.0
    held, events, temps = None, [], []
    for k in range(520):
        if k not in missed:
            (ans,) = loop.on_sample(k * H, sim.measurement())
            c = com.command(ans.power_w)
            f, p = c.frequency_hz, c.expected_power_w
            if held is not None:
                loop.on_applied(*held, source='converter')
                held = None
        fk, pk = (0.0, 0.0) if k == 401 else (f, p)
        if late_report and k == 401:
            held = (k * H, pk)
        else:
            loop.on_applied(k * H, pk, source='converter')
        sim.step(fk)
        events += loop.take_events()
        temps.append(sim.true_temperature_c())
    assert min(temps[300:]) < 20.0                      # the gap's dip, whatever is done
    assert max(temps[300:]) <= R + 0.05, max(temps[300:])
    bridges = [e for e in events if e.kind == 'bridge']
    assert len(bridges) == 1 and 'the converter applied 0 W over t = 4010 s' in \
        bridges[0].message, [e.message for e in bridges]


@pytest.mark.parametrize('share, velocity', [(0.1, 0.5), (0.03, 0.3)])
def test_R6_random_heater_gaps_never_take_the_pipe_above_the_setpoint(share, velocity):
    """Gaps at random (a share of the intervals, seeded), two of them often a few
    samples apart, also at a flow the controller was not designed for. Without the
    mid-run bridge these cases reach about 82 C (10 %, 0.5 m/s) and 90 C (3 %,
    0.3 m/s: the LADRC answering each dip); an earlier gap in the history does not
    stop a later one from being bridged (heater_gap)."""
    rng = np.random.default_rng(7)
    gaps = {k for k in range(300, 900) if rng.random() < share}
    peak, events = run_with_gaps(gaps, velocity_m_s=velocity)
    assert len(gaps) >= 10
    assert peak <= R + 0.1, (peak, len(gaps))
    assert sum(e.kind == 'bridge' for e in events) >= len(gaps) // 2


def test_R6_a_restart_asked_while_bridging_extends_the_bridge():
    """Six intervals at 0 Hz, each reported by the converter with its watchdog flag,
    every report a sample late, so the last restart request comes when the gap's dip is
    showing. Restarting the LADRC there, out of the band, it would answer the dip, the
    pipe would fall back to about 73.5 C, and a converter restart 13 samples later would
    find the pipe out of the band too (no bridge: an overshoot to about 82 C). So a
    restart asked for while bridging extends the bridge: the pipe is back in the band
    when the controller restarts, and the second gap is bridged too."""
    gap1, gap2 = set(range(400, 406)), set(range(418, 422))
    temps = []
    peak, events = run_with_gaps(gap1 | gap2, n=520, restarts={k + 2 for k in gap1 | gap2},
                                 temps=temps)
    restarts = [e for e in events if e.kind == 'restart']
    assert len(restarts) == 2 and all('after bridging a heater gap' in e.message
                                      for e in restarts), [e.message for e in restarts]
    band = 0.02 * R
    # temps[k]: after step k. From the return to the band after the first dip (gap
    # interval 405 shows after step 411, then 4 steps of reheating) until the second gap
    # shows (after step 418 + 6): in the band (without the extended bridge: down to about 73.5 C)
    assert min(temps[416:424]) >= R - band, min(temps[416:424])
    assert peak <= R + 0.05, peak


def test_R5_a_first_start_in_the_dip_of_an_earlier_gap_bridges_its_own_gap():
    """Two intervals at 0 Hz (late answers), then the controller killed for four
    samples; the new one starts while the first gap's dip is still showing (78.0 C,
    below the 2 % band). A first start that did not bridge the gap of its own absence
    there would let the LADRC answer that dip and overshoot (about 83 C). The pipe is
    out of the band there only because of a gap that has shown, so the first start
    bridges (<= 80.05 C with the bridge)."""
    from skintrace_plant.simulator import PlantSimulator
    pc = PlantConfig(disturbance='input')
    ctl, cmd = build('ladrc', 'robust', pc)
    loop = SupervisedLoop(ctl, SupervisionConfig(), setpoint_c=R, applied_power_timeout_s=0.0)
    sim = PlantSimulator(pc)
    ctl.reset(sim.measurement(), 0.0)
    g = 300
    temps, reports = [], []
    for k in range(g + 7):       # settled; intervals g, g + 1 at 0 Hz (the commander's watchdog)
        (ans,) = loop.on_sample(k * H, sim.measurement())
        rec = sim.step(0.0 if k in (g, g + 1) else cmd.command(ans.power_w).frequency_hz)
        loop.on_applied(k * H, rec.power_w, source='converter')
        reports.append((k * H, rec.power_w))
        temps.append(rec.true_temperature_c)
    for k in range(g + 7, g + 11):     # the controller is dead: the converter's 0 Hz
        rec = sim.step(0.0)
        reports.append((k * H, rec.power_w))
        temps.append(rec.true_temperature_c)
    ctl2, cmd2 = build('ladrc', 'robust', pc)
    new = SupervisedLoop(ctl2, SupervisionConfig(), setpoint_c=R, applied_power_timeout_s=0.0)
    for st, p in reports:
        new.note_applied(st, p)
    y0 = sim.measurement()
    assert y0 < R - 0.02 * R      # out of the band: the first gap's dip
    new.initialise((g + 11) * H, y0, reports[-1][1])
    assert [e.kind for e in new.take_events()] == ['bridge']
    for k in range(g + 11, g + 80):
        (ans,) = new.on_sample(k * H, sim.measurement())
        rec = sim.step(cmd2.command(ans.power_w).frequency_hz)
        new.on_applied(k * H, rec.power_w, source='converter')
        temps.append(rec.true_temperature_c)
    assert max(temps[g:]) <= R + 0.05, max(temps[g:])
    assert abs(temps[-1] - R) <= 0.02 * R


def test_R5_no_bridge_out_of_the_band_without_a_gap_that_has_shown():
    """Below the band with steady heating and no earlier gap (a load change, a cold
    pipe): a restart gap is not bridged there; the controller answers. With a gap that
    has shown over the last d + 1 samples (d = 6: the sample shows the interval 7 back)
    the same pipe is in that gap's dip: bridged; above the band never."""
    from skintrace_control.supervised_loop import SupervisedLoop as L

    def plan(hist, y):
        ctl, _ = build('ladrc', 'robust', PlantConfig())
        loop = L(ctl, SupervisionConfig(), setpoint_c=R, applied_power_timeout_s=0.0,
                 sample_period_s=10.0)
        for i, p in enumerate(hist):            # the intervals before the sample at 30 h
            loop.note_applied((30 - len(hist) + i) * H, p)
        return loop.plan_restart(30 * H, y, first_start_w=hist[-1])

    hist = [1000.0] * 20 + [0.0, 0.0]
    p = plan(hist, 70.0)
    assert p.earlier_w + [p.power_w] == hist and p.bridge is None
    hist2 = [1000.0] * 10 + [0.0] + [1000.0] * 9 + [0.0, 0.0]
    b = plan(hist2, 70.0).bridge
    assert b is not None and b.power_w == 1000.0 and b.end_ns == 37 * H   # 29 h shows at 36 h
    assert plan(hist2, 85.0).bridge is None
    # the earlier gap just inside the last d + 1 samples' view, and just outside it
    assert plan([1000.0] * 13 + [0.0] + [1000.0] * 6 + [0.0, 0.0], 70.0).bridge is not None
    assert plan([1000.0] * 6 + [0.0] + [1000.0] * 13 + [0.0, 0.0], 70.0).bridge is None


def test_R5_heater_gap_two_gaps_apart():
    """heater_gap: an earlier gap among the intervals before the unseen ones (already
    shown) does not count against steady heating, if min_before steady ones remain."""
    from skintrace_control.heater_gap import heater_gap
    assert heater_gap([10.0] * 4 + [0.0] + [10.0] * 2 + [10.0, 0.0, 10.0], 2) == (2, 10.0)
    # too few steady intervals left beside it, shown or unseen before the gap: not bridged
    assert heater_gap([10.0, 0.0, 0.0, 10.0, 0.0, 0.0, 10.0], 2) is None


def test_R5_a_history_that_begins_shortly_before_counts_the_unseen_heating_before_the_gap():
    """heater_gap on the history a controller restarted beside a converter that itself
    restarted a few samples earlier receives (d = 6: the newest 7 intervals unseen): the
    converter's first report was its own gap, so only 2 heated intervals have shown; the
    4 unseen ones before the new gap are the same steady heating and count with them."""
    from skintrace_control.heater_gap import heater_gap
    p = 17836.0
    hist = [0.0, p, p] + [p] * 4 + [0.0, 0.0, 0.0]
    assert heater_gap(hist, 6) == (7, p)
    # the shown heating alone decides when there is enough of it: unchanged
    assert heater_gap([p] * 3 + [1.1 * p] * 4 + [0.0] * 3, 6) == (7, p)
    # unseen heating before the gap that is not steady with the shown one: not bridged
    assert heater_gap([0.0, p, p] + [0.5 * p] * 4 + [0.0, 0.0, 0.0], 6) is None
    # without the converter's first gap (3 shown) the same history was bridged before
    assert heater_gap([p, p, p] + [p] * 4 + [0.0, 0.0, 0.0], 6) == (7, p)
    # shorter than the dead time: the converter restarted 5 intervals before the sample
    # (its first 0 W, 3 heated, then the new gap over the interval just before); the
    # newest gap interval shows 7 samples on, as in a full history
    assert heater_gap([0.0, p, p, p, 0.0], 6) == (7, p)
    assert heater_gap([0.0, p, p, 0.0], 6) is None         # 2 heated: too few


def test_R4_a_first_start_before_the_converters_history_has_all_arrived_assumes_0_w():
    """A controller restarted while the converter's watchdog has held 0 Hz for 10
    samples (the pipe back at ambient) takes its first sample when the converter's
    transient-local history has arrived only up to 110 s before it. Handed the newest
    report (17.8 kW) as the power over the interval just before, the observer would
    expect that heat to show 7 samples later, boost when it did not, and the pipe would
    overshoot (to over 100 C). So the interval without a report is taken as 0 W (as
    every other one without a report), said in an event."""
    from skintrace_plant.simulator import PlantSimulator
    from skintrace_control.supervision import Supervisor
    pc = PlantConfig(disturbance='input')
    ctl, com = build('ladrc', 'robust', pc)
    sim = PlantSimulator(pc)                     # at ambient: the pipe has cooled down
    loop = SupervisedLoop(ctl, Supervisor(SupervisionConfig()), setpoint_c=R,
                          applied_power_timeout_s=0.0)
    k0, p_before = 498, 17834.0
    for k in range(k0 - 32, k0 - 10):            # the history up to 110 s before
        loop.note_applied(k * H, p_before, 'converter')
    loop.initialise(k0 * H, sim.measurement(), p_before)   # what the node hands it
    ev = [e for e in loop.take_events() if e.kind == 'restart']
    com.reset(0.0)
    peak = -math.inf
    for k in range(k0, k0 + 60):
        (ans,) = loop.on_sample(k * H, sim.measurement())
        c = com.command(ans.power_w)
        loop.on_applied(k * H, c.expected_power_w, source='converter')
        sim.step(c.frequency_hz)
        peak = max(peak, sim.true_temperature_c())
    assert peak <= R + 0.1, peak
    assert abs(sim.true_temperature_c() - R) <= 0.02 * R
    assert ev and 'no report yet for the interval at t = 4970 s' in ev[0].message, ev


def test_the_loop_tells_the_flatline_check_the_controllers_dead_time():
    """The controller's delay_samples (the paper tuning's Smith predictor: d = 6) is
    the dead time the flatline check waits for; a larger one already set stays."""
    ctl, _ = build('ladrc', 'robust', PlantConfig())
    assert ctl.config.delay_samples == 6
    loop = SupervisedLoop(ctl, SupervisionConfig(), setpoint_c=R)
    assert loop.supervisor.plant_delay_samples == 6
    from skintrace_control.supervision import Supervisor
    sup = Supervisor(SupervisionConfig())
    sup.plant_delay_samples = 9
    assert SupervisedLoop(ctl, sup, setpoint_c=R).supervisor.plant_delay_samples == 9


def test_unsupervised_counts_what_the_supervisor_counts_as_a_number():
    from skintrace_control.supervised_loop import Unsupervised
    from skintrace_control.supervision import SupervisionConfig, Supervisor
    bare = Unsupervised()
    wide = Supervisor(SupervisionConfig(valid_min_c=-1e300, valid_max_c=1e300, low_alarm_c=-1e299,
                                        high_alarm_c=1e299, trip_c=1e300))
    for x in (80.0, -5, float('nan'), float('inf'), 10 ** 400, '80.0', True, None, object()):
        assert bare.is_plausible(x) == wide.is_plausible(x), x
    assert bare.is_plausible(80.0) and not bare.is_plausible('80.0')


def test_R6_a_converter_held_at_0_w_for_many_samples_extends_the_bridge_with_one_log_line():
    """The limiter's enable (or the converter's watchdog) holding the converter at 0 W
    for many samples reports a gap at each: each extends the bridge until that gap has
    shown, and the run of extensions at consecutive samples is logged once; an extension
    after a pause is logged again."""
    from skintrace_control.heater_gap import GapBridge
    p, d = 1000.0, 6
    logged = []
    bridge = GapBridge(H, lambda: d, lambda msg, stamp, w: logged.append((stamp, msg)))
    hist = [p] * 20
    assert bridge.begin(bridge.plan(20 * H, R, R, hist, 0.0, 'a gap'), 20 * H)
    for k in range(21, 40):      # 0 W reported for every interval 20-38
        bridge.note_report((k - 1) * H, 0.0, p)
        bridge.take_gap(k * H, R, R, hist)
    assert bridge.active.end_ns == (38 + d + 1) * H
    assert [s for s, _ in logged] == [20 * H, 22 * H]   # the begin, the first extension
    bridge.note_report(44 * H, 0.0, p)                  # after a pause: logged again
    bridge.take_gap(45 * H, R, R, hist)
    assert [s for s, _ in logged][-1] == 45 * H and bridge.active.end_ns == (44 + d + 1) * H
