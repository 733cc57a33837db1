"""converter_link.ConverterLink: the start/restart gate (matched both ways) and
the measured applied power (pure, no rclpy)."""

import math

import pytest

from skintrace_control.converter_link import ConverterLink, FirstStartGate

H = 10_000_000_000


def test_R1_waits_until_matched_both_ways_and_first_report():
    link = ConverterLink('auto')
    assert not link.ready and 'commander' in link.why_waiting()
    assert link.set_matched(1, 0, 1, converter_on_graph=1) is None   # converter known, not matched
    assert not link.ready and "converter's heating/applied publisher" in link.why_waiting()
    link.set_matched(1, 1, 1, converter_on_graph=1)
    assert not link.ready and 'first' in link.why_waiting()    # matched, no report yet
    link.on_report(0, 0.0, 0.0, 0.0)                              # the idle state
    assert link.set_matched(1, 1, 1, 1) == 'ready'
    assert link.ready and link.why_waiting() == ''
    assert link.set_matched(0, 1, 1, 1) == 'lost' and link.lost_count == 1
    assert link.set_matched(1, 1, 1, 1) == 'ready'


def test_a_report_that_makes_the_link_ready_leaves_its_edge_pending():
    """The node takes edges from matched events; the converter's first report can make
    the link ready between two of them: edge_pending says so until the edge is taken
    (without it a later loss would be no 'lost' edge)."""
    link = ConverterLink('auto')
    assert link.set_matched(1, 1, 1, 1) is None and not link.edge_pending   # no report yet
    link.on_report(0, 0.0, 0.0, 0.0)
    assert link.ready and link.edge_pending
    assert link.set_matched(1, 1, 1, 1) == 'ready' and not link.edge_pending
    assert link.set_matched(0, 1, 1, 1) == 'lost' and link.lost_count == 1


def test_R14_auto_without_converter_falls_back_to_echo():
    link = ConverterLink('auto')
    link.set_matched(1, 0, 0)
    assert not link.ready
    link.set_matched(1, 0, 1)
    assert link.ready and not link.using_converter
    link.on_echo(5 * H, 1234.0)
    assert link.applied_w(5 * H) == 1234.0 and link.restart_power_w() == 1234.0


def test_R14_converter_source_waits_for_the_converter_even_with_echo():
    link = ConverterLink('converter')
    link.set_matched(1, 0, 1)
    assert not link.ready and link.using_converter


def test_R14_commander_source_ignores_reports():
    link = ConverterLink('commander')
    link.set_matched(1, 1, 0, 1)
    assert not link.ready                     # a heating/power subscriber is not enough
    link.set_matched(1, 1, 1, 1)
    link.on_report(3 * H, 999.0, 100.0, 10.0)
    link.on_echo(3 * H, 500.0)
    assert link.ready and not link.using_converter and link.applied_w(3 * H) == 500.0


def test_R14_applied_is_the_report_of_that_interval_not_the_echo():
    link = ConverterLink('auto')
    link.set_matched(1, 1, 1, 1)
    link.on_echo(7 * H, 26800.0)          # what the commander asked for
    assert link.applied_w(7 * H) is None  # not reported by the converter yet
    link.on_report(7 * H, 0.0, 0.0, 10.0, watchdog=True)   # its watchdog held 0 Hz
    assert link.applied_w(7 * H) == 0.0
    assert link.restart_power_w() == 0.0


def test_R3_restart_power_is_the_newest_report():
    link = ConverterLink('auto')
    link.set_matched(1, 1, 1, 1)
    assert link.restart_power_w() == 0.0 and math.isnan(link.converter_power_w)
    link.on_report(0, 0.0, 0.0, 0.0)            # idle at t0
    link.on_report(0, 15000.0, 150.0, 10.0)     # interval 0 beats the idle state
    link.on_report(2 * H, 17000.0, 160.0, 10.0)
    link.on_report(1 * H, 16000.0, 155.0, 10.0)  # late: not newer
    assert link.restart_power_w() == 17000.0 == link.converter_power_w
    assert link.report(1 * H).power_w == 16000.0


@pytest.mark.parametrize('bad', [float('nan'), float('inf'), -1.0, 'x', None])
def test_bad_reports_are_rejected(bad):
    link = ConverterLink('auto')
    assert link.on_report(0, bad) is None
    assert link.on_report(-5, 1.0) is None
    assert link.newest is None
    assert link.on_echo(0, bad) is False


def test_history_is_bounded():
    link = ConverterLink('auto', history=4)
    for k in range(10):
        link.on_report(k * H, float(k), 1.0, 10.0)
    assert link.report(0) is None and link.report(9 * H).power_w == 9.0


def test_R2_history_behind_the_first_sample():
    """A restarted controller's first sample can come before the converter's history
    has all arrived: the link says so until the report of the interval just before."""
    h = 10 * 10 ** 9
    link = ConverterLink('converter')
    link.set_matched(1, 1, 1, 1)
    assert not link.history_behind(740 * 10 ** 9, h)        # no report yet: a cold start
    link.on_report(0, 0.0, 0.0, 0.0)                          # the idle state only
    assert not link.history_behind(0, h)                      # as recent: a cold start
    assert not link.history_behind(10 * 10 ** 9, h)
    # from long before the sample: the head of a history still arriving (the history
    # comes oldest first; started on the idle state alone, the controller took 0 W)
    assert link.history_behind(740 * 10 ** 9, h)
    for k in range(26):                                       # intervals 0 .. 250 s
        link.on_report(k * h, 17000.0, 160.0, 10.0)
    assert link.newest_interval_ns == 250 * 10 ** 9
    assert link.history_behind(740 * 10 ** 9, h)
    assert not link.history_behind(260 * 10 ** 9, h)          # 250 s is the interval before
    for k in range(26, 74):
        link.on_report(k * h, 17000.0, 160.0, 10.0)
    assert not link.history_behind(740 * 10 ** 9, h)          # 730 s is in
    echo = ConverterLink('commander')
    echo.on_report(0, 17000.0, 160.0, 10.0)
    assert not echo.history_behind(740 * 10 ** 9, h)          # reports not used


def test_R2_first_start_gate_holds_until_the_history_or_the_timeout():
    """The first start's wait, by hand: a restarted controller's first sample at 740 s
    with the converter's reports up to 250 s is held (WAIT, then HELD for the next one,
    which replaces it); the report of 730 s releases the held sample and offering it
    again starts; with no report ever, the wait ends LATE after the timeout of wall time
    (0 s of timeout: 1 s)."""
    h = 10 * 10 ** 9
    s_ = 10 ** 9
    link = ConverterLink('converter')
    link.set_matched(1, 1, 1, 1)
    gate = FirstStartGate(h, 2.0)
    assert gate.offer(link, 'cold', 0, 0) == gate.START      # no report: a cold start
    for k in range(26):
        link.on_report(k * h, 17000.0, 160.0, 10.0)
    assert gate.offer(link, 's740', 740 * s_, 5 * s_) == gate.WAIT
    assert gate.released(link) is None and gate.held == 's740'
    assert gate.offer(link, 's750', 750 * s_, 6 * s_) == gate.HELD
    assert gate.held == 's750'
    for k in range(26, 74):
        link.on_report(k * h, 17000.0, 160.0, 10.0)
    assert gate.released(link) is None                        # 740 s shown, not yet 750 s's
    link.on_report(74 * h, 17000.0, 160.0, 10.0)
    assert gate.released(link) == 's750'
    assert gate.offer(link, 's750', 750 * s_, 6.2 * s_) == gate.START
    assert gate.held is None and gate.released(link) is None
    # the converter's history never completes: held for the timeout of wall time, then LATE
    late = FirstStartGate(h, 0.0)
    assert late.limit_ns == 10 ** 9
    assert late.offer(link, 'a', 2000 * s_, 0) == late.WAIT
    assert late.offer(link, 'b', 2010 * s_, 10 ** 9) == late.HELD      # exactly 1 s: held
    assert late.offer(link, 'c', 2020 * s_, 10 ** 9 + 1) == late.LATE
    assert late.held is None
    late.set_timeout_s(3.0)
    assert late.limit_ns == 3 * 10 ** 9
    # the commander's echo in use: nothing to wait for
    echo = ConverterLink('commander')
    echo.on_report(0, 17000.0, 160.0, 10.0)
    assert FirstStartGate(h, 2.0).offer(echo, 'x', 740 * s_, 0) == FirstStartGate.START


def test_unknown_source():
    with pytest.raises(ValueError, match='source'):
        ConverterLink('magic')


# --- the in-process loop: converter feedback through faults ------------------------
# The paper plant (input disturbance D(z)), LADRC 'robust', the commander, and a
# converter that applies 0 Hz while no command reaches it. The controller's applied
# power comes either from the converter's reports through a ConverterLink (the ROS
# node's logic) or from the commander's echo (what the node did before).

SETPOINT = 80.0


def _loop(n, cut=range(0), restart_at=None, feedback=True, by_limiter=False, told=True):
    """Run n samples from a settled loop; returns (temperatures after the first fault
    sample, the request right after a controller restart, the power applied before it).
    ``by_limiter``: the 0 Hz of ``cut`` comes from the limiter's enable, not the watchdog
    (the command was received); ``told`` False: the report does not say so."""
    from skintrace_control.closed_loop import build
    from skintrace_plant.simulator import DISTURBANCE_COEFFS, PlantConfig, PlantSimulator
    pc = PlantConfig(disturbance='input')
    ctl, cmd = build('ladrc', 'robust', pc)
    sim = PlantSimulator(pc)
    m = sim.model
    p_ss = SETPOINT / (m.b1 / (1 + m.a1) * sum(DISTURBANCE_COEFFS))
    sim.resume(0, SETPOINT, p_ss)
    link = ConverterLink('converter' if feedback else 'commander')
    link.set_matched(1, 1, 1, 1)
    link.on_report(0, 0.0, 0.0, 0.0)                 # the converter's idle state
    started = False
    temps, first_after_restart, applied_before = [], None, None
    for k in range(n):
        y = sim.measurement()
        if restart_at is not None and k == restart_at:   # a new controller process
            ctl, _ = build('ladrc', 'robust', pc)
            started = False
            applied_before = link.restart_power_w()
        if not started:
            ctl.reset(y, link.restart_power_w())
            started, first = True, k * H
            link.take_restart()
        elif link.using_converter and link.take_restart(first):
            ctl.reset(y, link.restart_power_w(), setpoint_c=SETPOINT)
        out = ctl.update(y, SETPOINT)
        if restart_at is not None and k == restart_at:
            first_after_restart = out.power_w
        c = cmd.command(out.power_w)
        f = 0.0 if k in cut else c.frequency_hz         # the converter's own watchdog
        rec = sim.step(f)
        link.on_echo(k * H, c.expected_power_w)
        if by_limiter:   # as the node: the observer is told observer_power_w
            rep = link.on_report(k * H, rec.power_w, rec.frequency_hz, 10.0,
                                 command_stamp_ns=k * H, enabled=not (told and k in cut))
            ctl.set_applied_power(link.observer_power_w(rep))
        else:
            link.on_report(k * H, rec.power_w, rec.frequency_hz, 10.0, watchdog=k in cut)
            ctl.set_applied_power(link.applied_w(k * H))
        if (cut and k >= cut.start) or (restart_at is not None and k >= restart_at):
            temps.append(sim.true_temperature_c())
    return temps, first_after_restart, applied_before


def test_settles_first():
    temps, _, _ = _loop(120, restart_at=119)
    # the start beside an idle converter (0 W) with the pipe hot dips, then settles
    assert abs(temps[-1] - SETPOINT) < 0.02 * SETPOINT


@pytest.mark.parametrize('gap', [2, 4, 6])
def test_R3_converter_watchdog_gap_no_overshoot_with_feedback(gap):
    cut = range(100, 100 + gap)
    with_fb, _, _ = _loop(250, cut=cut, feedback=True)
    echo, _, _ = _loop(250, cut=cut, feedback=False)
    assert max(with_fb) - SETPOINT <= 0.05, max(with_fb)
    # the echo says the requested power was applied: the observer is wrong by the
    # whole request during the gap, and the loop overshoots by tens of K
    assert max(echo) - SETPOINT > 10.0, max(echo)
    assert abs(with_fb[-1] - SETPOINT) < 0.02 * SETPOINT


def test_limiter_enable_gap_no_overshoot_when_the_report_says_so():
    """The limiter's enable held the converter at 0 W for 20 samples while the commands
    kept coming: told so by the report, the observer takes the meter (0 W) and the loop
    returns without overshoot; taken for a command applied as asked (the echo), the
    observer sees a disturbance the size of the request and the return overshoots."""
    cut = range(100, 120)
    told, _, _ = _loop(250, cut=cut, by_limiter=True)
    blind, _, _ = _loop(250, cut=cut, by_limiter=True, told=False)
    assert max(told) - SETPOINT <= 0.05, max(told)
    assert max(blind) - SETPOINT > 10.0, max(blind)
    assert abs(told[-1] - SETPOINT) < 0.02 * SETPOINT


def test_R3_controller_restart_starts_from_the_converter_power():
    temps, first, applied = _loop(250, restart_at=100)
    assert applied > 10_000.0                  # the converter was heating
    # the new controller's first request is the applied power (within a normal step)
    assert abs(first - applied) / applied < 0.05, (first, applied)
    assert max(temps) - SETPOINT <= 0.05
    assert min(temps) > SETPOINT - 0.02 * SETPOINT


def test_R3_controller_restart_after_converter_watchdog():
    # the controller died, the converter went to 0 Hz for 5 samples, a new controller
    # starts beside it: from 0 W, no overshoot
    temps, first, applied = _loop(260, cut=range(100, 105), restart_at=105)
    assert applied == 0.0
    assert max(temps) - SETPOINT <= 0.05, max(temps)
    assert abs(temps[-1] - SETPOINT) < 0.02 * SETPOINT


def test_R3_restart_history_before_the_start_is_not_a_restart():
    # a restarted controller receives the converter's last reports as history: its
    # watchdog intervals from before the start must not re-initialise it again
    # (seen at 20x under a hog: that restart filled the delay line with the first
    # request "applied for ever" on a cold pipe, and it overshot to 152 C)
    link = ConverterLink('converter')
    for k in range(10):
        link.on_report(k * H, 0.0, 0.0, 10.0, watchdog=True, command_received=False)
    assert not link.take_restart(since_ns=10 * H)
    link.on_report(12 * H, 0.0, 0.0, 10.0, watchdog=True)
    assert link.take_restart(since_ns=10 * H)
    assert not link.take_restart(since_ns=10 * H)      # once


def test_cold_restart_with_late_watchdog_history_no_overshoot():
    """The 20x failure in-process: the controller was away long enough for the pipe to
    cool to ambient, the new one starts from 0 W; the converter's watchdog reports from
    before the start arrive after the first sample. No overshoot."""
    temps, first, applied = _loop(200, cut=range(100, 140), restart_at=140)
    assert applied == 0.0
    assert max(temps) - SETPOINT <= 0.05, max(temps)


def test_R14_observer_told_the_echo_when_the_command_was_applied_as_asked():
    """A converter that applied the command answering this very sample meters the true
    power of the commanded frequency: the observer is told the commander's echo (a
    design-model curve error becomes a gain error, integral action stays); a watchdog,
    a missing or held command, or the converter's limit: the meter."""
    link = ConverterLink('auto')
    H = 10 * 10 ** 9
    link.on_echo(3 * H, 24_100.0)
    asked = link.on_report(3 * H, 23_600.0, 190.0, 10.0, command_stamp_ns=3 * H)
    assert link.observer_power_w(asked) == 24_100.0
    for kw in ({'watchdog': True}, {'command_received': False}, {'limited': True},
               {'command_stamp_ns': 2 * H}, {'enabled': False}):
        rep = link.on_report(3 * H, 23_600.0, 190.0, 10.0, **{'command_stamp_ns': 3 * H, **kw})
        assert link.observer_power_w(rep) == 23_600.0, kw
    no_echo = link.on_report(4 * H, 23_600.0, 190.0, 10.0, command_stamp_ns=4 * H)
    assert link.observer_power_w(no_echo) == 23_600.0


def test_followed_command_from_the_report_fields():
    from types import SimpleNamespace as M
    from skintrace_control.converter_link import followed_command
    base = dict(enable_required=True, enabled=True, output_on=True, commanded_frequency_hz=190.0)
    assert followed_command(M(**base))
    assert not followed_command(M(**dict(base, enabled=False)))            # the limiter's enable
    assert not followed_command(M(**dict(base, output_on=False)))          # off, 190 Hz asked
    assert followed_command(M(**dict(base, output_on=False, commanded_frequency_hz=0.0)))
    # a converter without the enable lease: taken at its other fields
    assert followed_command(M(enable_required=False, enabled=False, output_on=False,
                              commanded_frequency_hz=190.0))
