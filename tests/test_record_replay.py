"""Record and replay, end to end: `skintrace up --record` writes a rosbag2 MCAP
bag that an independent reader (rosbags) and rclpy both read, with the expected
topics, types and counts; the what-if launch replays its temperatures into a
controller with another tuning, whose commands equal the in-process computation
on the same measurements."""

import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')

from rclpy.serialization import deserialize_message  # noqa: E402
from sensor_msgs.msg import Temperature  # noqa: E402
from skintrace_bringup.bag.reader import open_bag  # noqa: E402
from skintrace_control.closed_loop import build  # noqa: E402
from skintrace_msgs.msg import HeatingPower  # noqa: E402
from skintrace_plant.simulator import PlantConfig  # noqa: E402

from rosgraph import fresh_domain_id, ros_env, run_cli  # noqa: E402

TOP = pathlib.Path(__file__).resolve().parents[1]
SKINTRACE = str(TOP / 'skintrace')
MSG_DIR = TOP / 'src' / 'skintrace_msgs' / 'msg'
STEPS = 60
GRAPH_TOPICS = {
    '/pipe/temperature': 'sensor_msgs/msg/Temperature',
    '/pipe/state': 'skintrace_msgs/msg/PlantState',
    '/heating/power': 'skintrace_msgs/msg/HeatingPower',
    '/heating/frequency': 'skintrace_msgs/msg/FrequencyCommand',
    '/ladrc_controller/state': 'skintrace_msgs/msg/ControllerState',
    '/clock': 'rosgraph_msgs/msg/Clock',
}

pytestmark = [pytest.mark.ros, pytest.mark.graph]


def rosbags_counts(bag):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    add = {}
    for path in sorted(MSG_DIR.glob('*.msg')):
        add.update(get_types_from_msg(path.read_text(), f'skintrace_msgs/msg/{path.stem}'))
    store.register(add)
    counts, types, temps = {}, {}, []
    with AnyReader([pathlib.Path(bag)], default_typestore=store) as reader:
        for conn, _t, raw in reader.messages():
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
            types[conn.topic] = conn.msgtype
            if conn.topic == '/pipe/temperature':
                temps.append(reader.deserialize(raw, conn.msgtype).temperature)
    return counts, types, temps


@pytest.fixture(scope='module')
def recorded(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('rec')
    bag = tmp / 'bag'
    env = ros_env(fresh_domain_id())
    res, summary = run_cli(['up', '--duration-s', repr(STEPS * 10.0), '--record', str(bag),
                            '--csv', str(tmp / 'up.csv'), '--json', '--log-dir',
                            str(tmp / 'logs')], env)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    return bag, summary, tmp


def test_recorded_bag_has_every_topic_type_and_count(recorded):
    bag, summary, tmp = recorded
    assert summary['bag'] == str(bag) and set(summary['exit_codes'].values()) == {0}
    counts, types, temps = rosbags_counts(bag)
    for topic, type_name in GRAPH_TOPICS.items():
        assert types.get(topic) == type_name, topic
    for topic in ('/pipe/temperature', '/pipe/state', '/heating/power', '/heating/frequency',
                  '/ladrc_controller/state'):
        assert counts[topic] == STEPS, (topic, counts)
    # rclpy deserialization of the same bytes agrees with rosbags and with the run's CSV
    reader = open_bag(str(bag))
    ours = [deserialize_message(m.data, Temperature).temperature
            for m in reader.messages(['/pipe/temperature'])]
    reader.close()
    assert ours == temps
    import csv
    csv_meas = [float(r['measured_c']) for r in csv.DictReader(open(tmp / 'up.csv'))]
    assert ours == pytest.approx(csv_meas, abs=1e-12)
    info = subprocess.run([SKINTRACE, 'bag', 'info', str(bag), '--json', '--stamp-lag'],
                          capture_output=True, text=True, env=ros_env(fresh_domain_id()),
                          timeout=60)
    assert info.returncode == 0, info.stderr
    # how far from its sample time the recorder logged each message (the reason the
    # what-if replay paces by stamp): every stamped topic, every message counted
    lag = json.loads(info.stdout)['stamp_lag_s']
    assert lag['/pipe/temperature']['messages'] == STEPS
    assert {'/pipe/temperature', '/heating/power', '/heating/frequency',
            '/pipe/state'} <= set(lag)
    assert all(d['min_s'] <= d['max_s'] for d in lag.values())
    assert '/clock' not in lag   # rosgraph_msgs/Clock has no header
    assert os.path.exists(bag / 'metadata.yaml')


def test_bag_decodes_message_by_message_with_two_independent_readers(recorded):
    """rosbags and mcap-ros2-support (each its own MCAP and CDR decoder, neither the
    project's bag layer) decode every message of every topic to the same values."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    bag, _, _ = recorded
    store = get_typestore(Stores.ROS2_JAZZY)
    add = {}
    for path in sorted(MSG_DIR.glob('*.msg')):
        add.update(get_types_from_msg(path.read_text(), f'skintrace_msgs/msg/{path.stem}'))
    store.register(add)

    def fields(msg, names):
        return tuple(getattr(msg, n) for n in names)

    pick = {'/pipe/temperature': ('temperature',), '/heating/power': ('power_w', 'mode'),
            '/heating/frequency': ('frequency_hz', 'watchdog'),
            '/pipe/state': ('step', 'true_temperature_c', 'frequency_hz'),
            '/ladrc_controller/state': ('setpoint_c', 'mode'), '/clock': (),
            '/heating/applied': ('frequency_hz', 'power_w')}

    def stamp(topic, msg):
        st = msg.clock if topic == '/clock' else msg.header.stamp
        return (st.sec, st.nanosec)

    a = {}
    with AnyReader([pathlib.Path(bag)], default_typestore=store) as reader:
        for conn, _t, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            a.setdefault(conn.topic, []).append((stamp(conn.topic, msg),
                                                 fields(msg, pick[conn.topic])))
    b = {}
    (path,) = pathlib.Path(bag).glob('*.mcap')
    with open(path, 'rb') as fh:
        for _s, channel, _m, msg in make_reader(
                fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            b.setdefault(channel.topic, []).append((stamp(channel.topic, msg),
                                                    fields(msg, pick[channel.topic])))
    # the converter's reports too (one idle report before sample 0, then one per interval)
    assert set(a) == set(GRAPH_TOPICS) | {'/heating/applied'} and a == b
    assert all(len(a[t]) == STEPS for t in GRAPH_TOPICS)


def test_whatif_replay_into_another_tuning(recorded, tmp_path):
    bag, _, _ = recorded
    out = tmp_path / 'whatif'
    env = ros_env(fresh_domain_id())
    res, summary = run_cli(['up', '--launch', 'whatif.launch.yaml', '--arg', f'bag:={bag}',
                            '--arg', 'tuning:=fast', '--record', str(out), '--json',
                            '--log-dir', str(tmp_path / 'logs')], env)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    assert set(summary['exit_codes'].values()) == {0}
    reader = open_bag(str(out))
    powers = [deserialize_message(m.data, HeatingPower) for m in reader.messages(['/heating/power'])]
    reader.close()
    src = open_bag(str(bag))
    temps = [deserialize_message(m.data, Temperature) for m in src.messages(['/pipe/temperature'])]
    original = [deserialize_message(m.data, HeatingPower).power_w
                for m in src.messages(['/heating/power'])]
    src.close()
    assert len(temps) == STEPS
    # one answer per replayed sample and nothing else: the player presents each sample
    # at its own stamp (pace_by header_stamp), so the controller never sees stale data
    # (a stale-data notice would be an extra HeatingPower stamped with the clock)
    stamps = [t.header.stamp for t in temps]
    extra = [(p.header.stamp, p.mode) for p in powers if p.header.stamp not in stamps]
    assert extra == [], extra
    assert [p.header.stamp for p in powers] == stamps
    assert {p.mode for p in powers} == {'run'}
    # the same computation in-process: fast tuning on the recorded measurements
    ctl, cmd = build('ladrc', 'fast', PlantConfig())
    expected = []
    for t in temps:
        o = ctl.update(t.temperature, 80.0)
        c = cmd.command(o.power_w)
        ctl.set_applied_power(c.expected_power_w)
        expected.append(o.power_w)
    np.testing.assert_allclose([p.power_w for p in powers], expected, rtol=0, atol=1e-9)
    assert not np.allclose(expected, original)   # another tuning really answers differently
