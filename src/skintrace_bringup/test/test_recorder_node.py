"""bag_recorder (and bag_player) as real processes.

The test process publishes the graph topics, the recorder runs as its own
process and is stopped with SIGINT (complete bag) or SIGKILL (bag readable up
to its last complete chunk). The bag is read with rosbags (an independent
reader, with the project's one typestore, skintrace_bringup.bag.typestore) and the payloads with
rclpy.serialization.deserialize_message. Every wait has a deadline; each test
has its own ROS_DOMAIN_ID (tests/rosgraph.py's fresh_domain_id, the one allocator)."""

import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
import yaml

rclpy = pytest.importorskip('rclpy')
import rclpy.parameter  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import (DurabilityPolicy, QoSProfile, ReliabilityPolicy,  # noqa: E402
                       qos_profile_sensor_data)
from rclpy.serialization import deserialize_message  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import Temperature  # noqa: E402
from skintrace_msgs.msg import (AppliedHeating, ControllerState, FrequencyCommand,  # noqa: E402
                                HeatingPower, PlantState)

from skintrace_bringup.bag.reader import BagError, open_bag, read_info  # noqa: E402

from rosgraph import fresh_domain_id, wait_for  # noqa: E402  (the one graph-test harness)

pytestmark = [pytest.mark.ros, pytest.mark.graph, pytest.mark.slow]
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
REPO = Path(__file__).resolve().parents[3]
RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
GRAPH = {  # topic -> (class, publisher QoS, expected recorded reliability)
    '/clock': (Clock, QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE), 'reliable'),
    '/pipe/temperature': (Temperature, qos_profile_sensor_data, 'best_effort'),
    '/pipe/state': (PlantState, RELIABLE, 'reliable'),
    '/heating/power': (HeatingPower, RELIABLE, 'reliable'),
    '/heating/frequency': (FrequencyCommand, RELIABLE, 'reliable'),
    '/ladrc_controller/state': (ControllerState, RELIABLE, 'reliable'),
    '/heating/applied': (AppliedHeating, RELIABLE, 'reliable'),
}


def domain_id():
    """The graph harness's one allocator (tests/rosgraph.py, SKINTRACE_TEST_DOMAINS)."""
    return fresh_domain_id()


def executable(name):
    from ament_index_python.packages import get_package_prefix
    path = Path(get_package_prefix('skintrace_bringup')) / 'lib' / 'skintrace_bringup' / name
    if not path.exists():
        pytest.skip(f'{path} not installed (make build)')
    return str(path)


class Proc:
    def __init__(self, exe, params, did, log_path):
        env = dict(os.environ, ROS_DOMAIN_ID=str(did), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
                   PYTHONUNBUFFERED='1')
        args = ['--ros-args']
        for k, v in params.items():
            if isinstance(v, bool):
                v = 'true' if v else 'false'
            elif isinstance(v, list):
                v = '[' + ', '.join(v) + ']'
            args += ['-p', f'{k}:={v}']
        self.log_path = log_path
        self._log = open(log_path, 'wb')
        self.proc = subprocess.Popen([executable(exe)] + args, env=env, stdout=self._log,
                                     stderr=subprocess.STDOUT, start_new_session=True)

    def stop(self, sig=signal.SIGINT, timeout_s=20.0):
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout_s)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(10)
                raise AssertionError(f'did not exit on {sig!r}: {self.log()}')
        self._log.close()
        return self.proc.returncode

    def log(self):
        return Path(self.log_path).read_text(errors='replace')


class Graph:
    """An rclpy context on its own domain in the test process."""

    def __init__(self, did):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=did)
        self.node = rclpy.create_node('recorder_test', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture
def graph():
    g = Graph(domain_id())
    yield g
    g.close()


def flushed_count(bag):
    path = Path(bag) / 'metadata.yaml'
    try:
        return yaml.safe_load(path.read_text())['rosbag2_bagfile_information']['message_count']
    except (OSError, TypeError, KeyError, yaml.YAMLError):
        return -1


def sample(cls, k):
    m = cls()
    if cls is Clock:
        m.clock.sec = 1000 + k
        return m
    m.header.stamp.sec = 1000 + k
    m.header.frame_id = f'k{k}'
    if cls is Temperature:
        m.temperature = 20.0 + 0.25 * k
    elif cls is HeatingPower:
        m.power_w, m.mode, m.limited = 500.0 + k, 'run', k % 2 == 0
    elif cls is FrequencyCommand:
        m.frequency_hz = 40.0 + k
    elif cls is ControllerState:
        m.setpoint_c, m.mode, m.observer_states = 60.0, 'run', [float(k), -1.0]
    elif cls is PlantState:
        m.step, m.true_temperature_c = k, 19.0 + k
    elif cls is AppliedHeating:
        m.step, m.power_w, m.frequency_hz, m.sample_period_s = k, 100.0 * k, 10.0 + k, 10.0
    return m


def rosbags_typestore():
    from skintrace_bringup.bag.typestore import typestore_for
    return typestore_for()


def start_recorder(graph, tmp_path, topics=tuple(GRAPH), **params):
    bag = tmp_path / 'bag'
    params = dict({'output_dir': str(bag), 'chunk_size_bytes': 4096,
                   'flush_interval_s': 0.2, 'topics': list(topics)}, **params)
    rec = Proc('bag_recorder', params, graph_domain(graph), tmp_path / 'recorder.log')
    return rec, bag


def graph_domain(graph):
    return graph.context.get_domain_id()


def wait_subscribed(graph, rec, topics, timeout_s=30.0):
    wait_for(lambda: rec.proc.poll() is not None or all(
        graph.node.count_subscribers(t) >= 1 for t in topics), timeout_s,
        what=f'the recorder to subscribe to {topics}', spin=graph.executor)
    assert rec.proc.poll() is None, rec.log()


# ---------------------------------------------------------------------------
# The handshake: a publisher that sees the recorder's subscription may still
# not be known to the recorder (discovery runs both ways); samples sent in that
# window are lost for it. Warm-up messages are published until one of them is
# in the bag file (read live: the reader takes a file still being written), and
# are left out of every comparison.
WARMUP = 'warmup'


def warmup_msg(cls):
    m = cls()
    if cls is Clock:
        m.clock.sec = 1
    else:
        m.header.frame_id = WARMUP
    return m


def is_warmup(msg):
    return msg.clock.sec == 1 if isinstance(msg, Clock) else msg.header.frame_id == WARMUP


def live(bag, classes):
    """topic -> [(log_time_ns, publish_time_ns, msg)] of what is on disk now."""
    out = {t: [] for t in classes}
    try:
        for m in open_bag(bag).messages(list(classes)):
            out[m.topic].append((m.log_time_ns, m.publish_time_ns,
                                 deserialize_message(m.data, classes[m.topic])))
    except (BagError, OSError):
        pass
    return out


def real(entries):
    return [e for e in entries if not is_warmup(e[-1])]


def warm_up(graph, rec, bag, pubs, timeout_s=60.0):
    """Publish warm-ups on every topic until each has one in the bag."""
    classes = {t: cls for t, (_, cls) in pubs.items()}
    seen = set()
    deadline = time.monotonic() + timeout_s
    while len(seen) < len(pubs):
        if time.monotonic() > deadline or rec.proc.poll() is not None:
            raise AssertionError(f'no warm-up recorded on {sorted(set(pubs) - seen)}: '
                                 + rec.log()[-2000:])
        for t, (pub, cls) in pubs.items():
            if t not in seen:
                pub.publish(warmup_msg(cls))
        for _ in range(5):
            graph.executor.spin_once(timeout_sec=0.01)
        now = live(bag, classes)
        seen |= {t for t, entries in now.items() if entries}


def test_records_the_graph_topics_and_sigint_completes_the_bag(graph, tmp_path):
    pubs = {t: (graph.node.create_publisher(cls, t, q), cls)
            for t, (cls, q, _) in GRAPH.items()}
    classes = {t: cls for t, (cls, _, _) in GRAPH.items()}
    rec, bag = start_recorder(graph, tmp_path)
    wait_subscribed(graph, rec, list(GRAPH))
    warm_up(graph, rec, bag, pubs)
    n = 25
    sent = {t: [] for t in GRAPH}
    for k in range(n):
        for t, (cls, _, _) in GRAPH.items():
            m = sample(cls, k)
            pubs[t][0].publish(m)
            sent[t].append(m)
        graph.executor.spin_once(timeout_sec=0.004)
    wait_for(lambda: all(len(real(v)) >= n for v in live(bag, classes).values()), 60,
             what=lambda: 'every sample on disk: ' + str(
                 {t: len(real(v)) for t, v in live(bag, classes).items()}))
    assert rec.stop(signal.SIGINT) == 0, rec.log()
    assert 'closed' in rec.log()

    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['version'] == 9 and meta['storage_identifier'] == 'mcap'
    topics = {x['topic_metadata']['name']: x for x in meta['topics_with_message_count']}
    assert set(topics) == set(GRAPH)
    counts = {t: len(v) for t, v in live(bag, classes).items()}
    assert {t: x['message_count'] for t, x in topics.items()} == counts
    assert meta['message_count'] == sum(counts.values())

    # independent reader: rosbags, values and QoS
    from rosbags.rosbag2 import Reader
    store = rosbags_typestore()
    got = {t: [] for t in GRAPH}
    with Reader(bag) as r:
        conns = {c.topic: c for c in r.connections}
        for t, (cls, _, rel) in GRAPH.items():
            c = conns[t]
            assert c.msgtype == cls.__module__.split('.')[0] + '/msg/' + cls.__name__
            assert c.ext.offered_qos_profiles[0].reliability.name.lower() == rel
            assert c.digest == store.hash_rihs01(c.msgtype)
        last_log = {}
        for c, log_time, raw in r.messages():
            assert log_time >= last_log.get(c.topic, 0)
            last_log[c.topic] = log_time
            # rclpy decodes the recorded bytes; rosbags agrees on the values
            msg = deserialize_message(raw, classes[c.topic])
            if not is_warmup(msg):
                got[c.topic].append((log_time, msg, store.deserialize_cdr(raw, c.msgtype)))
    for t in GRAPH:
        assert [m for _, m, _ in got[t]] == sent[t], t
    assert [m.power_w for *_, m in got['/heating/power']] == [500.0 + k for k in range(n)]
    assert [m.temperature for *_, m in got['/pipe/temperature']] == \
        [20.0 + 0.25 * k for k in range(n)]
    assert [m.clock.sec for *_, m in got['/clock']] == [1000 + k for k in range(n)]
    assert [list(m.observer_states) for *_, m in got['/ladrc_controller/state']] == \
        [[float(k), -1.0] for k in range(n)]
    # log time is the recorder's clock (system time here), close to now
    assert abs(got['/heating/power'][0][0] - time.time_ns()) < 120e9
    # our reader agrees, and publish_time is the source timestamp (before log_time)
    info = read_info(bag)
    assert not info.truncated and info.message_count == sum(counts.values())
    for m in open_bag(bag).messages(['/heating/power']):
        assert 0 < m.log_time_ns - m.publish_time_ns < 10e9

    # replay it with bag_player into this process: same bytes, /clock from the player
    received = {t: [] for t in GRAPH}
    for t, (cls, q, _) in GRAPH.items():
        graph.node.create_subscription(
            cls, t, lambda msg, t=t: received[t].append(msg),
            QoSProfile(depth=1000, reliability=q.reliability))
    player = Proc('bag_player', {'input_dir': str(bag), 'rate': 5.0,
                                 'wait_for_subscribers_s': 30.0},
                  graph_domain(graph), tmp_path / 'player.log')
    wait_for(lambda: player.proc.poll() is not None, 60, what='the player to finish',
             spin=graph.executor)
    assert player.proc.returncode == 0, player.log()
    player.stop()
    reliable = ('/heating/power', '/pipe/state', '/heating/frequency', '/ladrc_controller/state')
    def last_clock_ns():
        c = received['/clock'][-1].clock if received['/clock'] else None
        return None if c is None else c.sec * 10**9 + c.nanosec
    # the player's last /clock is the bag's end: wait for it, not just for n clocks (the
    # player publishes a clock per message, so n arrive long before the last one)
    wait_for(lambda: all(len([m for m in received[t] if not is_warmup(m)]) >= len(sent[t])
                         for t in reliable) and len(received['/clock']) >= n
             and last_clock_ns() == info.end_ns, 10,
             what='the played messages and the last /clock to arrive', spin=graph.executor)
    for t in reliable:
        assert [m for m in received[t] if not is_warmup(m)] == sent[t], t
    assert len(received['/pipe/temperature']) >= n - 2  # best effort
    # /clock now comes from the player: the bag's log times, not the recorded /clock
    clocks = [c.clock.sec * 10**9 + c.clock.nanosec for c in received['/clock']]
    assert clocks == sorted(clocks) and len(clocks) >= n
    assert info.start_ns <= clocks[0] and clocks[-1] == info.end_ns


def test_sim_time_log_times_come_from_clock(graph, tmp_path):
    clock_pub = graph.node.create_publisher(Clock, '/clock', QoSProfile(
        depth=10, reliability=ReliabilityPolicy.RELIABLE))
    power_pub = graph.node.create_publisher(HeatingPower, '/heating/power', RELIABLE)
    rec, bag = start_recorder(graph, tmp_path, use_sim_time=True,
                              topics=['/clock', '/heating/power'])
    wait_subscribed(graph, rec, ['/heating/power'])
    # the recorder's TimeSource and its /clock recording subscription
    wait_for(lambda: clock_pub.get_subscription_count() >= 2, 30, what='/clock subscriptions',
             spin=graph.executor)
    sim0 = 5_000 * 10**9
    # warm-up: the first sim time on /clock, and the power topic matched both ways
    c = Clock()
    c.clock.sec = sim0 // 10**9
    clock_pub.publish(c)
    warm_up(graph, rec, bag, {'/heating/power': (power_pub, HeatingPower)})
    n = 20
    for k in range(n):
        c = Clock()
        c.clock.sec, c.clock.nanosec = divmod(sim0 + k * 10**8, 10**9)
        clock_pub.publish(c)
        graph.executor.spin_once(timeout_sec=0.01)
        power_pub.publish(sample(HeatingPower, k))
        graph.executor.spin_once(timeout_sec=0.01)
    classes = {'/heating/power': HeatingPower}
    wait_for(lambda: len(real(live(bag, classes)['/heating/power'])) >= n, 60,
             what=lambda: f"power samples on disk ({len(real(live(bag, classes)['/heating/power']))}"
                     f' of {n})')
    assert rec.stop() == 0, rec.log()
    entries = real(live(bag, classes)['/heating/power'])
    assert [m.power_w for *_, m in entries] == [500.0 + k for k in range(n)]
    times = [t for t, *_ in entries]
    # sim time, not the system clock: within the published clock range
    assert all(sim0 <= t <= sim0 + n * 10**8 for t in times), times
    assert times == sorted(times)


def test_sigkill_leaves_a_bag_readable_up_to_its_last_complete_chunk(graph, tmp_path):
    pub = graph.node.create_publisher(HeatingPower, '/heating/power', RELIABLE)
    # no periodic flush: only full chunks reach the disk, so the chunk in progress
    # at the kill is what is lost (the bound documented in docs/bags.md)
    size = 2048
    rec, bag = start_recorder(graph, tmp_path, chunk_size_bytes=size, flush_interval_s=0.0,
                              topics=['/heating/power'])
    wait_subscribed(graph, rec, ['/heating/power'])
    warm_up(graph, rec, bag, {'/heating/power': (pub, HeatingPower)})
    n = 300
    for k in range(n):
        pub.publish(sample(HeatingPower, k))
        graph.executor.spin_once(timeout_sec=0.001)
    # the chunk in progress holds less than `size` bytes of records (31 bytes of
    # record header each): at most the last `max_lost` messages
    records = [len(sample_bytes(HeatingPower, k)) + 31 for k in range(n)]
    max_lost = max(m for m in range(n) if sum(records[n - m:]) < size)
    classes = {'/heating/power': HeatingPower}
    # wait until the recorder has written all but (at most) the chunk in progress
    wait_for(lambda: len(real(live(bag, classes)['/heating/power'])) >= n - max_lost, 60,
             what=lambda: f"chunks on disk ({len(real(live(bag, classes)['/heating/power']))} "
                     f'of {n} samples)')
    assert rec.stop(signal.SIGKILL) == -signal.SIGKILL
    flushed = flushed_count(bag)   # metadata.yaml as rewritten at the last chunk
    info = read_info(bag)
    assert info.truncated
    entries = live(bag, classes)['/heating/power']
    assert len(entries) >= flushed
    msgs = [m for *_, m in entries]
    first_real = next(i for i, m in enumerate(msgs) if not is_warmup(m))
    assert all(is_warmup(m) for m in msgs[:first_real])
    powers = [m.power_w for m in msgs[first_real:]]
    assert powers == [500.0 + k for k in range(len(powers))]  # a prefix, in order
    # lost: at most one chunk's worth of records
    assert n - len(powers) <= max_lost, (n, len(powers), max_lost)


def sample_bytes(cls, k):
    from rclpy.serialization import serialize_message
    return serialize_message(sample(cls, k))


def test_parameters_have_descriptions_and_bad_output_dir_exits_2(graph, tmp_path):
    (tmp_path / 'taken').mkdir()
    (tmp_path / 'taken' / 'file').write_text('x')
    rec = Proc('bag_recorder', {'output_dir': str(tmp_path / 'taken')}, graph_domain(graph),
               tmp_path / 'bad.log')
    assert rec.proc.wait(60) == 2
    rec.stop()
    log = rec.log()
    assert 'not empty' in log and 'Traceback' not in log

    from skintrace_bringup.recorder_node import BagRecorder
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=graph_domain(graph))
    try:
        node = BagRecorder(context=ctx, parameter_overrides=[
            rclpy.parameter.Parameter('output_dir', value=str(tmp_path / 'inproc'))])
        try:
            for name in ('output_dir', 'topics', 'chunk_size_bytes', 'flush_interval_s',
                         'qos_depth', 'discovery_period_s'):
                d = node.describe_parameter(name)
                assert d.description and d.read_only, name
            assert node.describe_parameter('chunk_size_bytes').integer_range
        finally:
            node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
    assert read_info(tmp_path / 'inproc').message_count == 0


def test_player_topic_selection_without_clock_and_a_cut_short_bag(graph, tmp_path):
    from rclpy.serialization import serialize_message
    from skintrace_bringup.bag.writer import BagWriter
    bag = tmp_path / 'written'
    with BagWriter(bag, chunk_size=1024) as w:
        w.add_topic('/heating/power', 'skintrace_msgs/msg/HeatingPower',
                    [{'reliability': 'reliable', 'durability': 'volatile'}])
        w.add_topic('/heating/frequency', 'skintrace_msgs/msg/FrequencyCommand',
                    [{'reliability': 'reliable'}])
        w.add_topic('/clock', 'rosgraph_msgs/msg/Clock', [{'reliability': 'reliable'}])
        for k in range(40):
            t = 7 * 10**9 + k * 10**7
            w.write('/heating/power', serialize_message(sample(HeatingPower, k)), t)
            w.write('/heating/frequency', serialize_message(sample(FrequencyCommand, k)), t + 1)
            w.write('/clock', serialize_message(sample(Clock, k)), t + 2)
    got = {'/heating/power': [], '/heating/frequency': [], '/clock': []}
    for t, cls in (('/heating/power', HeatingPower), ('/heating/frequency', FrequencyCommand),
                   ('/clock', Clock)):
        graph.node.create_subscription(cls, t, lambda m, t=t: got[t].append(m),
                                       QoSProfile(depth=1000,
                                                  reliability=ReliabilityPolicy.RELIABLE))
    # wait_for_subscribers_s: the readers exist before the player; its default 3 s of
    # discovery ran out once in a full parallel run (nothing arrived), here as below
    player = Proc('bag_player', {'input_dir': str(bag), 'rate': 4.0, 'publish_clock': False,
                                 'topics': ['/heating/power', '/clock'],
                                 'wait_for_subscribers_s': 30.0},
                  graph_domain(graph), tmp_path / 'player.log')
    wait_for(lambda: player.proc.poll() is not None, 60, what='the player to finish', spin=graph.executor)
    assert player.stop() == 0, player.log()
    wait_for(lambda: len(got['/heating/power']) >= 40 and len(got['/clock']) >= 40, 10,
             what='the played messages to arrive', spin=graph.executor)
    assert got['/heating/power'] == [sample(HeatingPower, k) for k in range(40)]
    assert got['/heating/frequency'] == []
    # publish_clock false: the recorded /clock is replayed as it was
    assert [c.clock.sec for c in got['/clock']] == [1000 + k for k in range(40)]

    # a bag cut short: the readable part is played, exit 0
    cut = tmp_path / 'cut'
    cut.mkdir()
    data = (bag / 'written_0.mcap').read_bytes()
    (cut / 'cut_0.mcap').write_bytes(data[:len(data) // 2])
    readable = sum(1 for m in open_bag(cut).messages() if m.topic == '/heating/power')
    assert 0 < readable < 40
    got['/heating/power'].clear()
    player = Proc('bag_player', {'input_dir': str(cut), 'rate': 4.0,
                                 'topics': ['/heating/power'], 'wait_for_subscribers_s': 30.0},
                  graph_domain(graph), tmp_path / 'player_cut.log')
    wait_for(lambda: player.proc.poll() is not None, 60, what='the player to finish', spin=graph.executor)
    assert player.stop() == 0, player.log()
    wait_for(lambda: len(got['/heating/power']) >= readable, 10,
             what='the readable part to arrive', spin=graph.executor)
    assert got['/heating/power'] == [sample(HeatingPower, k) for k in range(readable)]
    assert 'cut short' in player.log()
    # not a bag: exit 2, one line
    player = Proc('bag_player', {'input_dir': str(tmp_path / 'nothing')}, graph_domain(graph),
                  tmp_path / 'player_bad.log')
    assert player.proc.wait(60) == 2
    player.stop()
    assert 'Traceback' not in player.log() and 'no such bag' in player.log()
