"""PlantStepper (the pipe_plant node's sequencing) against a PlantSimulator
stepped by hand: lockstep waits for the command stamped t_k, re-orders, ignores
duplicates, holds and flags the late step (PlantState.command_timeout), finishes
at max_steps; real time applies the newest command and falls back to 0 Hz."""

import pytest

from skintrace_plant.simulator import PlantConfig, PlantSimulator
from skintrace_plant.stepper import Emit, Finished, Log, PlantStepper, Record

H = 10 * 10 ** 9
S = 10 ** 9    # 1 s of wall time [ns]


def stepper(mode='lockstep', **kw):
    pc = PlantConfig(disturbance='input', noise_std_c=0.2, seed=5)
    return PlantStepper(PlantSimulator(pc), H, mode, **kw), PlantSimulator(pc)


def kinds(actions):
    return [type(a).__name__ for a in actions]


def test_lockstep_sequence_equals_the_simulator_by_hand():
    st, twin = stepper(max_steps=3)
    (e0,) = st.start(0)
    assert e0 == Emit(0, twin.measurement())
    assert st.start(0) == []                               # once
    assert st.on_command(2 * H, 150.0, 0) == []            # early: waits in the table
    acts = st.on_command(0, 100.0, 1)
    rec0 = twin.step(100.0)
    assert kinds(acts) == ['Emit', 'Record']
    assert acts[0] == Emit(H, twin.measurement())
    assert acts[1] == Record(rec0, 0, False)
    assert st.on_command(0, 999.0, 2) == []                # duplicate of an answered sample
    (ignored,) = st.on_command(H, 0.0, 2, watchdog=True)   # the commander's own 0 Hz:
    assert ignored.level == 'warn' and st.stamp_ns() == H  # not the answer to sample 1
    acts = st.on_command(H, 120.0, 3)                      # and the waiting one follows
    r1, r2 = twin.step(120.0), twin.step(150.0)
    assert kinds(acts) == ['Emit', 'Record', 'Record', 'Finished']
    assert acts[1] == Record(r1, H, False) and acts[2] == Record(r2, 2 * H, False)
    assert acts[3] == Finished(3) and st.finished
    assert st.on_command(3 * H, 1.0, 4) == [] and st.poll(10 * S) == []


def test_lockstep_hold_warns_once_and_flags_the_late_step():
    st, twin = stepper(command_timeout_s=5.0, republish_period_s=0.5)
    st.start(0)
    assert st.poll(S // 4) == []
    (again,) = st.poll(S // 2)                             # re-published, not advanced
    assert again == Emit(0, twin.measurement())
    acts = st.poll(6 * S)
    assert kinds(acts) == ['Log', 'Emit'] and acts[0].level == 'warn'
    assert 'holding' in acts[0].message and st.timeouts == 1
    assert kinds(st.poll(7 * S)) == ['Emit']               # the warning once per sample
    acts = st.on_command(0, 100.0, 8 * S)
    assert acts[1] == Record(twin.step(100.0), 0, True)    # command_timeout in lockstep too
    acts = st.on_command(H, 100.0, 8 * S + 1)
    assert acts[1].timed_out is False and st.timeouts == 1


def test_lockstep_paused_keeps_commands_for_later():
    st, twin = stepper()
    st.start(0)
    st.set_paused(True)
    assert st.on_command(0, 80.0, 1) == [] and st.poll(10 * S) == []
    st.set_paused(False)
    acts = st.poll(11 * S)
    assert acts[1] == Record(twin.step(80.0), 0, False)


def test_lockstep_paused_keeps_the_limiter_sensor_alive():
    # a pause longer than the limiter's stale timeout must not read as a dead sensor:
    # the held sample's limiter readings are re-published, nothing else, nothing advances
    from skintrace_plant.converter import Converter
    pc = PlantConfig(disturbance='input', noise_std_c=0.2, seed=5)
    sim = PlantSimulator(pc)
    st = PlantStepper(sim, H, 'lockstep', republish_period_s=0.5,
                      converter=Converter(sim.nonlinearity, H, lease_beats=3))
    st.start(0)
    st.set_paused(True)
    assert st.poll(S // 4) == []
    (again,) = st.poll(S)
    assert again.limiter_only and again.stamp_ns == 0 and again.limiter is not None
    assert st.poll(S + S // 4) == []                       # every republish_period_s
    assert [a.stamp_ns for a in st.poll(20 * S)] == [0] and st.stamp_ns() == 0
    st.set_paused(False)
    resumed = st.poll(21 * S)[-1]
    assert isinstance(resumed, Emit) and not resumed.limiter_only   # the whole sample again
    unconverted, _ = stepper()
    unconverted.start(0)
    unconverted.set_paused(True)
    assert unconverted.poll(10 * S) == []                  # no converter: no limiter readings


def test_realtime_newest_command_and_watchdog():
    st, twin = stepper('realtime', command_watchdog_periods=2.0)
    st.start(0)
    acts = st.tick(1)
    assert acts[1] == Record(twin.step(0.0), 0, True)      # no command yet: 0 Hz, flagged
    assert st.on_command(123 * H, 90.0, 2) == []           # real time: the stamp does not matter
    acts = st.tick(3)
    assert acts[1] == Record(twin.step(90.0), H, False)
    st.tick(4)
    twin.step(90.0)                                        # one period old: still applied
    acts = st.tick(5)                                      # two periods: converter to 0 Hz
    assert kinds(acts) == ['Log', 'Emit', 'Record'] and '0 Hz' in acts[0].message
    assert acts[2] == Record(twin.step(0.0), 3 * H, True)
    assert [a for a in st.tick(6) if isinstance(a, Log)] == []   # logged once
    twin.step(0.0)
    # the watchdog counts from the sample a command answers (its stamp): the answer to
    # the current sample (t = 5 h) brings the converter back
    (back,) = st.on_command(5 * H, 70.0, 7)
    assert back.level == 'info' and 'back' in back.message


def test_realtime_at_a_slow_pace_re_sends_the_limiters_readings_between_samples():
    """1x, h 10 s, republish 0.5 s: the wall timer ticks 20 times a sample period; 19 of
    every 20 ticks re-send the limiter's readings of the present sample (its watchdog
    trips after 5 s of silence), the 20th applies the command and steps."""
    from skintrace_plant.converter import Converter
    pc = PlantConfig(disturbance='input')
    sim = PlantSimulator(pc)
    conv = Converter(sim.nonlinearity, H)
    st = PlantStepper(sim, H, 'realtime', republish_period_s=0.5, converter=conv)
    assert st.realtime_tick_s(10.0) == pytest.approx(0.5) and st.subticks == 20
    (first,) = st.start(0)
    assert not first.limiter_only and first.limiter is not None
    for i in range(1, 20):
        (a,) = st.tick(i * S // 2)
        assert a.limiter_only and a.stamp_ns == 0
    acts = st.tick(10 * S)
    assert kinds(acts) == ['Emit', 'Record'] and acts[0].stamp_ns == H and not acts[0].limiter_only
    # fast real time and a stepper without a converter: one tick a sample
    assert st.realtime_tick_s(0.2) == pytest.approx(0.2) and st.subticks == 1
    bare, _ = stepper('realtime', republish_period_s=0.5)
    assert bare.realtime_tick_s(10.0) == pytest.approx(10.0) and bare.subticks == 1


def test_bad_mode():
    with pytest.raises(ValueError, match='mode'):
        PlantStepper(PlantSimulator(PlantConfig()), H, 'turbo')
