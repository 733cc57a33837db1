"""Publishing :class:`skintrace_infra.diagnostics.Status` on ``/diagnostics``.

:class:`DiagnosticsPublisher` is the small hook a node adds: it calls
:meth:`~DiagnosticsPublisher.update` with its present status whenever its
state changes (cheap: nothing is published unless the level or the message
changed), and a wall-clock timer republishes the newest status every
``period_s`` (1 s, diagnostic_updater's default rate), so a monitor that
connects late, or a status that stays the same, is still seen. The timer runs
only while ``/diagnostics`` has a subscriber (the publisher's matched events
start and stop it; a subscriber that matches gets the present status at once,
if there is one): with nobody listening a republish reaches no one, and 50
circuits in one process spent 150 executor wake-ups per second on it. A change is the
level or the message's words (:attr:`~.diagnostics.Status.key`): new numbers in
the same condition wait for the republish. The topic is
absolute (``/diagnostics``) like diagnostic_updater's, whatever the node's
namespace: the status name carries the node and the circuit.
"""

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from .diagnostics import circuit_of

#: /diagnostics: reliable, volatile, depth 10 (what diagnostic_aggregator and the
#: ROS tools subscribe with).
DIAGNOSTICS_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                             history=HistoryPolicy.KEEP_LAST,
                             durability=DurabilityPolicy.VOLATILE)


def to_msg(status, stamp):
    """A DiagnosticArray holding ``status`` (a :class:`~.diagnostics.Status`), stamped
    ``stamp`` (builtin_interfaces/Time)."""
    arr = DiagnosticArray()
    arr.header.stamp = stamp
    st = DiagnosticStatus()
    st.level = bytes([int(status.level)])
    st.name = status.name
    st.message = status.message
    st.hardware_id = status.hardware_id
    st.values = [KeyValue(key=str(k), value=str(v)) for k, v in status.values]
    arr.status = [st]
    return arr


class DiagnosticsPublisher:
    """``/diagnostics`` for one node (see the module docstring).

    Parameters
    ----------
    node : rclpy.node.Node
    build : callable () -> Status
        Builds the node's present status (called by :meth:`update` and the timer).
    period_s : float
        Wall-clock republish period [s].
    """

    def __init__(self, node, build, period_s=1.0):
        self._node = node
        self._build = build
        self.circuit = circuit_of(node.get_namespace())
        self._last_key = None
        self.last = None
        self.published = 0
        self._timer = node.create_timer(period_s, self._republish,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME),
                                        autostart=False)
        self._pub = node.create_publisher(
            DiagnosticArray, '/diagnostics', DIAGNOSTICS_QOS,
            event_callbacks=PublisherEventCallbacks(matched=self._on_matched))
        self._on_matched(None)   # a subscriber matched before the callback was in place

    def _on_matched(self, info):
        """A subscriber of /diagnostics matched or left: republish while there is one."""
        listening = self._pub.get_subscription_count() > 0
        if listening and self._timer.is_canceled():
            self._timer.reset()
        elif not listening and not self._timer.is_canceled():
            self._timer.cancel()
        if listening and info is not None and info.current_count_change > 0 \
                and self.last is not None:
            self._republish()   # the new subscriber sees the present status now

    def update(self):
        """Build the status; publish it at once if its level or condition changed."""
        status = self._build()
        self.last = status
        if status.key != self._last_key:
            self._publish(status)

    def _republish(self):
        self.last = self._build()
        self._publish(self.last)

    def _publish(self, status):
        self._last_key = status.key
        self._pub.publish(to_msg(status, self._node.get_clock().now().to_msg()))
        self.published += 1
