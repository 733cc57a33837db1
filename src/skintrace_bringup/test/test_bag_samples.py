"""Bag -> identification arrays (skintrace_bringup.bag.samples) and the one rosbags typestore.

Bags written by rosbags (``samples.write_bag``) and by the project's own
writer (the recorder's layout) are read back by ``samples.read_bag`` and
identified; the reference values are those of the simulated paper plant
(a1 = -0.2308, k0 = 0.67, d = 6), tolerances as in
skintrace_control/test/test_identification.py.
"""

import json
import os

import numpy as np
import pytest

from skintrace_bringup.bag import samples as bagdata
from skintrace_bringup.bag.typestore import typestore_for
from skintrace_bringup.bag.writer import BagWriter
from skintrace_control.identification import identify, synthetic_data

TRUE = {'k0': 0.67, 'a1': -0.2308, 'b1': 0.0023, 'd': 6}


def _bag(tmp_path, name='bag', **kw):
    data = synthetic_data(0.2, 4, 131)
    t = 500.0 + 10.0 * np.arange(data.temperature_c.size)
    path = str(tmp_path / name)
    bagdata.write_bag(path, t, data.temperature_c, data.frequency_hz,
                      power_w=kw.pop('power_w', data.power_w), **kw)
    return path, data


def test_bag_read_aligns_by_stamp_and_identifies(tmp_path):
    # the command of sample 51 is missing; the excitation holds each level for 2 samples
    # (50, 51), so holding the previous command is what the plant did
    path, data = _bag(tmp_path, skip_commands=[51])
    assert data.frequency_hz[51] == data.frequency_hz[50]
    assert os.path.isfile(os.path.join(path, 'metadata.yaml'))
    bag = bagdata.read_bag(path)
    n = data.temperature_c.size
    assert bag.n_samples == n and bag.sample_period_s == pytest.approx(10.0)
    assert np.array_equal(bag.temperature_c, data.temperature_c)
    assert np.array_equal(bag.frequency_hz[:n - 1], data.frequency_hz)
    assert bag.held_commands == 1
    assert np.allclose(bag.power_w[:n - 1], data.power_w)
    assert bag.ambient_c == 0.0
    res = identify(bag.frequency_hz, bag.temperature_c, power_w=bag.power_w,
                   scale='measured-power', start=30, sample_period_s=bag.sample_period_s)
    assert res.d == 6
    assert res.a1 == pytest.approx(TRUE['a1'], rel=0.02)
    assert res.k0 == pytest.approx(0.67, rel=0.002)


def test_bag_read_gives_the_plant_state_ground_truth(tmp_path):
    """/pipe/state's true temperature and flow, aligned like the power (write_bag stores the
    temperature itself as the truth and 0.5 m/s); none without /pipe/state."""
    path, data = _bag(tmp_path)
    bag = bagdata.read_bag(path)
    n = data.power_w.size
    assert np.array_equal(bag.true_temperature_c[:n], data.temperature_c[:n])
    assert np.all(np.isnan(bag.true_temperature_c[n:]))   # the last sample has no state
    assert np.all(bag.flow_velocity_m_s[:n] == 0.5)
    path, _ = _bag(tmp_path, 'nostate', power_w=None)
    bag = bagdata.read_bag(path)
    assert bag.true_temperature_c is None and bag.flow_velocity_m_s is None


def test_bag_read_aligns_the_flow_meter(tmp_path):
    """/pipe/flow's velocity_m_s on the sample grid (a shutdown to 0 included); absent
    without the topic, and not read under another topic name."""
    n = 131
    flow = np.where(np.arange(n) < 60, 0.5, 0.0)
    flow[50:60] = np.linspace(0.5, 0.0, 10)
    path, _ = _bag(tmp_path, flow_m_s=flow)
    bag = bagdata.read_bag(path)
    assert bag.flow_measured_m_s.size == bag.n_samples
    k0 = int(round((bag.start_stamp_ns * 1e-9 - 500.0) / 10.0))
    assert np.array_equal(bag.flow_measured_m_s, flow[k0:k0 + bag.n_samples])
    assert bag.flow_measured_m_s[-1] == 0.0
    assert bag.topics['/pipe/flow'] == n
    assert bagdata.read_bag(path, flow_topic=None).flow_measured_m_s is None
    path, _ = _bag(tmp_path, 'noflow')
    assert bagdata.read_bag(path).flow_measured_m_s is None


def test_bag_written_by_the_project_writer(tmp_path):
    """A bag in the recorder's layout (skintrace_bringup.bag.BagWriter on the mcap library)."""
    ts = bagdata.typestore_for()
    data = synthetic_data(0.2, 5, 101)
    path = tmp_path / 'recorded'
    fake_hash = 'RIHS01_' + '0' * 64
    with BagWriter(path) as w:
        for topic, typ in ((bagdata.TEMPERATURE_TOPIC, 'sensor_msgs/msg/Temperature'),
                           (bagdata.FREQUENCY_TOPIC, 'skintrace_msgs/msg/FrequencyCommand')):
            w.add_topic(topic, typ, type_hash=fake_hash, schema_encoding='ros2msg',
                        schema_text=ts.generate_msgdef(typ, ros_version=2)[0])
        H, Time = ts.types['std_msgs/msg/Header'], ts.types['builtin_interfaces/msg/Time']
        for k, y in enumerate(data.temperature_c):
            ns = 2_000_000_000_000 + k * 10_000_000_000
            hdr = H(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id='circuit')
            msg = bagdata.make_message(ts, 'sensor_msgs/msg/Temperature', header=hdr, temperature=y)
            w.write(bagdata.TEMPERATURE_TOPIC, bytes(ts.serialize_cdr(msg, msg.__msgtype__)),
                    ns + 5_000_000, ns)
            if k < data.frequency_hz.size:
                cmd = bagdata.make_message(ts, 'skintrace_msgs/msg/FrequencyCommand', header=hdr,
                                    frequency_hz=data.frequency_hz[k])
                # commands are received later than the sample they answer: align by stamp
                w.write(bagdata.FREQUENCY_TOPIC, bytes(ts.serialize_cdr(cmd, cmd.__msgtype__)),
                        ns + 9_000_000, ns + 8_000_000)
    bag = bagdata.read_bag(str(path))
    assert bag.n_samples == 101 and bag.held_commands == 0 and bag.power_w is None
    assert np.array_equal(bag.frequency_hz[:100], data.frequency_hz)
    res = identify(bag.frequency_hz, bag.temperature_c, sample_period_s=bag.sample_period_s)
    assert res.d == 6 and res.a1 == pytest.approx(TRUE['a1'], rel=0.02)


def test_bag_without_the_needed_topics(tmp_path):
    from rosbags.rosbag2 import StoragePlugin, Writer
    path = tmp_path / 'other'
    ts = bagdata.typestore_for()
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        w.add_connection('/chatter', 'std_msgs/msg/String', typestore=ts)
    with pytest.raises(ValueError, match="no topic '/pipe/temperature'"):
        bagdata.read_bag(str(path))
    with pytest.raises(ValueError, match='no metadata.yaml'):
        bagdata.read_bag(str(tmp_path))
    with pytest.raises(ValueError, match='does not exist'):
        bagdata.read_bag(str(tmp_path / 'missing'))


def test_one_typestore_has_the_project_types():
    """typestore_for() knows every skintrace_msgs message and the Jazzy ones."""
    from skintrace_bringup.bag.typestore import msg_dirs
    names = sorted(n[:-4] for n in os.listdir(msg_dirs()[0]) if n.endswith('.msg'))
    assert names, 'no skintrace_msgs .msg files found'
    ts = typestore_for()
    for name in names:
        assert f'skintrace_msgs/msg/{name}' in ts.types
    assert 'sensor_msgs/msg/Temperature' in ts.types


def _cli(argv, capsys):
    from skintrace_bringup.cli import main
    rc = main(['identify'] + argv)
    out, err = capsys.readouterr()
    return rc, out, err


def test_cli_bag_and_errors(tmp_path, capsys):
    path, _ = _bag(tmp_path)
    rc, out, err = _cli(['--bag', path, '--scale', 'measured-power', '--method', 'lsq',
                         '--json'], capsys)
    assert rc == 0, err
    data = json.loads(out)
    assert data['scale'] == 'measured-power' and data['d'] == 6 and data['bag']['samples'] == 131
    rc, out, err = _cli(['--bag', str(tmp_path / 'nope')], capsys)
    assert rc == 2 and out == ''
    assert err.count('\n') == 1 and 'does not exist' in err and 'Traceback' not in err
    nopower, _ = _bag(tmp_path, name='nopower', power_w=None)
    rc, out, err = _cli(['--bag', nopower, '--scale', 'measured-power'], capsys)
    assert rc == 2 and 'measured power' in err and err.count('\n') == 1
    rc, out, err = _cli(['--synthetic', '--window', '5'], capsys)
    assert rc == 2 and 'too short' in err and err.count('\n') == 1
