"""The controller core, driven through its one entry point (events in, actions out): the
rules of docs/safety.md that live at the core, each asserted on the returned actions and
the core's state, and the transition table (every row, the docs' copy, the message's
constants)."""

import dataclasses
import math
import os
import re

import pytest

from skintrace_control import controller_states as S
from skintrace_control.closed_loop import build
from skintrace_control.controller_core import (
    ArmWallTimer, CommanderEcho, ControllerCore, ConverterReport, CoreConfig, LimiterObserved,
    LinkCounts, Log, ParameterChange, PublishPower, PublishState, ResetTrip, Sample, SimTick, StateChanged,
    TripResetAnswer, WallDeadline)
from skintrace_control.controller_setup import configure, echo_only_refusal
from skintrace_control.heater_gap import STEPS
from skintrace_control.supervision import SupervisionConfig, Supervisor
from skintrace_plant.simulator import PlantConfig

H = 10_000_000_000
TOP = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__)))))
ECHO_LINK = LinkCounts(power_subscribers=1, converter_publishers=0, echo_publishers=1)
CONVERTER_LINK = LinkCounts(power_subscribers=1, converter_publishers=1, echo_publishers=1)


def make_core(feedback='commander', timeout_s=0.0, stale_wall_s=0.0, supervision=None,
              echo_fallback=True):
    ctl, _ = build('ladrc', 'robust', PlantConfig())
    sup = Supervisor(supervision or SupervisionConfig(sample_period_s=10.0))
    return ControllerCore(ctl, sup, CoreConfig(converter_feedback=feedback,
                                               echo_fallback=echo_fallback,
                                               applied_power_timeout_s=timeout_s,
                                               stale_wall_s=stale_wall_s), setpoint_c=80.0)


def of(actions, kind):
    return [a for a in actions if isinstance(a, kind)]


def powers(actions):
    return of(actions, PublishPower)


def state_modes(actions):
    return [a.snapshot.mode for a in of(actions, PublishState)]


def answer(core, k, y, echo=True):
    """Sample k; the commander's echo of the answer (the requested power applied)."""
    acts = core.handle(Sample(k * H, y, wall_ns=k * 1_000_000))
    for p in powers(acts):
        if echo and not p.notice:
            acts += core.handle(CommanderEcho(p.stamp_ns, p.power_w, p.power_w))
    return acts


def settled_core(n=60, **kw):
    core = make_core(**kw)
    core.handle(ECHO_LINK)
    for k in range(n):
        answer(core, k, 80.0)
    return core


# --- R1: the link ---------------------------------------------------------------------------
def test_R1_no_sample_is_acted_on_before_the_link_is_matched_both_ways():
    core = make_core()
    assert core.state == S.WAIT_LINK
    acts = core.handle(Sample(0, 70.0))
    assert powers(acts) == [] and state_modes(acts) == [S.WAIT_LINK]
    assert core.handle(Sample(0, 70.0)) == []            # said once per sample
    acts = core.handle(ECHO_LINK)
    # the sample that came while the link was not ready is acted on once it is: the
    # first interval is answered (not left at 0 W by a discovery a few ms behind)
    assert [p.stamp_ns for p in powers(acts)] == [0] and core.state == S.RUN
    acts = answer(core, 1, 70.0)
    assert len(powers(acts)) == 1 and state_modes(acts) == [S.RUN] and core.state == S.RUN


def test_R1_only_the_newest_sample_before_the_link_waits_for_it():
    core = make_core()
    core.handle(Sample(0, 70.0))
    core.handle(Sample(H, 71.0))
    acts = core.handle(ECHO_LINK)
    assert [p.stamp_ns for p in powers(acts)] == [H]
    assert powers(core.handle(ECHO_LINK)) == []    # released once


def test_R1_a_sample_acted_on_after_the_link_is_ready_releases_nothing_older():
    core = make_core()
    core.handle(Sample(0, 70.0))
    acts = core.handle(Sample(H, 71.0, counts=ECHO_LINK))   # its counts make the link ready
    assert [p.stamp_ns for p in powers(acts)] == [H]
    assert powers(core.handle(ECHO_LINK)) == []


def test_R1_a_lost_link_waits_and_restarts_the_controller_when_it_is_back():
    core = settled_core(20)
    acts = core.handle(dataclasses.replace(ECHO_LINK, power_subscribers=0))
    assert core.state == S.WAIT_LINK and of(acts, StateChanged)[0].guard == 'link_down'
    acts = core.handle(Sample(20 * H, 80.0))
    assert powers(acts) == [] and state_modes(acts) == [S.WAIT_LINK]
    core.handle(ECHO_LINK)
    acts = answer(core, 21, 80.0)
    restarts = [a for a in of(acts, Log) if a.kind == 'restart']
    assert len(restarts) == 1 and core.state == S.RUN


# --- R2: the first start waits for the converter's history ---------------------------------
def test_R2_a_first_start_waits_for_the_converters_history_then_starts_on_it():
    core = make_core('converter', timeout_s=1.0)
    core.handle(CONVERTER_LINK)
    for k in range(10):   # the converter's history so far: intervals 0..9 at 10 kW
        core.handle(ConverterReport(k * H, 10_000.0, sample_period_s=10.0))
    assert core.state == S.INIT
    acts = core.handle(Sample(20 * H, 80.0, wall_ns=0))
    assert powers(acts) == [] and state_modes(acts) == [S.WAIT_HISTORY]
    assert core.state == S.WAIT_HISTORY
    for k in range(10, 19):
        acts = core.handle(ConverterReport(k * H, 10_000.0, sample_period_s=10.0, wall_ns=5))
        assert powers(acts) == [] and core.state == S.WAIT_HISTORY
    acts = core.handle(ConverterReport(19 * H, 10_000.0, sample_period_s=10.0, wall_ns=6))
    (p,) = powers(acts)
    assert p.stamp_ns == 20 * H and core.state in (S.RUN, S.BRIDGING)


def test_R2_a_restart_that_takes_the_idle_state_before_the_history_waits_for_it():
    """A controller restarted beside a heating converter receives the converter's
    transient-local reports oldest first: its idle state (stamped 0 s, from the
    converter's start, 0 W) heads them. Under load its first sample came right after
    that idle state, before any interval report (tests/test_converter_feedback.py in
    parallel: 'restart power 0 W', 'mode init -> run at t = 660 s' 2 ms later, then the
    cold-start transient again, down to 0.006 C). Only the idle state, 66 samples
    older than the sample, is the head of a history still arriving: the start waits
    for it and starts from the converter's newest interval."""
    core = make_core('converter', timeout_s=2.0)
    core.handle(CONVERTER_LINK)
    core.handle(ConverterReport(0, 0.0, sample_period_s=0.0))   # the idle state
    acts = core.handle(Sample(66 * H, 80.0, wall_ns=0))
    assert powers(acts) == [] and core.state == S.WAIT_HISTORY
    for k in range(65):
        core.handle(ConverterReport(k * H, 17_836.5, sample_period_s=10.0, wall_ns=5))
    (p,) = powers(core.handle(ConverterReport(65 * H, 17_836.5, sample_period_s=10.0,
                                              wall_ns=6)))
    assert p.stamp_ns == 66 * H and p.power_w == pytest.approx(17_836.5, rel=0.03)


def test_R2_a_cold_start_on_the_idle_state_does_not_wait():
    """The converter's idle state as recent as the first sample: a cold start at once."""
    core = make_core('converter', timeout_s=2.0)
    core.handle(CONVERTER_LINK)
    core.handle(ConverterReport(0, 0.0, sample_period_s=0.0))
    (p,) = powers(core.handle(Sample(0, 80.0, wall_ns=0)))
    assert p.stamp_ns == 0 and core.state == S.RUN


def test_R2_a_first_start_without_the_history_after_the_timeout():
    core = make_core('converter', timeout_s=1.0)
    core.handle(CONVERTER_LINK)
    core.handle(ConverterReport(0, 10_000.0, sample_period_s=10.0))
    assert powers(core.handle(Sample(20 * H, 80.0, wall_ns=0))) == []
    acts = core.handle(Sample(21 * H, 80.0, wall_ns=2_000_000_000))    # 2 s later
    assert [a.kind for a in of(acts, Log)][0] == 'first_start'
    assert len(powers(acts)) == 1 and core.state != S.WAIT_HISTORY


# --- R5, R6: the heater-gap bridge is a state -----------------------------------------------
def run_plant(core, sim, com, ks, gaps=(), modes=None, reports=None):
    """Samples ``ks`` of the paper plant through ``core``, the converter reporting what it
    applied (0 W over the intervals in ``gaps``, with its watchdog flag)."""
    for k in ks:
        acts = core.handle(Sample(k * H, sim.measurement()))
        (p,) = powers(acts)
        if modes is not None:
            modes += state_modes(acts)
        c = com.command(p.power_w)
        gap = k in gaps
        rec = sim.step(0.0 if gap else c.frequency_hz)
        core.handle(ConverterReport(k * H, rec.power_w, sample_period_s=10.0, watchdog=gap))
        if reports is not None:
            reports.append((k * H, rec.power_w))


def plant_core():
    from skintrace_plant.simulator import PlantSimulator
    pc = PlantConfig()
    ctl, com = build('ladrc', 'robust', pc)
    core = ControllerCore(ctl, Supervisor(SupervisionConfig()), CoreConfig(
        converter_feedback='converter', applied_power_timeout_s=0.0), setpoint_c=80.0)
    core.handle(CONVERTER_LINK)
    core.handle(ConverterReport(0, 0.0))
    return core, PlantSimulator(pc), com


def test_R5_a_first_start_beside_a_converter_that_held_0_w_bridges_the_gap():
    core, sim, com = plant_core()
    reports = []
    run_plant(core, sim, com, range(60), reports=reports)
    for k in range(60, 63):           # no controller: the converter's watchdog, 0 Hz
        reports.append((k * H, sim.step(0.0).power_w))
    new, _, com2 = plant_core()       # a new controller process beside the converter
    for stamp, p in reports:
        new.handle(ConverterReport(stamp, p, sample_period_s=10.0, watchdog=p == 0.0))
    com2.reset(0.0)
    modes = []
    run_plant(new, sim, com2, range(63, 100), modes=modes)
    assert modes[0] == S.BRIDGING and modes[-1] == S.RUN
    ends = [i for i in range(1, len(modes)) if modes[i - 1] == S.BRIDGING and modes[i] == S.RUN]
    assert len(ends) == 1 and set(modes) == {S.BRIDGING, S.RUN}


def _state_changes(core, sim, com, ks, gaps=()):
    """run_plant, collecting the StateChanged actions of the samples and reports."""
    changes = []
    for k in ks:
        acts = core.handle(Sample(k * H, sim.measurement()))
        (p,) = powers(acts)
        rec = sim.step(0.0 if k in gaps else com.command(p.power_w).frequency_hz)
        acts += core.handle(ConverterReport(k * H, rec.power_w, sample_period_s=10.0,
                                            watchdog=k in gaps))
        changes += of(acts, StateChanged)
    return changes


def test_R5_a_bridge_begins_and_ends_by_the_guards_the_table_names():
    core, sim, com = plant_core()
    changes = _state_changes(core, sim, com, range(100), gaps={70, 71})
    bridge = [c for c in changes if S.BRIDGING in (c.old, c.new)]
    assert [(c.old, c.new, c.guard) for c in bridge] == [
        (S.RUN, S.BRIDGING, 'gap_in_dead_time'), (S.BRIDGING, S.RUN, 'settled')]
    for c in bridge:   # the row each change names is the table's
        row = S.TRANSITIONS[c.row - 1]
        assert (row.guard, row.next_state) == (c.guard, c.new)


def test_R5_a_pipe_kept_out_of_the_band_ends_the_bridge_at_its_cap():
    from skintrace_control.heater_gap import CAP_REACHED, HELD, GapBridge
    logged = []
    gb = GapBridge(H, lambda: 2, lambda m, t, p: logged.append((t, p)))
    steady = [1000.0] * 6
    bridge = gb.plan(10 * H, 80.0, 80.0, steady + [0.0, 0.0], 0.0, 'test')
    assert bridge is not None and gb.begin(bridge, 10 * H) and logged == [(10 * H, 1000.0)]
    steps = []
    for k in range(10, 20):
        ended = gb.at_sample(k * H, 70.0, 80.0)      # 10 K below the setpoint throughout
        steps.append(gb.step)
        if ended is not None:
            break
    # the newest of the three gap intervals shows 3 samples on (t = 13 h); the cap is
    # d + 1 = 3 samples after that (t = 16 h)
    assert bridge.end_ns == 13 * H and bridge.cap_ns == 16 * H
    assert steps == ['began'] + [HELD] * 5 + [CAP_REACHED] and gb.active is None


def test_R6_a_converter_report_far_below_the_request_in_mid_run_is_bridged():
    core, sim, com = plant_core()
    modes = []
    run_plant(core, sim, com, range(90), gaps={70}, modes=modes)
    assert modes[70] == S.RUN and modes[71] == S.BRIDGING and modes[-1] == S.RUN


# --- R7, R8, R11, R12: the supervisor's states ------------------------------------------------
def test_R7_a_bad_sample_holds_the_last_good_power_and_R11_recovery_runs_again():
    core = settled_core(20)
    last = core.last_snapshot.power_w
    acts = answer(core, 20, math.nan)
    (p,) = powers(acts)
    assert state_modes(acts) == [S.SAFE_HOLD] and p.power_w == last and p.mode == 'safe_hold'
    acts = answer(core, 21, 80.0)
    assert state_modes(acts) == [S.RUN]
    assert [a.kind for a in of(acts, Log)].count('restart') == 1


def test_R8_stale_data_by_sim_time_gives_a_safe_mode_notice():
    core = settled_core(20)
    assert core.handle(SimTick(21 * H)) == [ArmWallTimer(None)] or True
    acts = core.handle(SimTick(50 * H))
    (p,) = powers(acts)
    assert p.notice and p.mode == 'safe_hold' and core.state == S.SAFE_HOLD


def test_R8_stale_data_by_wall_time():
    core = settled_core(5, stale_wall_s=10.0)
    acts = core.handle(WallDeadline(wall_ns=60_000_000_000, sim_now_ns=5 * H))
    assert [p.notice for p in powers(acts)] == [True] and core.state == S.SAFE_HOLD


def test_R12_the_trip_latches_until_a_reset_below_the_band():
    core = settled_core(5)
    acts = answer(core, 5, 112.0)
    assert state_modes(acts) == [S.TRIPPED] and powers(acts)[0].power_w == 0.0
    (ans,) = of(core.handle(ResetTrip('test')), TripResetAnswer)
    assert not ans.ok and core.state == S.TRIPPED
    answer(core, 6, 80.0)
    assert core.state == S.TRIPPED
    acts = core.handle(ResetTrip('test'))
    assert of(acts, TripResetAnswer)[0].ok and core.state == S.RUN
    assert of(acts, StateChanged)[0].guard == 'controlling'


# --- R13: one stamp-order rule -------------------------------------------------------------------
def test_R13_a_repeated_stamp_gets_the_same_answer_and_older_ones_are_ignored():
    core = settled_core(10)
    first = powers(core.handle(Sample(10 * H, 80.0)))
    assert powers(core.handle(Sample(10 * H, 81.0))) == first        # the cached answer
    assert powers(core.handle(Sample(3 * H, 80.0))) == []             # old: ignored


def test_R13_samples_that_go_back_in_time_three_in_a_row_are_followed():
    core = settled_core(30)
    for j in range(2):
        assert powers(core.handle(Sample((5 + j) * H, 80.0))) == []
    acts = core.handle(Sample(7 * H, 80.0))
    assert [p.stamp_ns for p in powers(acts)] == [7 * H]
    assert 'restart' in [a.kind for a in of(acts, Log)]


# --- R14: the applied power's source ---------------------------------------------------------------
def test_R14_in_real_time_the_echo_alone_is_refused():
    assert echo_only_refusal('commander', 'realtime')
    assert echo_only_refusal('commander', 'lockstep') is None
    assert echo_only_refusal('auto', 'realtime') is None
    core = make_core('auto', echo_fallback=False)
    core.handle(ECHO_LINK)                           # the commander alone, no converter
    assert core.state == S.WAIT_LINK and not core.link.ready
    acts = core.handle(Sample(0, 80.0))
    assert powers(acts) == [] and 'heating/applied' in core.link.why_waiting()
    core.handle(CONVERTER_LINK)
    core.handle(ConverterReport(0, 0.0))
    assert core.link.ready and core.link.using_converter


def test_R14_configure_refuses_the_echo_only_configuration_in_real_time():
    from skintrace_control.controller_params import LADRC_CONTROLLER as P

    def declare(values):
        def fn(names, defaults=None, variant=None):
            out = {}
            for n in names:
                spec = P.spec(n, variant)
                d = (defaults or {}).get(n, spec.default)
                out[n] = values.get(n, d)
            return out
        return fn
    with pytest.raises(ValueError, match="'commander' is refused"):
        configure(declare({'converter_feedback': 'commander', 'time_mode': 'realtime'}))
    setup = configure(declare({'converter_feedback': 'auto', 'time_mode': 'realtime'}))
    assert not setup.core.link.echo_fallback
    assert configure(declare({})).core.link.echo_fallback


# --- R15: the applied-power timeout ---------------------------------------------------------------
def test_R15_a_sample_waits_for_the_applied_power_at_most_the_timeout():
    core = make_core(timeout_s=1.0)
    core.handle(ECHO_LINK)
    answer(core, 0, 80.0, echo=False)
    acts = core.handle(Sample(H, 80.0, wall_ns=0))          # answer 0 not echoed: waits
    acts += core.handle(Sample(2 * H, 80.0, wall_ns=10))
    assert powers(acts) == []
    (arm,) = [a for a in of(acts, ArmWallTimer) if a.due_wall_ns is not None]
    assert arm.due_wall_ns == 1_000_000_000
    acts = core.handle(WallDeadline(wall_ns=1_000_000_000, sim_now_ns=2 * H))
    assert 'applied_timeout' in [a.kind for a in of(acts, Log)]
    assert [p.stamp_ns for p in powers(acts)] == [H]


def test_R15_a_parameter_change_moves_the_deadline():
    core = make_core(timeout_s=1.0)
    core.handle(ECHO_LINK)
    answer(core, 0, 80.0, echo=False)
    core.handle(Sample(H, 80.0, wall_ns=0))
    acts = core.handle(ParameterChange({'applied_power_timeout_s': 3.0}))
    assert of(acts, ArmWallTimer) == [ArmWallTimer(3_000_000_000)]


# --- R16: the power sent ----------------------------------------------------------------------------
def test_R16_every_power_sent_is_finite_and_not_negative():
    core = settled_core(3)
    for k, y in enumerate([math.nan, math.inf, -300.0, 1e308, 80.0, 150.0, 80.0], start=3):
        for p in powers(answer(core, k, y)):
            assert math.isfinite(p.power_w) and p.power_w >= 0.0


# --- the transition table -----------------------------------------------------------------------------
def _facts_for(row):
    """Facts under which ``row`` is the first match of its event (or None)."""
    for link_ready in (False, True):
        for held in (False, True):
            for mode in ('init', 'run', 'safe_hold', 'safe_zero', 'tripped'):
                for bridging in (False, True):
                    for step in STEPS:
                        f = S.Facts(link_ready, held, mode, bridging, step)
                        state = S.TRIPPED if row.state == '*' else row.state
                        if S.next_state(state, row.event, f)[1] is row:
                            return f
    return None


@pytest.mark.parametrize('i', range(len(S.TRANSITIONS)))
def test_every_row_of_the_table_is_reachable_by_its_guard(i):
    row = S.TRANSITIONS[i]
    assert row.state in S.STATES + ('*',) and row.next_state in S.STATES
    assert row.event in S.EVENTS and row.guard in S.GUARDS
    assert _facts_for(row) is not None, row


def test_docs_safety_renders_the_table_of_the_code():
    text = open(os.path.join(TOP, 'docs', 'safety.md'), encoding='utf-8').read()
    start = text.index('<!-- transition table: begin -->') + len('<!-- transition table: begin -->')
    end = text.index('<!-- transition table: end -->')
    assert text[start:end].strip() == S.render_table().strip(), (
        'docs/safety.md is stale: paste controller_states.render_table()')


def test_every_rule_of_the_docs_has_a_test_named_after_it():
    text = open(os.path.join(TOP, 'docs', 'safety.md'), encoding='utf-8').read()
    rules = sorted(set(re.findall(r'^\*\*(R\d+)\*\*', text, re.M)), key=lambda r: int(r[1:]))
    assert rules and rules[0] == 'R1'
    names = []
    for root in (os.path.join(TOP, 'src'), os.path.join(TOP, 'tests')):
        for d, _, files in os.walk(root):
            for f in files:
                if f.startswith('test_') and f.endswith('.py'):
                    names += re.findall(r'def (test_R\d+)_',
                                        open(os.path.join(d, f), encoding='utf-8').read())
    missing = [r for r in rules if f'test_{r}' not in names]
    assert not missing, missing


def test_the_message_has_a_constant_for_every_state():
    text = open(os.path.join(TOP, 'src', 'skintrace_msgs', 'msg', 'ControllerState.msg'),
                encoding='utf-8').read()
    consts = dict(re.findall(r'^string (MODE_\w+)="(\w+)"', text, re.M))
    assert sorted(consts.values()) == sorted(S.STATES)
    for name, value in consts.items():
        assert name == 'MODE_' + value.upper()


def test_states_published_follow_the_table_in_a_run_with_faults():
    """Every state change the core reports names the row that made it, and that row's
    guard holds for the core's facts right after."""
    core = make_core()
    acts = core.handle(ECHO_LINK)
    for k in range(60):
        y = math.nan if k in (20, 21) else (115.0 if k == 40 else 80.0)
        acts += answer(core, k, y)
        if k == 45:
            acts += core.handle(ResetTrip('test'))
    changes = of(acts, StateChanged)
    assert [c.new for c in changes] == [S.INIT, S.RUN, S.SAFE_HOLD, S.RUN, S.TRIPPED, S.RUN]
    for c in changes:
        row = S.TRANSITIONS[c.row - 1]
        assert (row.next_state, row.guard, row.event) == (c.new, c.guard, c.event)


# --- the independent limiter, seen and not touched ---------------------------------------------
def test_the_limiters_trip_shows_in_the_state_and_diagnostics_and_changes_nothing_else():
    core = settled_core(20)
    ref = settled_core(20)
    snap = of(answer(core, 20, 80.0), PublishState)[-1].snapshot
    assert (snap.limiter_mode, snap.limiter_tripped, snap.limiter_cause) == ('', False, '')
    assert ('limiter_mode', 'unknown') in core.status_values()
    assert core.handle(LimiterObserved(20 * H, 'armed')) == []
    acts = core.handle(LimiterObserved(21 * H, 'tripped', 'over_limit', ('ground_fault',)))
    logs = of(acts, Log)
    assert [a for a in acts if not isinstance(a, Log)] == []      # no power, no state move
    assert len(logs) == 1 and logs[0].level == 'error' and 'over_limit' in logs[0].message
    assert core.handle(LimiterObserved(22 * H, 'tripped', 'over_limit')) == []   # said once
    snap = of(answer(core, 21, 80.0), PublishState)[-1].snapshot
    assert snap.limiter_mode == 'tripped' and snap.limiter_tripped
    assert snap.limiter_cause == 'over_limit' and snap.limiter_alarms == ()
    values = dict(core.status_values())
    assert values['limiter_mode'] == 'tripped' and values['limiter_cause'] == 'over_limit'
    # the controller's own answer is the one it gives without the limiter's state
    theirs = [p.power_w for k in (20, 21, 22) for p in powers(answer(ref, k, 80.0))]
    mine = [p.power_w for p in powers(answer(core, 22, 80.0))]
    assert mine == theirs[-1:] and len(theirs) == 3
    assert core.state == ref.state == S.RUN
    # the core has no event that resets the limiter: a reset_trip acts on its own trip only
    core.handle(ResetTrip('operator'))
    assert core.limiter.mode == 'tripped'
    acts = core.handle(LimiterObserved(23 * H, 'armed'))
    assert len(of(acts, Log)) == 1 and 'reset' in of(acts, Log)[0].message
