"""Faults at the controller, against live nodes (separate processes): bad
measurements put it in a named safe mode with an alarm and it recovers by
itself; an over-temperature trip latches f = 0 until ~/reset_trip accepts;
nothing crashes; the commander's watchdog sets f = 0 when requests stop."""

import math
import signal

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import qos_profile_sensor_data  # noqa: E402
from sensor_msgs.msg import Temperature  # noqa: E402
from skintrace_msgs.msg import ControllerState, FrequencyCommand, HeatingPower  # noqa: E402
from skintrace_msgs.srv import ResetTrip  # noqa: E402
from skintrace_infra.qos import COMMAND_QOS  # noqa: E402
from skintrace_bringup.graph import STATE_READER_QOS as STATE_QOS  # noqa: E402  (every sample)
from skintrace_infra.stamps import ns_to_time, time_to_ns  # noqa: E402

from rosgraph import NodeProcess, fresh_domain_id, ros_env, run_cli, wait_for  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.graph]
H_NS = 10_000_000_000


class Harness:
    """Controller + commander as processes; the test plays the sensor."""

    def __init__(self, tmp_path, controller_params=None, commander_params=None):
        self.did = fresh_domain_id()
        env = ros_env(self.did)
        self.ctl = NodeProcess('skintrace_control', 'ladrc_controller', env, tmp_path,
                               params=dict(applied_power_timeout_s=1.0, **(controller_params or {})))
        self.cmd = NodeProcess('skintrace_control', 'frequency_commander', env, tmp_path,
                               params=commander_params)
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=self.did)
        self.node = rclpy.create_node('fault_tester', context=self.ctx)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.power, self.freq, self.state = {}, {}, {}
        self.node.create_subscription(HeatingPower, '/heating/power',
                                      lambda m: self.power.__setitem__(time_to_ns(m.header.stamp), m),
                                      STATE_QOS)
        self.node.create_subscription(FrequencyCommand, '/heating/frequency',
                                      lambda m: self.freq.__setitem__(time_to_ns(m.header.stamp), m),
                                      STATE_QOS)
        self.node.create_subscription(ControllerState, '/ladrc_controller/state',
                                      lambda m: self.state.__setitem__(time_to_ns(m.header.stamp), m),
                                      STATE_QOS)
        self.pub = self.node.create_publisher(Temperature, '/pipe/temperature',
                                              qos_profile_sensor_data)
        self.k = 0
        try:
            wait_for(lambda: (self.node.count_subscribers('/pipe/temperature') >= 1 and
                              self.node.count_publishers('/heating/frequency') >= 1 and
                              self.node.count_publishers('/heating/power') >= 1),
                     30.0, spin=self.spin, what='controller and commander to be discovered')
        except BaseException:
            # no fixture teardown runs for a failed set-up: stop the node processes here,
            # or they stay in this domain and answer the next test's samples
            self.close()
            raise

    def spin(self):
        self.ex.spin_once(0.02)

    def sample(self, value):
        """Publish sample k (re-sent until answered) and return (power, frequency, state)."""
        stamp = self.k * H_NS
        msg = Temperature()
        msg.header.stamp = ns_to_time(stamp)
        msg.temperature = value
        sent = [0]

        def answered():
            # (a sample that came before the controller's link to the converter was
            # matched both ways is not acted on: its state says 'wait_link')
            if stamp in self.freq and stamp in self.state and self.state[stamp].mode != 'wait_link':
                return True
            sent[0] += 1
            if sent[0] % 25 == 1:   # best effort: re-send (a duplicate is answered from cache)
                self.pub.publish(msg)
            return False
        wait_for(answered, 20.0, spin=self.spin, what=f'the answer to sample {self.k} ({value!r})')
        self.k += 1
        return self.power.get(stamp), self.freq[stamp], self.state[stamp]

    def close(self):
        codes = (self.ctl.stop(), self.cmd.stop())
        self.ex.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)
        return codes


@pytest.fixture(scope='module')
def shared_harness(tmp_path_factory):
    """One controller + commander for the bad-measurement and trip tests: each test
    starts from the state the one before left (mode run: each ends recovered), so
    together they also check that the node recovers from fault after fault; the
    graph start-up (~4 s) is paid once, not six times."""
    h = Harness(tmp_path_factory.mktemp('faults'))
    yield h
    assert h.close() == (0, 0), (h.ctl.output()[-2000:], h.cmd.output()[-2000:])


@pytest.fixture
def harness(shared_harness):
    h = shared_harness
    assert h.ctl.poll() is None and h.cmd.poll() is None, (h.ctl.output()[-2000:],
                                                           h.cmd.output()[-2000:])
    # one sample off the tests' 70 C: the tests before this one sent runs of exactly
    # 70.0, which the controller's stuck-sensor (flatline) check would count on into
    # this test's run (a test on its own sends fewer than stuck_samples of them)
    _, _, st = h.sample(69.5)
    if st.mode == 'tripped':          # a failed trip test before this one: not our fault
        client = h.node.create_client(ResetTrip, '/ladrc_controller/reset_trip')
        wait_for(client.service_is_ready, 20.0, spin=h.spin, what='the reset_trip service')
        fut = client.call_async(ResetTrip.Request(reason='next test'))
        wait_for(fut.done, 20.0, spin=h.spin, what='the reset_trip answer')
        h.node.destroy_client(client)
    return h


@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf, 1e6, -300.0])
def test_bad_measurement_safe_hold_and_bumpless_recovery(harness, bad):
    powers = []
    for _ in range(8):
        _, f_good, st = harness.sample(70.0)
        assert st.mode == 'run'
        powers.append(st.power_w)
    held = st.power_w
    step = max(abs(b - a) for a, b in zip(powers[-4:], powers[-3:]))
    _, f_bad, st = harness.sample(bad)
    assert st.mode == 'safe_hold' and st.alarm_sensor_failure
    assert st.power_w == pytest.approx(held)        # hold: the last good power
    _, _, st = harness.sample(70.0)                 # good data again
    assert st.mode == 'run' and not st.alarm_sensor_failure
    # bumpless: re-initialised from the measurement, the request moves on by no more
    # than a normal sample-to-sample step did before the fault
    assert abs(st.power_w - held) <= 1.5 * step + 1.0, (powers, st.power_w)
    assert harness.ctl.poll() is None and harness.cmd.poll() is None


def test_over_temperature_trip_latches_until_reset(harness):
    for _ in range(3):
        harness.sample(70.0)
    _, f, st = harness.sample(115.0)                # above trip_c = 110 C
    assert st.mode == 'tripped' and st.trip_over_temperature
    assert f.frequency_hz == 0.0
    _, f, st = harness.sample(80.0)                 # cooled down: still latched
    assert st.mode == 'tripped' and f.frequency_hz == 0.0
    client = harness.node.create_client(ResetTrip, '/ladrc_controller/reset_trip')
    wait_for(client.service_is_ready, 20.0, spin=harness.spin, what='the reset_trip service')
    fut = client.call_async(ResetTrip.Request(reason='test'))
    wait_for(fut.done, 20.0, spin=harness.spin, what='the reset_trip answer')
    assert fut.result().success, fut.result().message
    _, f, st = harness.sample(75.0)
    assert st.mode == 'run' and not st.trip_over_temperature
    # bumpless from the 0 W of the trip: heating resumes over the next samples
    assert st.power_w == pytest.approx(0.0, abs=1e-6)
    later = [harness.sample(75.0)[1].frequency_hz for _ in range(4)]
    assert later[-1] > 0.0, later


def test_R10_a_flatlined_reading_puts_the_node_in_safe_mode_until_it_moves(tmp_path):
    """expected_noise_c 0.2 K, a continuous reading: three equal readings in a row are a
    stuck sensor (safe_hold, sensor failure), a moving one ends it."""
    h = Harness(tmp_path, controller_params={'expected_noise_c': 0.2})
    try:
        rng = np.random.default_rng(1)
        for y in 70.0 + rng.normal(0.0, 0.2, 5):
            _, _, st = h.sample(float(y))
            assert st.mode == 'run'
        modes = [h.sample(70.25)[2] for _ in range(3)]
        assert [m.mode for m in modes[:2]] == ['run', 'run']
        assert modes[2].mode == 'safe_hold' and modes[2].alarm_sensor_failure
        assert 'stuck' in modes[2].mode_reason
        _, _, st = h.sample(70.1)
        assert st.mode == 'run' and not st.alarm_sensor_failure
    finally:
        codes = h.close()
    assert codes == (0, 0)


def test_reset_trip_verb_is_refused_while_hot_then_clears(harness):
    env = ros_env(harness.did)
    for _ in range(3):
        harness.sample(70.0)
    _, f, st = harness.sample(115.0)                # above trip_c = 110 C
    assert st.mode == 'tripped' and f.frequency_hz == 0.0
    _, _, st = harness.sample(112.0)                # still hot
    res, _ = run_cli(['reset-trip', '--reason', 'operator on site', '--timeout-s', '30'],
                     env, timeout_s=90)
    assert res.returncode == 1, res.stdout + res.stderr
    assert 'Traceback' not in res.stderr
    # the node's own reason: 112 C is not below 110 - 1 = 109 C
    assert 'reset refused: temperature 112 degC is not below 109 degC' in res.stderr, res.stderr
    _, f, st = harness.sample(80.0)                 # cooled: still latched until reset
    assert st.mode == 'tripped' and f.frequency_hz == 0.0
    res, out = run_cli(['reset-trip', '/ladrc_controller', '--reason', 'operator on site',
                        '--json', '--timeout-s', '30'], env, timeout_s=90)
    assert res.returncode == 0 and out['success'], res.stdout + res.stderr
    _, _, st = harness.sample(75.0)
    assert st.mode == 'run' and not st.trip_over_temperature
    # no such controller: one line, exit 2
    res, _ = run_cli(['reset-trip', '/circuit_9/ladrc_controller', '--timeout-s', '1'], env,
                     timeout_s=60)
    assert res.returncode == 2 and 'no service /circuit_9/ladrc_controller/reset_trip' in \
        res.stderr and 'Traceback' not in res.stderr, res.stderr


def test_commander_watchdog_zeroes_frequency_when_requests_stop(tmp_path):
    # the commander's sample period 2 s (its watchdog: 1.5 periods = 3 s of wall time
    # here, no /clock) instead of the paper's 10 s: the same timer, 5x sooner
    h = Harness(tmp_path, commander_params={'sample_period_s': 2.0})
    try:
        for _ in range(3):
            _, f, _ = h.sample(40.0)
        assert f.frequency_hz > 0.0
        assert not any(m.watchdog for m in h.freq.values())   # requests flow: it is quiet
        n_before = len(h.freq)
        h.ctl.stop(signal.SIGKILL)                  # the controller dies mid-run
        wait_for(lambda: any(m.watchdog and m.frequency_hz == 0.0 for m in h.freq.values()),
                 20.0, spin=h.spin, what='the watchdog command f = 0')
        assert len(h.freq) > n_before
    finally:
        h.ctl.stop()
        code = h.cmd.stop()
        h.ex.shutdown()
        h.node.destroy_node()
        rclpy.try_shutdown(context=h.ctx)
    assert code == 0


def test_stale_timer_quiet_while_samples_flow_then_fires(tmp_path):
    """The controller's retriggerable stale-data timer: restarted by every valid sample,
    no false stale alarm while samples come every h (3 s of samples with h = 0.2 s,
    many times its period of stale_periods * h + h/2 = 0.7 s), and once they stop the
    node goes to safe_hold with the sensor-failure alarm by itself (a timer that never
    fires fails the second half).

    No /clock here: the node clock is the system clock, so the samples carry
    system-time stamps, one h apart."""
    import time
    did = fresh_domain_id()
    h = 0.2
    ctl = NodeProcess('skintrace_control', 'ladrc_controller', ros_env(did), tmp_path,
                      params={'sample_period_s': h, 'applied_power_timeout_s': 0.0})
    # the controller acts only with its commander matched both ways (start protocol)
    cmd = NodeProcess('skintrace_control', 'frequency_commander', ros_env(did), tmp_path,
                      params={'sample_period_s': h})
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=did)
    node = rclpy.create_node('stale_tester', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    states = []
    node.create_subscription(ControllerState, '/ladrc_controller/state', states.append,
                             STATE_QOS)
    pub = node.create_publisher(Temperature, '/pipe/temperature', qos_profile_sensor_data)
    spin = lambda: ex.spin_once(0.01)  # noqa: E731
    try:
        wait_for(lambda: pub.get_subscription_count() >= 1 and
                 node.count_publishers('/ladrc_controller/state') >= 1 and
                 node.count_publishers('/heating/frequency') >= 1, 30.0, spin=spin,
                 what='the controller and the commander to be discovered')
        # the start protocol: samples before the controller's own matching with the
        # commander finished are not acted on (mode wait_link); pace until one is
        next_due = time.monotonic()
        deadline = time.monotonic() + 30.0
        while not any(s.mode == 'run' for s in states) and time.monotonic() < deadline:
            if time.monotonic() >= next_due:
                msg = Temperature()
                msg.header.stamp = ns_to_time(time.time_ns())
                msg.temperature = 70.0
                pub.publish(msg)
                next_due += h
            spin()
        n_wait = len(states)
        t_end = time.monotonic() + 3.0
        next_due = time.monotonic()
        sent = []
        while time.monotonic() < t_end:   # pacing a sensor, not waiting for a condition
            if time.monotonic() >= next_due:
                msg = Temperature()
                msg.header.stamp = ns_to_time(time.time_ns())
                msg.temperature = 70.0
                pub.publish(msg)
                sent.append(time_to_ns(msg.header.stamp))
                next_due += h
            spin()
        # a controller that waited long for its first sample (a loaded machine) has
        # rightly reported the silent sensor as stale before it: those notices are
        # stamped before the first sample and are not "while samples flow"
        since_first = lambda: [s for s in states[n_wait:]  # noqa: E731
                               if time_to_ns(s.header.stamp) >= sent[0]]
        wait_for(lambda: len(since_first()) >= len(sent) - 2, 10.0, spin=spin,
                 what='the answers to the samples')
        # (the states' transient-local history also brings the start-up's init state; the
        # answers to the start-up's last samples can arrive after n_wait was taken: seen
        # under load, a 'run' state stamped before sent[0])
        before = [s for s in states[:n_wait] + [s for s in states[n_wait:]
                                                if time_to_ns(s.header.stamp) < sent[0]]
                  if s.mode not in ('wait_link', 'run', 'init')]
        assert all(s.mode == 'safe_hold' and s.alarm_sensor_failure for s in before), before
        flowing = since_first()
        assert len(flowing) >= 10
        assert {s.mode for s in flowing} == {'run'}, [s.mode for s in flowing]
        assert not any(s.alarm_sensor_failure for s in flowing)
        # samples stop: the timer fires and the node says so on ~/state
        seen = len(states)
        wait_for(lambda: any(s.mode == 'safe_hold' and s.alarm_sensor_failure
                             for s in states[seen:]), 15.0, spin=spin,
                 what='safe_hold on stale data')
        assert ctl.poll() is None
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        code = ctl.stop()
        cmd.stop()
    assert code == 0, ctl.output()[-2000:]


FAULTS = ['sensor_nan@100:30', 'link_cut@200:60', 'over_temperature@330:10']


def test_fault_scenario_graph_gives_the_in_process_mode_sequence(tmp_path):
    """`simulate --fault` and the graph agree: the same faults, played to live
    controller and commander nodes, give the same mode changes (mode, sample time)
    and the same trip count as `closed_loop.simulate` with those faults, and the
    same temperatures and frequencies to 1e-9.

    What is real and what is played: ladrc_controller and frequency_commander are
    node processes (use_sim_time); the test is the plant and the sensor link. It
    steps the one plant model (PlantSimulator) lockstep, publishes /clock = t_k,
    passes each reading through the same FaultInjector as `simulate` and, unless
    the link is cut, publishes it. It applies the command stamped t_k that answers
    the sample (frame_id 'pipe'); during a cut it applies the command answering the
    controller's safe-mode notice stamped t_k when the in-process run has one there,
    else 0 Hz (no command: the converter's own safe state), as `simulate` does. The
    wall-clock stale check is off (stale_wall_s 0): it has no in-process twin.
    """
    from skintrace_control.closed_loop import build, simulate
    from skintrace_plant.faults import FaultInjector
    from skintrace_plant.simulator import PlantConfig, PlantSimulator
    from rosgraph_msgs.msg import Clock as ClockMsg
    from skintrace_infra.qos import CLOCK_QOS

    pc = PlantConfig()
    duration_s = 400.0
    ref = simulate(pc, *build('ladrc', 'robust', pc), 80.0, duration_s, faults=FAULTS,
                   supervision='node')
    assert [c['mode'] for c in ref.mode_changes] == ['run', 'safe_hold', 'run', 'safe_hold',
                                                     'run', 'tripped']
    did = fresh_domain_id()
    env = ros_env(did)
    ctl = NodeProcess('skintrace_control', 'ladrc_controller', env, tmp_path,
                      params={'use_sim_time': True, 'stale_wall_s': 0.0})
    cmd = NodeProcess('skintrace_control', 'frequency_commander', env, tmp_path,
                      params={'use_sim_time': True})
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=did)
    node = rclpy.create_node('fault_plant', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    states, freqs = [], []     # in arrival order
    node.create_subscription(ControllerState, '/ladrc_controller/state', states.append,
                             STATE_QOS)
    node.create_subscription(FrequencyCommand, '/heating/frequency', freqs.append, STATE_QOS)
    clock_pub = node.create_publisher(ClockMsg, '/clock', CLOCK_QOS)
    temp_pub = node.create_publisher(Temperature, '/pipe/temperature', qos_profile_sensor_data)
    spin = lambda: ex.spin_once(0.01)  # noqa: E731

    def command_for(stamp, answer):
        """The non-watchdog command stamped ``stamp`` answering a sample (answer) or
        a notice (not answer)."""
        for f in freqs:
            if (time_to_ns(f.header.stamp) == stamp and not f.watchdog
                    and (f.header.frame_id == 'pipe') == answer):
                return f
        return None

    try:
        wait_for(lambda: (temp_pub.get_subscription_count() >= 1
                          and clock_pub.get_subscription_count() >= 2
                          and node.count_publishers('/heating/frequency') >= 1
                          and node.count_publishers('/ladrc_controller/state') >= 1),
                 30.0, spin=spin, what='controller and commander to be discovered')
        sim = PlantSimulator(pc)
        inject = FaultInjector(FAULTS, over_temperature_c=110.0 + 5.0)
        true_c, freq_hz = [], []
        for k in range(len(ref)):
            stamp = k * H_NS
            clock_pub.publish(ClockMsg(clock=ns_to_time(stamp)))
            true_c.append(sim.true_temperature_c())
            delivered, value = inject.sensor(sim.time_s, sim.measurement())
            assert delivered == bool(ref.delivered[k])
            if delivered:
                msg = Temperature()
                msg.header.stamp = ns_to_time(stamp)
                msg.header.frame_id = 'pipe'
                msg.temperature = float(value)
                sent = [0]

                def answered():
                    if command_for(stamp, True) is not None:
                        return True
                    sent[0] += 1
                    if sent[0] % 25 == 1:    # best effort: re-sent until answered
                        temp_pub.publish(msg)
                    return False
                wait_for(answered, 30.0, spin=spin, what=f'the answer to sample {k}')
                f = command_for(stamp, True).frequency_hz
            elif math.isfinite(ref.power_request_w[k]):
                # the in-process loop sent a safe-mode notice here: so must the node
                wait_for(lambda: command_for(stamp, False) is not None, 30.0, spin=spin,
                         what=f'the safe-mode notice at t = {stamp * 1e-9:g} s')
                f = command_for(stamp, False).frequency_hz
            else:
                f = 0.0
            freq_hz.append(f)
            sim.step(f)
        wait_for(lambda: any(time_to_ns(s.header.stamp) == (len(ref) - 1) * H_NS
                             for s in states), 20.0, spin=spin, what='the last state')
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        codes = (ctl.stop(), cmd.stop())
    log = open(ctl.log_path, encoding='utf-8', errors='replace').read()
    assert codes == (0, 0), (log[-3000:], open(cmd.log_path).read()[-2000:])
    # the mode sequence the graph went through, in the order the states arrived
    seq = []
    for s in states:
        if s.mode == 'wait_link' and not seq:
            continue    # before its link is matched (the in-process loop has no link)
        if not seq or seq[-1][1] != s.mode:
            seq.append((time_to_ns(s.header.stamp) * 1e-9, s.mode))
    assert seq == [(c['t_s'], c['mode']) for c in ref.mode_changes], (seq, ref.mode_changes)
    trips = [s for s in states if s.mode == 'tripped']
    assert trips and all(s.trip_temperature_c == 115.0 and '115' in s.trip_cause for s in trips)
    assert ref.trips == 1
    np.testing.assert_allclose(true_c, ref.true_c, rtol=0, atol=1e-9)
    np.testing.assert_allclose(freq_hz, ref.frequency_hz, rtol=0, atol=1e-9)
    # every edge is in the controller's log once, unthrottled, with its value
    assert log.count('[ladrc_controller]: over-temperature TRIP: 115 >= 110 degC') == 1, log[-3000:]
    assert log.count('mode run -> safe_hold') == 2 and log.count('mode safe_hold -> run') == 2
