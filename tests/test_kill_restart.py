"""SIGKILL the controller mid-run (real-time mode, 20x): the commander sets
f = 0 within 2 sample periods of the last power request; a restarted
controller picks the loop up and it settles at 80 C again; the temperature
never reaches the trip limit; the recorder keeps recording throughout."""

import signal

import pytest

rclpy = pytest.importorskip('rclpy')

from skintrace_bringup.bag.reader import read_info  # noqa: E402
from skintrace_bringup.graph import circuit_expectations  # noqa: E402
from skintrace_bringup.graph_session import GraphSession  # noqa: E402
from skintrace_bringup.launch_file import load, resolve_launch_path  # noqa: E402
from skintrace_msgs.msg import FrequencyCommand, HeatingPower, PlantState  # noqa: E402
from skintrace_bringup.graph import STATE_READER_QOS as STATE_QOS  # noqa: E402  (every sample)
from skintrace_infra.stamps import time_to_ns  # noqa: E402

from rosgraph import fresh_domain_id, ros_env, wait_for  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.graph, pytest.mark.slow]
H_NS = 10_000_000_000
TRIP_C = 110.0


def test_sigkill_controller_watchdog_then_restart_settles(tmp_path):
    did = fresh_domain_id()
    bag = tmp_path / 'bag'
    specs, _ = load(resolve_launch_path('paper.launch.yaml'),
                    {'duration_s': '0.0', 'mode': 'realtime', 'real_time_factor': '20.0',
                     'start_paused': 'true', 'record': 'true', 'record_dir': str(bag)})
    mine = ('pipe/state', 'heating/power', 'heating/frequency')   # this test's readers
    expect = {t: (p, s + (t in mine)) for t, (p, s) in circuit_expectations(recording=True).items()
              if t != 'pipe/temperature'}
    session = GraphSession(specs, [{'namespace': '', 'recording': True}], str(tmp_path / 'logs'),
                           env=ros_env(did), domain_id=did, expectations=expect)
    states, powers, freqs = {}, {}, []
    with session:
        node, ex = session.monitor.node, session.monitor.ex
        node.create_subscription(PlantState, '/pipe/state',
                                 lambda m: states.__setitem__(m.step, m), STATE_QOS)
        node.create_subscription(HeatingPower, '/heating/power',
                                 lambda m: powers.__setitem__(time_to_ns(m.header.stamp), m),
                                 STATE_QOS)
        node.create_subscription(FrequencyCommand, '/heating/frequency', freqs.append, STATE_QOS)
        spin = lambda: ex.spin_once(0.02)  # noqa: E731
        session.wait_ready(60.0)
        session.release()
        near = lambda: states and abs(states[max(states)].true_temperature_c - 80.0) <= 1.6  # noqa: E731
        wait_for(near, 120.0, spin=spin, what='the loop to reach 80 C within 2 %')
        group = session.group
        ctl = group.find('ladrc_controller')
        group.kill(ctl, signal.SIGKILL)
        wait_for(lambda: any(f.watchdog and f.frequency_hz == 0.0 for f in freqs), 30.0,
                 spin=spin, what='the commander watchdog to command 0 Hz')
        # the last request the commander received, from its own answers (stamped with
        # the request): a request published at the moment of the kill may reach the
        # commander and not this observer (seen: power 190 answered, never observed)
        last_request_ns = max(time_to_ns(f.header.stamp) for f in freqs if not f.watchdog)
        zero = next(f for f in freqs if f.watchdog and f.frequency_hz == 0.0)
        assert time_to_ns(zero.header.stamp) - last_request_ns <= 2 * H_NS
        # the plant applies 0 Hz: it cools; then the controller is started again
        k_kill = max(states)
        wait_for(lambda: any(states[k].frequency_hz == 0.0 for k in states if k > k_kill), 30.0,
                 spin=spin, what='the plant to apply 0 Hz')
        group.restart(ctl)
        k_restart = max(states)
        wait_for(lambda: max(states) > k_restart + 20 and near(), 180.0, spin=spin,
                 what='the restarted loop to settle at 80 C within 2 %')
    codes = session.codes
    assert max(s.true_temperature_c for s in states.values()) < TRIP_C
    assert ctl.history == [-signal.SIGKILL] and ctl.restarts == 1
    # every node, the restarted controller included, stopped cleanly
    assert codes == {'pipe_plant': 0, 'ladrc_controller': 0, 'frequency_commander': 0,
                     'temperature_limiter': 0, 'bag_recorder': 0}, codes
    # the recorder kept recording across the kill and the restart
    info = read_info(str(bag))
    n_states = info.topics['/pipe/state'].count
    assert n_states >= max(states) - 5, (n_states, max(states))
    assert info.topics['/heating/power'].count >= len(powers) - 5
