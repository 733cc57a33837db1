"""Parameters of ``bag_recorder`` and ``bag_player``, declared once.

Pure (no rclpy): the nodes declare from :data:`BAG_RECORDER` and
:data:`BAG_PLAYER`; the docs generator reads them.
"""

from skintrace_infra.params import NodeSchema, ParamSpec

from .bag.writer import DEFAULT_CHUNK_SIZE

#: The skintrace graph: topic (relative names resolve in the recorder's namespace)
#: -> (type, the QoS its publisher uses by convention, or None: wait for the graph).
GRAPH_TOPICS = {
    '/clock': ('rosgraph_msgs/msg/Clock', None),
    'pipe/temperature': ('sensor_msgs/msg/Temperature', 'best_effort'),
    'pipe/state': ('skintrace_msgs/msg/PlantState', 'reliable'),
    'pipe/flow': ('skintrace_msgs/msg/FlowMeasurement', 'reliable'),
    'heating/power': ('skintrace_msgs/msg/HeatingPower', 'reliable'),
    'heating/frequency': ('skintrace_msgs/msg/FrequencyCommand', 'reliable'),
    'heating/applied': ('skintrace_msgs/msg/AppliedHeating', 'reliable'),
    'ladrc_controller/state': ('skintrace_msgs/msg/ControllerState', 'reliable'),
}
#: Times that can pace the player.
PACE_BY = ('log_time', 'header_stamp')

QOS_DEPTH = ParamSpec(
    'qos_depth', 'int', 1000, 'History depth (keep_last) of each subscription: how many '
    'messages may wait for the recorder before the oldest is dropped', 'messages', 1, 100000,
    read_only=True)

BAG_RECORDER = NodeSchema('bag_recorder', 'bag_recorder', (
    ParamSpec('output_dir', 'str', '',
              "Bag directory to create (must not exist or be empty); '' = "
              'rosbag2_YYYY_MM_DD-HH_MM_SS in the working directory', read_only=True),
    ParamSpec('topics', 'str[]', list(GRAPH_TOPICS),
              "Topics to record (relative names resolve in this node's namespace); an empty "
              'list records every topic of the graph except /rosout and /parameter_events',
              read_only=True),
    ParamSpec('chunk_size_bytes', 'int', DEFAULT_CHUNK_SIZE,
              'MCAP chunk size: a chunk is written to disk when its uncompressed size reaches '
              'this (rosbag2 default 768 KiB); bounds what a SIGKILL can lose', 'bytes',
              64, 2**31 - 1, read_only=True),
    ParamSpec('flush_interval_s', 'float', 1.0,
              'Write the chunk in progress (and metadata.yaml) at least this often (wall '
              'time); bounds what a SIGKILL can lose in time. 0 = only when a chunk is full',
              's', 0.0, 3600.0, read_only=True),
    QOS_DEPTH,
    ParamSpec('discovery_period_s', 'float', 0.1,
              'How often the graph is polled for publishers of the topics (wall time)', 's',
              0.01, 60.0, read_only=True),
    ParamSpec('if_exists', 'str', 'fail',
              "When output_dir exists and is not empty: 'fail' (exit 2) or 'next': record "
              'into the first free output_dir.1, .2, ... (what a respawned recorder does: its '
              'first bag stays as the killed process left it)', read_only=True,
              choices=('fail', 'next')),
    ParamSpec('subscribe_last', 'str', '',
              "A recorded topic subscribed to only once every other recorded graph topic has "
              "a matched publisher (or hold_timeout_s passed): a plant that waits for its "
              "temperature readers (min_temperature_subscribers) then starts only when the bag "
              "can hold every topic from its first sample. '' = subscribe to all at once",
              read_only=True),
    ParamSpec('hold_timeout_s', 'float', 10.0,
              'Longest wait (wall time) for subscribe_last before it is subscribed anyway, '
              'with a warning naming the topics not matched', 's', 0.0, 3600.0,
              read_only=True),
), summary='Records topics into a rosbag2 MCAP bag (no rosbag2 needed).')

BAG_PLAYER = NodeSchema('bag_player', 'bag_player', (
    ParamSpec('input_dir', 'str', '',
              'Bag to play: a bag directory (metadata.yaml + .mcap) or a .mcap file '
              '(required)', read_only=True),
    ParamSpec('rate', 'float', 1.0, 'Playback speed factor (2.0 = twice as fast as recorded)',
              '', 0.01, 1000.0, read_only=True),
    ParamSpec('topics', 'str[]', None,
              'Topics to play (names as recorded); not set = every topic in the bag',
              read_only=True, default_doc='not set (every topic)'),
    ParamSpec('circuit', 'str', '',
              "The circuit (namespace, e.g. circuit_2) of a multi-circuit run's bag: every "
              "entry of topics is played from under /<circuit> (the recorded names); '' = "
              'the names as given', read_only=True),
    ParamSpec('loop', 'bool', False, 'Start again at the end of the bag', read_only=True),
    ParamSpec('publish_clock', 'bool', True,
              'Publish /clock from the bag log times (the player is the time source; a '
              'recorded /clock is then not replayed)', read_only=True),
    ParamSpec('clock_rate_hz', 'float', 20.0,
              'How often /clock is published between messages (wall time)', 'Hz', 0.1, 1000.0,
              read_only=True),
    ParamSpec('wait_for_subscribers_s', 'float', 3.0,
              'Before the first message, wait until every played topic has a matched '
              'subscriber, at most this long (wall time); messages published before discovery '
              'completes are lost', 's', 0.0, 3600.0, read_only=True),
    ParamSpec('min_subscribers', 'int', 1,
              'Subscribers every played topic needs before the first message (e.g. 2 for a '
              'what-if controller and a recorder)', 'subscribers', 0, 1000, read_only=True),
    ParamSpec('start_delay_s', 'float', 0.0,
              'Further wall time to wait before the first message', 's', 0.0, 3600.0,
              read_only=True),
    ParamSpec('pace_by', 'str', 'log_time',
              "Time that paces playback and drives /clock: 'log_time' (when the recorder took "
              "the message) or 'header_stamp' (the message's own header.stamp; every played "
              'topic must have a std_msgs/Header first)', choices=PACE_BY, read_only=True),
    QOS_DEPTH.but(default=100, description='History depth (keep_last) of each publisher'),
), summary='Replays a rosbag2 MCAP bag, paced by log time or header stamp.')
