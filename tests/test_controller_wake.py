"""The controller wakes only when something happens (no 20 Hz wall poll).

One ``ladrc_controller`` node in-process (its own domain) beside a peer node that plays
the commander (takes heating/power, echoes heating/frequency) and the sensor; both spun
by the project's executor (:class:`skintrace_infra.executor.SampleExecutor`), which
serves the matched events in every wait.

- The link's state follows the matched events alone: the controller's wall timer is
  never armed while it waits, idles or loses its commander (before, a 20 Hz timer
  re-read the counts), and the link is ready and then lost when the peer's endpoints
  come and go.
- The wall deadlines are armed per need: a sample that waits for the previous one's
  applied power is answered at its timeout (never before it: a lower bound in wall
  time, not a speed claim), and the wall-clock stale check fires stale_wall_s after
  the last sample; between them the timer is cancelled.
"""

import time

import pytest

rclpy = pytest.importorskip('rclpy', reason='rclpy (ROS 2) is not installed: the '
                                            'controller wake-up test is NOT RUN')

from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import qos_profile_sensor_data  # noqa: E402
from sensor_msgs.msg import Temperature  # noqa: E402
from skintrace_control.controller_node import HeatingController  # noqa: E402
from skintrace_infra.executor import SampleExecutor  # noqa: E402
from skintrace_infra.qos import COMMAND_PUB_QOS, LATEST_QOS, STATE_QOS  # noqa: E402
from skintrace_infra.stamps import ns_to_time, time_to_ns  # noqa: E402
from skintrace_msgs.msg import (AppliedHeating, ControllerState, FrequencyCommand,  # noqa: E402
                                HeatingPower)

from rosgraph import fresh_domain_id, wait_for  # noqa: E402

pytestmark = [pytest.mark.ros]
H_NS = 10_000_000_000
TIMEOUT_S, STALE_S = 0.5, 1.5


@pytest.fixture
def graph():
    yield from make_graph('commander')


@pytest.fixture
def auto_graph():
    yield from make_graph('auto')


def make_graph(source):
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=fresh_domain_id())
    ctl = HeatingController(context=ctx, parameter_overrides=[
        Parameter('converter_feedback', value=source),
        Parameter('applied_power_timeout_s', value=TIMEOUT_S),
        Parameter('stale_wall_s', value=STALE_S)])
    peer = rclpy.create_node('peer', context=ctx)
    ex = SampleExecutor(context=ctx)
    ex.add_node(ctl)
    ex.add_node(peer)
    calls = []
    wall_cb = ctl._on_wall_deadline
    ctl.timer.callback = lambda: (calls.append(time.monotonic()), wall_cb())
    g = type('G', (), {})()
    g.ctl, g.peer, g.ex, g.calls = ctl, peer, ex, calls
    g.powers, g.states = {}, []
    g.spin = lambda: ex.spin_once(0.02)
    peer.create_subscription(ControllerState, '/ladrc_controller/state', g.states.append,
                             STATE_QOS)
    g.temp = peer.create_publisher(Temperature, 'pipe/temperature', qos_profile_sensor_data)
    try:
        yield g
    finally:
        ex.shutdown()
        peer.destroy_node()
        ctl.destroy_node()
        rclpy.try_shutdown(context=ctx)


def commander(g):
    """The peer's commander endpoints (heating/power in, heating/frequency out)."""
    got = lambda m: g.powers.setdefault(time_to_ns(m.header.stamp), (time.monotonic(), m))  # noqa: E731
    return (g.peer.create_subscription(HeatingPower, 'heating/power', got, LATEST_QOS),
            g.peer.create_publisher(FrequencyCommand, 'heating/frequency', COMMAND_PUB_QOS))


def sample(g, k, temperature_c):
    msg = Temperature()
    msg.header.stamp = ns_to_time(k * H_NS)
    msg.temperature = float(temperature_c)
    g.temp.publish(msg)
    return time.monotonic()


def idle(g, seconds):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        g.spin()


def test_link_follows_matched_events_without_a_timer(graph):
    g = graph
    idle(g, 0.3)
    assert not g.ctl.link.ready and g.ctl.timer.is_canceled()
    sub, pub = commander(g)
    wait_for(lambda: g.ctl.link.ready, 30.0, spin=g.spin,
             what='the link to become ready from the matched events')
    idle(g, 0.5)
    assert g.ctl.timer.is_canceled() and g.calls == []   # ready and idle: nothing armed
    g.peer.destroy_subscription(sub)                     # the commander stops listening
    wait_for(lambda: not g.ctl.link.ready, 30.0, spin=g.spin,
             what='the link to be lost from the unmatched event')
    assert 'heating/power matched' in g.ctl.link.why_waiting()
    assert g.ctl.timer.is_canceled() and g.calls == []


def test_a_first_report_between_matched_events_is_a_ready_edge(auto_graph):
    """converter_feedback auto with a converter: the link's last condition, the
    converter's first report, comes between matched events; its edge is taken at the
    report (logged; a later loss is a 'lost' edge and a restart), not left pending."""
    g = auto_graph
    sub, echo = commander(g)
    conv = g.peer.create_publisher(AppliedHeating, 'heating/applied', COMMAND_PUB_QOS)
    wait_for(lambda: g.ctl.link.converter_publishers == 1 and g.ctl.link.power_subscribers == 1
             and g.ctl.link.echo_publishers == 1, 30.0, spin=g.spin,
             what='the converter and the commander matched')
    assert not g.ctl.link.ready and 'first' in g.ctl.link.why_waiting()
    rep = AppliedHeating()
    rep.header.stamp = ns_to_time(0)   # the converter's idle state (sample_period_s 0)
    conv.publish(rep)
    wait_for(lambda: g.ctl.link.ready, 30.0, spin=g.spin, what='the link ready at the report')
    idle(g, 0.2)
    assert not g.ctl.link.edge_pending and g.ctl.link.using_converter
    g.peer.destroy_subscription(sub)
    wait_for(lambda: not g.ctl.link.ready, 30.0, spin=g.spin, what='the link lost')
    assert g.ctl.link.lost_count == 1 and g.ctl.timer.is_canceled() and g.calls == []


def test_wall_deadlines_armed_per_need(graph):
    g = graph
    sub, echo = commander(g)
    wait_for(lambda: g.ctl.link.ready, 30.0, spin=g.spin, what='the link')
    sample(g, 0, 40.0)
    wait_for(lambda: 0 in g.powers, 30.0, spin=g.spin, what='the answer to sample 0')
    # no echo of sample 0: sample 1 waits for it, at most applied_power_timeout_s
    t1 = sample(g, 1, 41.0)
    wait_for(lambda: g.ctl.core.loop.buffered == 1, 30.0, spin=g.spin, what='sample 1 buffered')
    assert not g.ctl.timer.is_canceled()
    wait_for(lambda: H_NS in g.powers, 30.0, spin=g.spin, what='the answer to sample 1')
    answered = g.powers[H_NS][0]
    assert answered - t1 >= TIMEOUT_S, 'answered before its applied-power timeout'
    # echo sample 1 (nothing waits); then no sample: the wall-clock stale notice comes
    # STALE_S after the last one, from the same timer
    fc = FrequencyCommand()
    fc.header.stamp = ns_to_time(H_NS)
    fc.expected_power_w = g.powers[H_NS][1].power_w
    fc.requested_power_w = g.powers[H_NS][1].power_w
    echo.publish(fc)
    wait_for(lambda: any('wall time' in s.mode_reason for s in g.states), 30.0, spin=g.spin,
             what='the wall-clock stale notice')
    stale = time.monotonic()
    assert stale - t1 >= STALE_S
    # every wall-timer call was at a deadline: the applied timeout and the stale notice
    # (and at most one repetition of the notice per STALE_S since then), not 20 per second
    assert 2 <= len(g.calls) <= 2 + (time.monotonic() - t1) / STALE_S, g.calls
    assert g.calls[0] - t1 >= TIMEOUT_S


def test_diagnostics_republish_only_while_someone_listens(graph):
    """/diagnostics: the 1 s republish runs while the topic has a subscriber; one that
    matches gets the present status at once (it used to wait for the next republish)."""
    from diagnostic_msgs.msg import DiagnosticArray
    from skintrace_infra.diagnostics_ros import DIAGNOSTICS_QOS
    g = graph
    diag = g.ctl.diagnostics
    idle(g, 0.3)
    assert diag._timer.is_canceled() and diag.published == 0
    sub, echo = commander(g)
    wait_for(lambda: g.ctl.link.ready, 30.0, spin=g.spin, what='the link')
    sample(g, 0, 40.0)
    wait_for(lambda: diag.last is not None, 30.0, spin=g.spin, what='a status')
    seen = []
    listener = g.peer.create_subscription(DiagnosticArray, '/diagnostics', seen.append,
                                          DIAGNOSTICS_QOS)
    wait_for(lambda: seen, 30.0, spin=g.spin, what='the status on /diagnostics')
    assert not diag._timer.is_canceled()
    n = len(seen)
    wait_for(lambda: len(seen) > n, 30.0, spin=g.spin, what='the 1 s republish')
    g.peer.destroy_subscription(listener)
    wait_for(lambda: diag._timer.is_canceled(), 30.0, spin=g.spin,
             what='the republish to stop with nobody listening')
