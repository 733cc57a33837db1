"""``foxglove_bridge``: a live Foxglove WebSocket view of one circuit.

Subscribes the circuit's topics (names relative to its namespace, so the same
node works under ``/circuit_<i>``) and logs every message as JSON on a
Foxglove channel of the same name, with the message's header stamp as log time
(sim time, so the Foxglove timeline is the plant's clock). The server is
``foxglove-sdk``'s WebSocket server, bound to ``host`` (loopback by default);
open ``ws://127.0.0.1:<port>`` in Foxglove and use Plot panels on
``/pipe/temperature.temperature``, ``/heating/power.power_w``,
``/heating/frequency.frequency_hz`` and ``/ladrc_controller/state.mode``.

Types are taken from the ROS graph once a topic has a publisher, so nothing is
subscribed before it exists. A message that cannot be converted is counted and
skipped, never fatal. ``foxglove-sdk`` missing: one line on stderr, exit 2
(the shared :func:`skintrace_infra.node_main.run_node` shape).

Sensor topics are read with sensor-data QoS, the rest reliable and volatile
(compatible with the loop's transient-local publishers, without replaying their
history into the view).
"""

import math

from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

from skintrace_infra.node_main import run_node
from skintrace_infra.params import declare_all

from .bag.decode import message_class
from .foxglove_params import DEFAULT_TOPICS, FOXGLOVE_BRIDGE  # noqa: F401

SENSOR_TYPES = ('sensor_msgs/msg/Temperature',)


def to_plain(value):
    """A ROS message (or field value) as JSON-ready Python data.

    Nested messages become dicts (field order kept), sequences lists, bytes a
    list of ints; NaN and infinities become None (JSON has no such numbers).
    """
    if hasattr(value, 'get_fields_and_field_types'):
        return {name: to_plain(getattr(value, name))
                for name in value.get_fields_and_field_types()}
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    if isinstance(value, (list, tuple)) or type(value).__name__ in ('ndarray', 'array'):
        return [to_plain(v) for v in value]
    return value


def stamp_ns(msg):
    """header.stamp [ns] of a message, or None when it has no header."""
    header = getattr(msg, 'header', None)
    if header is None:
        return None
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


class FoxgloveBridge(Node):
    """See the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('foxglove_bridge', **kwargs)
        try:
            import foxglove
        except ImportError as exc:
            raise ValueError(f'foxglove-sdk is not installed ({exc}); pip install foxglove-sdk')
        self._foxglove = foxglove
        v = declare_all(self, FOXGLOVE_BRIDGE)
        host, port, topics = v['host'], v['port'], v['topics']
        self.topics = [self.resolve_topic_name(t) for t in topics if t]
        self.server = foxglove.start_server(name=f'skintrace {self.get_namespace()}',
                                            host=host, port=port)
        self.port = self.server.port
        self.channels = {}
        self.subscriptions_ = {}
        self.logged = 0
        self.skipped = 0
        self._timer = self.create_timer(0.5, self._discover)
        self._discover()
        self.get_logger().info(f'Foxglove WebSocket server on ws://{host}:{self.port} '
                               f'for {", ".join(self.topics)}')

    def _discover(self):
        """Subscribe every wanted topic that has appeared in the graph."""
        pending = [t for t in self.topics if t not in self.subscriptions_]
        if not pending:
            self._timer.cancel()
            return
        known = dict(self.get_topic_names_and_types())
        for topic in pending:
            types = known.get(topic)
            if not types:
                continue
            cls = message_class(types[0])
            if cls is None:
                self.get_logger().warning(f'{topic}: type {types[0]} not installed; not shown')
                self.subscriptions_[topic] = None
                continue
            qos = (qos_profile_sensor_data if types[0] in SENSOR_TYPES
                   else QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
            self.channels[topic] = self._foxglove.Channel(topic)   # JSON, schemaless
            self.subscriptions_[topic] = self.create_subscription(
                cls, topic, lambda m, t=topic: self._on_message(t, m), qos)

    def _on_message(self, topic, msg):
        try:
            data = to_plain(msg)
            t = stamp_ns(msg)
            if t is not None and t >= 0:
                self.channels[topic].log(data, log_time=t)
            else:
                self.channels[topic].log(data)
            self.logged += 1
        except Exception as exc:  # noqa: BLE001 - a view must not take the node down
            self.skipped += 1
            self.get_logger().warning(f'{topic}: message not shown ({exc})',
                                      throttle_duration_sec=10.0)

    def destroy_node(self):
        server = getattr(self, 'server', None)
        if server is not None:
            server.stop()
            self.server = None
        return super().destroy_node()


def main(args=None):
    return run_node(FoxgloveBridge, args, name='foxglove_bridge')


if __name__ == '__main__':
    raise SystemExit(main())
