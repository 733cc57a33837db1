"""``skintrace bag info/export/plot``: output, CSV layout, the PNG, and one-line errors
(exit 2, no traceback) for truncated, corrupt and foreign files."""

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip('rclpy')
from rclpy.serialization import serialize_message  # noqa: E402
from sensor_msgs.msg import Temperature  # noqa: E402
from skintrace_msgs.msg import (ControllerState, FrequencyCommand, HeatingPower,  # noqa: E402
                                PlantState)

from skintrace_bringup.bag.writer import BagWriter  # noqa: E402
from skintrace_bringup.cli import main  # noqa: E402

pytestmark = pytest.mark.ros
N = 30
H_NS = 10**9  # one sample per second of (sim) time


def make_graph_bag(path, n=N, chunk_size=2048):
    """A bag like the skintrace graph records: temperature, power, frequency, states."""
    with BagWriter(path, chunk_size=chunk_size) as w:
        w.add_topic('/pipe/temperature', 'sensor_msgs/msg/Temperature',
                    [{'reliability': 'best_effort', 'depth': 5}])
        for name, typ in (('/heating/power', 'HeatingPower'),
                          ('/heating/frequency', 'FrequencyCommand'),
                          ('/ladrc_controller/state', 'ControllerState'),
                          ('/pipe/state', 'PlantState')):
            w.add_topic(name, f'skintrace_msgs/msg/{typ}', [{'reliability': 'reliable'}])
        for k in range(n):
            t = k * H_NS
            m = Temperature()
            m.header.stamp.sec = k
            m.temperature = 20.0 + k
            w.write('/pipe/temperature', serialize_message(m), t, t)
            p = HeatingPower()
            p.header.stamp.sec = k
            p.power_w = 1000.0 + k
            p.limited = k % 3 == 0
            p.mode = 'run'
            w.write('/heating/power', serialize_message(p), t + 1000)
            f = FrequencyCommand()
            f.frequency_hz = 50.0 + k
            w.write('/heating/frequency', serialize_message(f), t + 2000)
            c = ControllerState()
            c.setpoint_c = 60.0
            c.measurement_c = 20.0 + k
            c.observer_states = [1.0, 2.0, float(k)]
            w.write('/ladrc_controller/state', serialize_message(c), t + 3000)
            s = PlantState()
            s.step = k
            s.true_temperature_c = 19.5 + k
            s.applied_power_w = 990.0 + k
            s.frequency_hz = 50.0 + k
            w.write('/pipe/state', serialize_message(s), t + 4000)
    return Path(path)


@pytest.fixture(scope='module')
def bag(tmp_path_factory):
    return make_graph_bag(tmp_path_factory.mktemp('bags') / 'graph')


def run_cli(capsys, *argv):
    code = main(['bag', *map(str, argv)])
    out, err = capsys.readouterr()
    return code, out, err


def test_info_text_and_json(bag, capsys):
    code, out, err = run_cli(capsys, 'info', bag)
    assert code == 0 and err == ''
    assert 'truncated' in out and 'no' in out
    for topic in ('/pipe/temperature', '/heating/power', '/pipe/state'):
        assert topic in out
    assert 'skintrace_msgs/msg/ControllerState' in out
    code, out, err = run_cli(capsys, 'info', bag, '--json')
    assert code == 0
    info = json.loads(out)
    assert info['storage'] == 'mcap' and info['profile'] == 'ros2'
    assert info['message_count'] == 5 * N and info['truncated'] is False
    assert info['start_ns'] == 0 and info['end_ns'] == (N - 1) * H_NS + 4000
    assert abs(info['duration_s'] - ((N - 1) + 4e-6)) < 1e-9
    topics = {t['name']: t for t in info['topics']}
    assert topics['/heating/frequency']['type'] == 'skintrace_msgs/msg/FrequencyCommand'
    assert all(t['count'] == N for t in topics.values())
    assert topics['/pipe/temperature']['qos_profiles'][0]['reliability'] == 'best_effort'


def test_export_one_csv(bag, tmp_path, capsys):
    out_csv = tmp_path / 'all.csv'
    code, out, _ = run_cli(capsys, 'export', bag, '--csv', out_csv)
    assert code == 0 and f'{5 * N} rows' in out
    with open(out_csv, newline='') as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 5 * N
    assert list(rows[0])[:2] == ['time_s', 'topic']
    times = [float(r['time_s']) for r in rows]
    assert times == sorted(times)
    power = [r for r in rows if r['topic'] == '/heating/power']
    assert [float(r['power_w']) for r in power] == [1000.0 + k for k in range(N)]
    assert [int(r['limited']) for r in power] == [int(k % 3 == 0) for k in range(N)]
    assert power[0]['temperature'] == ''  # not a field of this topic
    assert 'mode' not in rows[0]  # strings are left out
    state = [r for r in rows if r['topic'] == '/ladrc_controller/state']
    assert float(state[7]['observer_states[2]']) == 7.0
    temp = [r for r in rows if r['topic'] == '/pipe/temperature']
    assert float(temp[5]['header.stamp']) == 5.0 and float(temp[5]['time_s']) == 5.0


def test_export_one_csv_per_topic(bag, tmp_path, capsys):
    out_dir = tmp_path / 'per_topic'
    code, _, _ = run_cli(capsys, 'export', bag, '--csv', out_dir, '--topics',
                         '/pipe/state', '/heating/frequency')
    assert code == 0
    assert sorted(os.listdir(out_dir)) == ['heating__frequency.csv', 'pipe__state.csv']
    with open(out_dir / 'pipe__state.csv', newline='') as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == N and list(rows[0])[0] == 'time_s'
    assert [int(r['step']) for r in rows] == list(range(N))
    code, _, err = run_cli(capsys, 'export', bag, '--csv', out_dir, '--topics', '/nope')
    assert code == 2 and 'not in the bag' in err


def test_plot_png(bag, tmp_path, capsys):
    png = tmp_path / 'run.png'
    code, out, _ = run_cli(capsys, 'plot', bag, png)
    assert code == 0 and '7 series' in out
    data = png.read_bytes()
    assert data[:8] == b'\x89PNG\r\n\x1a\n' and len(data) > 10_000


def _truncate(src, dst, keep_fraction):
    dst.mkdir()
    data = next(src.glob('*.mcap')).read_bytes()
    (dst / f'{dst.name}_0.mcap').write_bytes(data[:int(len(data) * keep_fraction)])
    return dst


def test_truncated_bag_is_read_up_to_the_cut(bag, tmp_path, capsys):
    cut = _truncate(bag, tmp_path / 'cut', 0.6)
    code, out, err = run_cli(capsys, 'info', cut, '--json')
    assert code == 0 and 'cut short' in err
    info = json.loads(out)
    assert info['truncated'] is True and 0 < info['message_count'] < 5 * N
    code, out, _ = run_cli(capsys, 'info', cut)
    assert code == 0 and 'yes' in out and 'problem:' in out
    code, _, _ = run_cli(capsys, 'export', cut, '--csv', tmp_path / 'cut.csv')
    assert code == 0
    with open(tmp_path / 'cut.csv', newline='') as f:
        assert len(list(csv.DictReader(f))) == info['message_count']
    code, _, _ = run_cli(capsys, 'plot', cut, tmp_path / 'cut.png')
    assert code == 0
    code, out, _ = run_cli(capsys, 'repair', cut, tmp_path / 'repaired')
    assert code == 0 and f"{info['message_count']} messages" in out
    code, out, err = run_cli(capsys, 'info', tmp_path / 'repaired', '--json')
    assert code == 0 and err == ''
    fixed = json.loads(out)
    assert fixed['truncated'] is False and fixed['message_count'] == info['message_count']
    code, _, err = run_cli(capsys, 'repair', cut, tmp_path / 'repaired')
    assert code == 2 and 'not empty' in err


def _bad_inputs(bag, tmp_path):
    (tmp_path / 'garbage.mcap').write_bytes(b'\x00' * 64)
    head = _truncate(bag, tmp_path / 'head_only', 0.0)
    (head / 'head_only_0.mcap').write_bytes(next(bag.glob('*.mcap')).read_bytes()[:12])
    from mcap.writer import Writer
    with open(tmp_path / 'foreign.mcap', 'wb') as f:
        w = Writer(f)
        w.start(profile='x-json', library='other')
        w.finish()
    corrupt = tmp_path / 'corrupt'
    corrupt.mkdir()
    source = next(bag.glob('*.mcap'))
    data = bytearray(source.read_bytes())
    # flip a byte in the middle of the largest chunk's records (not the middle of the
    # file, which may fall between chunks, e.g. on a message index, as the layout shifts)
    from mcap.reader import make_reader
    with open(source, 'rb') as fh:
        chunk = max(make_reader(fh).get_summary().chunk_indexes, key=lambda c: c.chunk_length)
    data[chunk.chunk_start_offset + chunk.chunk_length // 2] ^= 0x55
    (corrupt / 'corrupt_0.mcap').write_bytes(bytes(data))
    (corrupt / 'metadata.yaml').write_text((bag / 'metadata.yaml').read_text().replace(
        'graph_0.mcap', 'corrupt_0.mcap'))
    return {'garbage': tmp_path / 'garbage.mcap', 'head_only': head,
            'foreign': tmp_path / 'foreign.mcap', 'missing': tmp_path / 'missing',
            'corrupt': corrupt}


def test_bad_inputs_exit_2_with_one_line(bag, tmp_path, capsys):
    bad = _bad_inputs(bag, tmp_path)
    for name in ('garbage', 'head_only', 'foreign', 'missing'):
        for argv in (('info', bad[name]), ('export', bad[name], '--csv', tmp_path / 'x.csv'),
                     ('plot', bad[name], tmp_path / 'x.png')):
            code, out, err = run_cli(capsys, *argv)
            assert code == 2, (name, argv)
            lines = err.strip().splitlines()
            assert len(lines) == 1 and lines[0].startswith('skintrace bag: error:'), err
    # a flipped byte inside a chunk: the CRC catches it when the data is read
    code, _, err = run_cli(capsys, 'export', bad['corrupt'], '--csv', tmp_path / 'c.csv')
    assert code == 2 and 'corrupt' in err
    code, _, err = run_cli(capsys, 'plot', bag, tmp_path / 'no_such_dir' / 'x.png')
    assert code == 2 and 'does not exist' in err


def test_no_traceback_from_the_real_command(bag, tmp_path):
    bad = _bad_inputs(bag, tmp_path)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    for path in (bad['garbage'], bad['foreign']):
        proc = subprocess.run([sys.executable, '-m', 'skintrace_bringup.cli', 'bag', 'info',
                               str(path)], capture_output=True, text=True, env=env,
                              timeout=120)
        assert proc.returncode == 2
        assert 'Traceback' not in proc.stderr and proc.stderr.count('\n') == 1
