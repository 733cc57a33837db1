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
STEPS = 30   # 300 s of sim time: past the 60 s dead time, the tunings answer differently
GRAPH_TOPICS = {
    '/pipe/temperature': 'sensor_msgs/msg/Temperature',
    '/pipe/state': 'skintrace_msgs/msg/PlantState',
    '/pipe/flow': 'skintrace_msgs/msg/FlowMeasurement',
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
    counts, types, temps, stamps = {}, {}, [], {}
    with AnyReader([pathlib.Path(bag)], default_typestore=store) as reader:
        for conn, _t, raw in reader.messages():
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
            types[conn.topic] = conn.msgtype
            msg = reader.deserialize(raw, conn.msgtype)
            st = msg.clock if conn.topic == '/clock' else getattr(msg, 'header', None)
            st = getattr(st, 'stamp', st)
            if st is not None:
                stamps.setdefault(conn.topic, []).append((st.sec * 10**9 + st.nanosec, raw))
            if conn.topic == '/pipe/temperature':
                temps.append(msg.temperature)
    return counts, types, temps, stamps


def first_per_stamp(msgs, stamp=lambda m: (m.header.stamp.sec, m.header.stamp.nanosec)):
    """``msgs`` without the repeats of a stamp already seen, which must equal the first.

    Lockstep, the plant re-publishes the sample it waits on every republish_period_s
    of wall time (a loaded machine: the answer took longer), and the controller
    re-sends its answer to a repeated sample: the recorder records both copies."""
    out, seen = [], {}
    for m in msgs:
        k = stamp(m)
        if k in seen:
            assert m == seen[k], (m, seen[k])
            continue
        seen[k] = m
        out.append(m)
    return out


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
    counts, types, temps, stamps = rosbags_counts(bag)
    for topic, type_name in GRAPH_TOPICS.items():
        assert types.get(topic) == type_name, topic
    want = [k * 10 * 10**9 for k in range(STEPS)]
    for topic in ('/pipe/temperature', '/pipe/state', '/pipe/flow', '/heating/power',
                  '/heating/frequency', '/ladrc_controller/state'):
        # every sample time once, and a repeat (see first_per_stamp) only as an exact
        # copy (the controller's state of a repeat may carry newer converter feedback)
        assert sorted({t for t, _ in stamps[topic]}) == want, (topic, counts)
        first = {}
        for t, raw in stamps[topic]:
            assert (first.setdefault(t, raw) == raw
                    or topic == '/ladrc_controller/state'), (topic, t)
    # rclpy deserialization of the same bytes agrees with rosbags and with the run's CSV
    reader = open_bag(str(bag))
    ours_msgs = [deserialize_message(m.data, Temperature)
                 for m in reader.messages(['/pipe/temperature'])]
    reader.close()
    ours = [m.temperature for m in ours_msgs]
    assert ours == temps
    import csv
    csv_meas = [float(r['measured_c']) for r in csv.DictReader(open(tmp / 'up.csv'))]
    assert [m.temperature for m in first_per_stamp(ours_msgs)] == pytest.approx(csv_meas,
                                                                              abs=1e-12)
    info = subprocess.run([SKINTRACE, 'bag', 'info', str(bag), '--json', '--stamp-lag'],
                          capture_output=True, text=True, env=ros_env(fresh_domain_id()),
                          timeout=60)
    assert info.returncode == 0, info.stderr
    # how far from its sample time the recorder logged each message (the reason the
    # what-if replay paces by stamp): every stamped topic, every message counted
    lag = json.loads(info.stdout)['stamp_lag_s']
    assert lag['/pipe/temperature']['messages'] == counts['/pipe/temperature'] >= STEPS
    assert {'/pipe/temperature', '/heating/power', '/heating/frequency',
            '/pipe/state'} <= set(lag)
    assert all(d['min_s'] <= d['max_s'] for d in lag.values())
    assert '/clock' not in lag   # rosgraph_msgs/Clock has no header
    # the bag layer aligns the flow meter's /pipe/flow with the samples: the same flow
    # as /pipe/state's ground truth at every sample
    from skintrace_bringup.bag.samples import read_bag
    data = read_bag(str(bag))
    assert data.flow_measured_m_s is not None
    assert np.array_equal(data.flow_measured_m_s, data.flow_velocity_m_s)
    assert np.all(data.flow_measured_m_s > 0)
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
            '/pipe/flow': ('velocity_m_s',),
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
    # every sample time once (and a re-published sample as an exact copy: first_per_stamp;
    # the controller's state of a repeated sample may differ: its first copy came before
    # the controller's link was matched, wait_link)
    assert all(len(first_per_stamp(a[t], stamp=lambda m: m[0])) == STEPS
               for t in GRAPH_TOPICS if t != '/ladrc_controller/state')
    assert len({st for st, _ in a['/ladrc_controller/state']}) == STEPS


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
    # (a repeated sample, replayed as recorded, is answered again with the same power:
    # first_per_stamp checks the copies are equal)
    powers = first_per_stamp(deserialize_message(m.data, HeatingPower)
                             for m in reader.messages(['/heating/power']))
    reader.close()
    src = open_bag(str(bag))
    temps = first_per_stamp(deserialize_message(m.data, Temperature)
                            for m in src.messages(['/pipe/temperature']))
    original = [m.power_w for m in first_per_stamp(deserialize_message(m.data, HeatingPower)
                                                   for m in src.messages(['/heating/power']))]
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
