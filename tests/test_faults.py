"""Faults at the controller, against live nodes (separate processes): bad
measurements put it in a named safe mode with an alarm and it recovers by
itself; an over-temperature trip latches f = 0 until ~/reset_trip accepts;
nothing crashes; the commander's watchdog sets f = 0 when requests stop."""

import math
import signal

import pytest

rclpy = pytest.importorskip('rclpy')

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import qos_profile_sensor_data  # noqa: E402
from sensor_msgs.msg import Temperature  # noqa: E402
from skintrace_msgs.msg import ControllerState, FrequencyCommand, HeatingPower  # noqa: E402
from skintrace_msgs.srv import ResetTrip  # noqa: E402
from skintrace_infra.qos import COMMAND_QOS, STATE_QOS  # noqa: E402
from skintrace_infra.stamps import ns_to_time, time_to_ns  # noqa: E402

from rosgraph import NodeProcess, fresh_domain_id, ros_env, wait_for  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.graph]
H_NS = 10_000_000_000


class Harness:
    """Controller + commander as processes; the test plays the sensor."""

    def __init__(self, tmp_path, controller_params=None):
        self.did = fresh_domain_id()
        env = ros_env(self.did)
        self.ctl = NodeProcess('skintrace_control', 'ladrc_controller', env, tmp_path,
                               params=dict(applied_power_timeout_s=1.0, **(controller_params or {})))
        self.cmd = NodeProcess('skintrace_control', 'frequency_commander', env, tmp_path)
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
        wait_for(lambda: (self.node.count_subscribers('/pipe/temperature') >= 1 and
                          self.node.count_publishers('/heating/frequency') >= 1 and
                          self.node.count_publishers('/heating/power') >= 1),
                 30.0, spin=self.spin, what='controller and commander to be discovered')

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


@pytest.fixture
def harness(tmp_path):
    h = Harness(tmp_path)
    yield h
    assert h.close() == (0, 0), (h.ctl.output()[-2000:], h.cmd.output()[-2000:])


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


def test_commander_watchdog_zeroes_frequency_when_requests_stop(tmp_path):
    h = Harness(tmp_path)
    try:
        for _ in range(3):
            _, f, _ = h.sample(40.0)
        assert f.frequency_hz > 0.0
        h.ctl.stop(signal.SIGKILL)                  # the controller dies mid-run
        # the commander runs on wall time here (no /clock): 2 periods = 20 s
        wait_for(lambda: any(m.watchdog and m.frequency_hz == 0.0 for m in h.freq.values()),
                 35.0, spin=h.spin, what='the watchdog command f = 0')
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
        sent = 0
        while time.monotonic() < t_end:   # pacing a sensor, not waiting for a condition
            if time.monotonic() >= next_due:
                msg = Temperature()
                msg.header.stamp = ns_to_time(time.time_ns())
                msg.temperature = 70.0
                pub.publish(msg)
                sent += 1
                next_due += h
            spin()
        wait_for(lambda: len(states) >= n_wait + sent - 2, 10.0, spin=spin,
                 what='the answers to the samples')
        flowing = list(states[n_wait:])
        assert len(flowing) >= 10
        assert {s.mode for s in flowing} == {'run'}, [s.mode for s in flowing]
        assert not any(s.alarm_sensor_failure for s in flowing)
        # samples stop: the timer fires and the node says so on ~/state
        wait_for(lambda: any(s.mode == 'safe_hold' and s.alarm_sensor_failure
                             for s in states[len(flowing):]), 15.0, spin=spin,
                 what='safe_hold on stale data')
        assert ctl.poll() is None
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        code = ctl.stop()
        cmd.stop()
    assert code == 0, ctl.output()[-2000:]
