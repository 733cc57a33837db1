"""Publishing :class:`skintrace_infra.diagnostics.Status` on ``/diagnostics``.

:class:`DiagnosticsPublisher` is the small hook a node adds: it calls
:meth:`~DiagnosticsPublisher.update` with its present status whenever its
state changes (cheap: nothing is published unless the level or the message
changed), and a wall-clock timer republishes the newest status every
``period_s`` (1 s, diagnostic_updater's default rate), so a monitor that
connects late, or a status that stays the same, is still seen. A change is the
level or the message's words (:attr:`~.diagnostics.Status.key`): new numbers in
the same condition wait for the republish. The topic is
absolute (``/diagnostics``) like diagnostic_updater's, whatever the node's
namespace: the status name carries the node and the circuit.
"""

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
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
        self._pub = node.create_publisher(DiagnosticArray, '/diagnostics', DIAGNOSTICS_QOS)
        self._last_key = None
        self.last = None
        self.published = 0
        self._timer = node.create_timer(period_s, self._republish,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))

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
