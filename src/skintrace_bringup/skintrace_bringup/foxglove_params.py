"""Parameters of ``foxglove_bridge``, declared once (pure, no rclpy)."""

from skintrace_infra.params import NodeSchema, ParamSpec

#: Topics shown once they have a publisher (relative names resolve in the bridge's
#: namespace; ``/clock`` is the time source, ``heating/applied`` and ``/diagnostics``
#: appear when something publishes them).
DEFAULT_TOPICS = ('pipe/temperature', 'heating/power', 'heating/frequency',
                  'ladrc_controller/state', 'pipe/state', 'heating/applied', '/clock',
                  '/diagnostics', '/rosout')
#: Services a viewer may call once they exist.
DEFAULT_SERVICES = ('ladrc_controller/reset_trip',)

FOXGLOVE_BRIDGE = NodeSchema('foxglove_bridge', 'foxglove_bridge', (
    ParamSpec('host', 'str', '127.0.0.1',
              'Address the WebSocket server binds to (loopback by default)', read_only=True),
    ParamSpec('port', 'int', 8765, 'WebSocket port (0: any free port, logged at start)', 'port',
              0, 65535, read_only=True),
    ParamSpec('topics', 'str[]', list(DEFAULT_TOPICS),
              'Topics to show once they have a publisher (relative names resolve in the '
              'namespace)', read_only=True),
    ParamSpec('services', 'str[]', list(DEFAULT_SERVICES),
              'Services the viewer may call once they exist (relative names resolve in the '
              'namespace)', read_only=True),
    ParamSpec('discovery_period_s', 'float', 1.0,
              'Period of the graph scan for new topics, services and nodes', 's', 0.05, 60.0,
              read_only=True),
    ParamSpec('request_timeout_s', 'float', 3.0,
              'Deadline of the parameter and service calls made for a viewer', 's', 0.1, 60.0,
              read_only=True),
    ParamSpec('shutdown_timeout_s', 'float', 1.5,
              'Deadline for closing the viewer connections (close frame, code 1000) at exit',
              's', 0.1, 10.0, read_only=True),
), summary='Live view and tuning of one circuit from the Foxglove app or Lichtblick '
           '(Foxglove WebSocket protocol, subprotocols foxglove.websocket.v1 and '
           'foxglove.sdk.v1; needs websockets).')
