"""Parameters of ``foxglove_bridge``, declared once (pure, no rclpy)."""

from skintrace_infra.params import NodeSchema, ParamSpec

#: Topics shown by default (relative names resolve in the bridge's namespace).
DEFAULT_TOPICS = ('pipe/temperature', 'heating/power', 'heating/frequency',
                  'ladrc_controller/state', 'pipe/state')

FOXGLOVE_BRIDGE = NodeSchema('foxglove_bridge', 'foxglove_bridge', (
    ParamSpec('host', 'str', '127.0.0.1',
              'Address the WebSocket server binds to (loopback by default)', read_only=True),
    ParamSpec('port', 'int', 8765, 'WebSocket port (0: any free port, logged at start)', 'port',
              0, 65535, read_only=True),
    ParamSpec('topics', 'str[]', list(DEFAULT_TOPICS),
              'Topics to show (relative names resolve in the namespace)', read_only=True),
), summary='Live Foxglove WebSocket view of one circuit (needs foxglove-sdk).')
