"""The pure bag modules (skintrace_bringup.bag): schema text and type hashes, the QoS
version-9 form, the MCAP writer (checked with the mcap library and with rosbags as
independent readers) and the reader, including files cut short like a SIGKILL
leaves them. CDR bytes are made with rosbags, so only the last test needs rclpy."""

import os
import shutil
import signal
import subprocess
import sys
import textwrap
import types
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader

from skintrace_bringup.bag import qos, schema
from skintrace_bringup.bag.reader import BagError, open_bag, read_info
from skintrace_bringup.bag.writer import BagWriter, BagWriterError, rewrite_bag

REPO = Path(__file__).resolve().parents[3]
MSG_DIR = REPO / 'src' / 'skintrace_msgs' / 'msg'
SKINTRACE_TYPES = ['HeatingPower', 'FrequencyCommand', 'ControllerState', 'PlantState']
METADATA_KEYS = ['version', 'storage_identifier', 'duration', 'starting_time', 'message_count',
                 'topics_with_message_count', 'compression_format', 'compression_mode',
                 'relative_file_paths', 'files', 'custom_data', 'ros_distro']


def _share_dirs():
    dirs = schema.share_dirs()
    for extra in (Path(sys.prefix) / 'share', REPO / 'install' / 'skintrace_msgs' / 'share'):
        if extra.is_dir() and str(extra) not in dirs:
            dirs.append(str(extra))
    return dirs


SHARE = _share_dirs()
HAVE_SHARE = schema.definition_path('sensor_msgs/msg/Temperature', SHARE) is not None and \
    schema.definition_path('skintrace_msgs/msg/HeatingPower', SHARE) is not None
needs_share = pytest.mark.skipif(not HAVE_SHARE, reason='installed .msg files not found '
                                 '(run make build and source scripts/env.sh)')


@pytest.fixture(scope='module')
def typestore():
    """rosbags' Jazzy types plus skintrace_msgs from the sources (an independent decoder)."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    add = {}
    for path in sorted(MSG_DIR.glob('*.msg')):
        add.update(get_types_from_msg(path.read_text(), f'skintrace_msgs/msg/{path.stem}'))
    store.register(add)
    return store


def temperature(store, i):
    T = store.types['sensor_msgs/msg/Temperature']
    H = store.types['std_msgs/msg/Header']
    Time = store.types['builtin_interfaces/msg/Time']
    return T(header=H(stamp=Time(sec=i, nanosec=500), frame_id='pipe'),
             temperature=20.0 + 0.5 * i, variance=0.01)


def power(store, i):
    P = store.types['skintrace_msgs/msg/HeatingPower']
    H = store.types['std_msgs/msg/Header']
    Time = store.types['builtin_interfaces/msg/Time']
    return P(header=H(stamp=Time(sec=i, nanosec=0), frame_id=''), power_w=100.0 * i,
             unlimited_power_w=120.0 * i, limited=bool(i % 2), mode='run')


def cdr(store, msg):
    return bytes(store.serialize_cdr(msg, msg.__msgtype__))


SENSOR_QOS = {'history': 'keep_last', 'depth': 5, 'reliability': 'best_effort',
              'durability': 'volatile'}
RELIABLE_QOS = {'history': 'keep_last', 'depth': 10, 'reliability': 'reliable',
                'durability': 'volatile', 'deadline': {'sec': 9223372036, 'nsec': 854775807}}


def write_bag(path, store, n=50, chunk_size=4096, **kw):
    with BagWriter(path, chunk_size=chunk_size, share_dirs=SHARE, **kw) as w:
        w.add_topic('/pipe/temperature', 'sensor_msgs/msg/Temperature', [SENSOR_QOS])
        w.add_topic('/heating/power', 'skintrace_msgs/msg/HeatingPower', [RELIABLE_QOS])
        for i in range(n):
            t = 1_000_000_000 + i * 10_000_000
            w.write('/pipe/temperature', cdr(store, temperature(store, i)), t, t - 7)
            w.write('/heating/power', cdr(store, power(store, i)), t + 1000, t + 500)
    return path


# ---------------------------------------------------------------------------
# schema
# ---------------------------------------------------------------------------
@needs_share
def test_schema_of_temperature_is_the_msg_text_then_each_dependency_once():
    enc, text = schema.message_definition('sensor_msgs/msg/Temperature', SHARE)
    assert enc == 'ros2msg'
    read = lambda t: Path(schema.definition_path(t, SHARE)).read_text()  # noqa: E731
    sep = '=' * 80 + '\n'
    expected = (read('sensor_msgs/msg/Temperature')
                + '\n' + sep + 'MSG: std_msgs/Header\n' + read('std_msgs/msg/Header')
                + '\n' + sep + 'MSG: builtin_interfaces/Time\n'
                + read('builtin_interfaces/msg/Time'))
    assert text == expected


def test_schema_dependencies_depth_first_sorted_each_once(tmp_path):
    share = tmp_path / 'share'
    (share / 'a' / 'msg').mkdir(parents=True)
    (share / 'b' / 'msg').mkdir(parents=True)
    (share / 'a' / 'msg' / 'Top.msg').write_text(
        '# comment b/Zzz not a field\nb/Mid mid\nLocal loc   # same package\n'
        'b/Mid[] mids\nfloat64[3] xyz\nuint8 K=3\nstring<=5 s\n')
    (share / 'a' / 'msg' / 'Local.msg').write_text('b/Leaf leaf\n')
    (share / 'b' / 'msg' / 'Mid.msg').write_text('Leaf leaf\nint32 x\n')
    (share / 'b' / 'msg' / 'Leaf.msg').write_text('bool y\n')
    enc, text = schema.message_definition('a/msg/Top', [str(share)])
    sep = '=' * 80 + '\n'
    assert enc == 'ros2msg'
    # sorted: a/Local before b/Mid; a/Local pulls b/Leaf first (depth first), so
    # b/Mid does not repeat it.
    assert text == ((share / 'a/msg/Top.msg').read_text()
                    + '\n' + sep + 'MSG: a/Local\n' + 'b/Leaf leaf\n'
                    + '\n' + sep + 'MSG: b/Leaf\n' + 'bool y\n'
                    + '\n' + sep + 'MSG: b/Mid\n' + 'Leaf leaf\nint32 x\n')
    assert text.count('MSG: b/Leaf') == 1


def test_schema_missing_type_and_bad_names(tmp_path):
    with pytest.raises(schema.SchemaNotFoundError):
        schema.message_definition('nope_msgs/msg/Nothing', [str(tmp_path)])
    with pytest.raises(ValueError):
        schema.split_type('not a type')
    assert schema.full_type('std_msgs/Header') == 'std_msgs/msg/Header'
    assert schema.type_hash('nope_msgs/msg/Nothing', [str(tmp_path)]) == ''


@needs_share
@pytest.mark.parametrize('name', ['sensor_msgs/msg/Temperature', 'rosgraph_msgs/msg/Clock']
                         + [f'skintrace_msgs/msg/{t}' for t in SKINTRACE_TYPES])
def test_type_hash_from_json_matches_an_independent_rihs01(name, typestore):
    h = schema.type_hash(name, SHARE)
    assert h.startswith('RIHS01_') and len(h) == 7 + 64
    assert h == typestore.hash_rihs01(name)


# ---------------------------------------------------------------------------
# qos
# ---------------------------------------------------------------------------
def _enum(v):
    return types.SimpleNamespace(value=v)


def test_qos_profile_to_v9_dict_from_rclpy_like_object():
    infinite = types.SimpleNamespace(nanoseconds=2**63 - 1)
    p = types.SimpleNamespace(history=_enum(3), depth=0, reliability=_enum(2),
                              durability=_enum(2), deadline=infinite, lifespan=infinite,
                              liveliness=_enum(1), liveliness_lease_duration=infinite,
                              avoid_ros_namespace_conventions=False)
    d = qos.profile_to_dict(p)
    assert list(d) == list(qos.KEYS)
    assert d['history'] == 'unknown' and d['reliability'] == 'best_effort'
    assert d['durability'] == 'volatile' and d['liveliness'] == 'automatic'
    assert d['deadline'] == {'sec': 9223372036, 'nsec': 854775807}
    assert qos.dict_to_duration_ns(d['deadline']) == 2**63 - 1


def test_qos_v8_int_enums_normalize_and_yaml_round_trip():
    v8 = {'history': 1, 'depth': 10, 'reliability': 1, 'durability': 2,
          'deadline': {'sec': 0, 'nsec': 0}, 'lifespan': {'sec': 0, 'nsec': 0},
          'liveliness': 1, 'liveliness_lease_duration': {'sec': 0, 'nsec': 0},
          'avoid_ros_namespace_conventions': False}
    d = qos.normalize(v8, version=8)
    assert (d['history'], d['reliability'], d['durability'], d['liveliness']) == \
        ('keep_last', 'reliable', 'volatile', 'automatic')
    text = qos.dump_profiles([d, SENSOR_QOS])
    assert 'reliability: best_effort' in text and 'history: keep_last' in text
    back = qos.load_profiles(text)
    assert back[0] == d and back[1]['depth'] == 5
    assert qos.load_profiles('[]') == [] and qos.load_profiles('') == []
    assert qos.dump_profiles([]) == '[]'
    with pytest.raises(ValueError):
        qos.load_profiles('{not: [valid')
    with pytest.raises(ValueError):
        qos.normalize({'reliability': 'sometimes'})


def test_qos_adapt_request_and_offer():
    assert qos.adapt_request([RELIABLE_QOS, RELIABLE_QOS])['reliability'] == 'reliable'
    assert qos.adapt_request([RELIABLE_QOS, SENSOR_QOS])['reliability'] == 'best_effort'
    latched = dict(RELIABLE_QOS, durability='transient_local')
    assert qos.adapt_request([latched])['durability'] == 'transient_local'
    assert qos.adapt_request([latched, RELIABLE_QOS])['durability'] == 'volatile'
    assert qos.adapt_offer([SENSOR_QOS])['reliability'] == 'best_effort'
    assert qos.adapt_offer([SENSOR_QOS, RELIABLE_QOS])['reliability'] == 'reliable'
    assert qos.adapt_offer([])['reliability'] == 'reliable'


# ---------------------------------------------------------------------------
# writer
# ---------------------------------------------------------------------------
@needs_share
def test_writer_layout_and_metadata_yaml_v9(tmp_path, typestore):
    bag = write_bag(tmp_path / 'run1', typestore, n=50, custom_data={'scenario': 'test'})
    assert sorted(os.listdir(bag)) == ['metadata.yaml', 'run1_0.mcap']
    raw = yaml.safe_load((bag / 'metadata.yaml').read_text())
    assert list(raw) == ['rosbag2_bagfile_information']
    meta = raw['rosbag2_bagfile_information']
    assert list(meta) == METADATA_KEYS
    assert meta['version'] == 9 and meta['storage_identifier'] == 'mcap'
    assert meta['ros_distro'] == 'jazzy' and meta['custom_data'] == {'scenario': 'test'}
    assert meta['message_count'] == 100
    assert meta['starting_time'] == {'nanoseconds_since_epoch': 1_000_000_000}
    assert meta['duration'] == {'nanoseconds': 49 * 10_000_000 + 1000}
    assert meta['relative_file_paths'] == ['run1_0.mcap']
    assert meta['files'] == [{'path': 'run1_0.mcap',
                              'starting_time': {'nanoseconds_since_epoch': 1_000_000_000},
                              'duration': {'nanoseconds': 490_001_000}, 'message_count': 100}]
    assert meta['compression_format'] == '' and meta['compression_mode'] == ''
    topics = {t['topic_metadata']['name']: t for t in meta['topics_with_message_count']}
    t = topics['/pipe/temperature']
    assert list(t) == ['topic_metadata', 'message_count'] and t['message_count'] == 50
    assert list(t['topic_metadata']) == ['name', 'type', 'serialization_format',
                                         'offered_qos_profiles', 'type_description_hash']
    assert t['topic_metadata']['type'] == 'sensor_msgs/msg/Temperature'
    assert t['topic_metadata']['serialization_format'] == 'cdr'
    # version 9: the profiles are a YAML list with string enums, not a string
    prof = t['topic_metadata']['offered_qos_profiles']
    assert isinstance(prof, list) and prof[0]['reliability'] == 'best_effort'
    assert list(prof[0]) == list(qos.KEYS)
    assert t['topic_metadata']['type_description_hash'] == \
        typestore.hash_rihs01('sensor_msgs/msg/Temperature')


@needs_share
def test_writer_mcap_records_as_rosbag2_writes_them(tmp_path, typestore):
    bag = write_bag(tmp_path / 'b', typestore, n=50, chunk_size=1024)
    meta_yaml = yaml.safe_load((bag / 'metadata.yaml').read_text())
    with open(bag / 'b_0.mcap', 'rb') as f:
        reader = make_reader(f, validate_crcs=True)
        header = reader.get_header()
        assert header.profile == 'ros2'
        summary = reader.get_summary()
        schemas = {s.name: s for s in summary.schemas.values()}
        assert set(schemas) == {'sensor_msgs/msg/Temperature', 'skintrace_msgs/msg/HeatingPower'}
        assert all(s.encoding == 'ros2msg' for s in schemas.values())
        assert schemas['sensor_msgs/msg/Temperature'].data.decode() == \
            schema.message_definition('sensor_msgs/msg/Temperature', SHARE)[1]
        chans = {c.topic: c for c in summary.channels.values()}
        for c in chans.values():
            assert c.message_encoding == 'cdr'
            assert set(c.metadata) == {'offered_qos_profiles', 'topic_type_hash'}
            assert c.metadata['topic_type_hash'].startswith('RIHS01_')
        loaded = yaml.safe_load(chans['/heating/power'].metadata['offered_qos_profiles'])
        assert loaded[0]['reliability'] == 'reliable' and loaded[0]['history'] == 'keep_last'
        assert loaded[0]['deadline'] == {'sec': 9223372036, 'nsec': 854775807}
        assert summary.statistics.message_count == 100
        assert summary.statistics.chunk_count == len(summary.chunk_indexes) > 5
        assert all(ci.compression == '' for ci in summary.chunk_indexes)
        metas = [m for m in reader.iter_metadata() if m.name == 'rosbag2']
        assert len(metas) == 2  # at open and at close; readers take the last
        last = yaml.safe_load(metas[-1].metadata['serialized_metadata'])
        assert last == meta_yaml['rosbag2_bagfile_information']
        assert yaml.safe_load(metas[0].metadata['serialized_metadata'])['message_count'] == 0
        msgs = list(reader.iter_messages(log_time_order=False))
    assert len(msgs) == 100
    first_t = [m for _, c, m in msgs if c.topic == '/pipe/temperature'][0]
    assert (first_t.log_time, first_t.publish_time) == (1_000_000_000, 1_000_000_000 - 7)
    seqs = [m.sequence for _, c, m in msgs if c.topic == '/heating/power']
    assert seqs == list(range(1, 51))


@needs_share
def test_rosbags_reads_the_bag_directory(tmp_path, typestore):
    from rosbags.rosbag2 import Reader
    bag = write_bag(tmp_path / 'r', typestore, n=30)
    with Reader(bag) as r:
        assert r.message_count == 60
        conns = {c.topic: c for c in r.connections}
        assert conns['/pipe/temperature'].msgtype == 'sensor_msgs/msg/Temperature'
        assert conns['/heating/power'].digest == \
            typestore.hash_rihs01('skintrace_msgs/msg/HeatingPower')
        q = conns['/pipe/temperature'].ext.offered_qos_profiles[0]
        assert q.reliability.name == 'BEST_EFFORT' and q.depth == 5
        temps, powers = [], []
        for c, t, raw in r.messages():
            m = typestore.deserialize_cdr(raw, c.msgtype)
            (temps if c.topic == '/pipe/temperature' else powers).append((t, m))
    assert [m.temperature for _, m in temps] == [20.0 + 0.5 * i for i in range(30)]
    assert [m.header.stamp.sec for _, m in temps] == list(range(30))
    assert [m.power_w for _, m in powers] == [100.0 * i for i in range(30)]
    assert [m.limited for _, m in powers] == [bool(i % 2) for i in range(30)]
    assert powers[3][0] == 1_000_000_000 + 3 * 10_000_000 + 1000


@needs_share
def test_rosbags_anyreader_decodes_from_the_bag_schemas_alone(tmp_path, typestore):
    """The schemas are complete: a reader without skintrace_msgs decodes the bag."""
    from rosbags.highlevel import AnyReader
    bag = write_bag(tmp_path / 'any', typestore, n=5)
    with AnyReader([bag]) as r:
        values = [r.deserialize(raw, c.msgtype).power_w
                  for c, _, raw in r.messages() if c.topic == '/heating/power']
    assert values == [100.0 * i for i in range(5)]


@needs_share
def test_zstd_chunks_round_trip(tmp_path, typestore):
    from rosbags.rosbag2 import Reader
    bag = write_bag(tmp_path / 'z', typestore, n=40, compression='zstd')
    with open(bag / 'z_0.mcap', 'rb') as f:
        assert {ci.compression for ci in make_reader(f).get_summary().chunk_indexes} == {'zstd'}
    assert read_info(bag).message_count == 80
    with Reader(bag) as r:
        assert sum(1 for _ in r.messages()) == 80


def test_writer_refuses_bad_use(tmp_path):
    (tmp_path / 'full').mkdir()
    (tmp_path / 'full' / 'x').write_text('x')
    with pytest.raises(BagWriterError):
        BagWriter(tmp_path / 'full')
    with pytest.raises(BagWriterError):
        BagWriter(tmp_path / 'c', chunk_size=0)
    with pytest.raises(BagWriterError):
        BagWriter(tmp_path / 'd', compression='gzip')
    w = BagWriter(tmp_path / 'ok', share_dirs=[str(tmp_path)])
    w.add_topic('/a', 'nope_msgs/msg/Thing')          # no definition: still a bag
    w.add_topic('/a', 'nope_msgs/msg/Thing')          # idempotent
    with pytest.raises(BagWriterError):
        w.add_topic('/a', 'nope_msgs/msg/Other')
    with pytest.raises(BagWriterError):
        w.add_topic('relative', 'nope_msgs/msg/Thing')
    with pytest.raises(BagWriterError):
        w.write('/unknown', b'\x00\x01\x00\x00', 1)
    with pytest.raises(BagWriterError):
        w.write('/a', b'\x00\x01\x00\x00', -5)
    w.write('/a', b'\x00\x01\x00\x00', 5)
    w.close()
    w.close()  # idempotent
    with pytest.raises(BagWriterError):
        w.write('/a', b'\x00\x01\x00\x00', 6)
    info = read_info(tmp_path / 'ok')
    assert info.topics['/a'].schema_encoding == 'unknown' and info.message_count == 1


def test_empty_bag_is_a_valid_bag(tmp_path):
    from rosbags.rosbag2 import Reader
    BagWriter(tmp_path / 'empty').close()
    info = read_info(tmp_path / 'empty')
    assert info.message_count == 0 and not info.truncated and info.topics == {}
    with Reader(tmp_path / 'empty') as r:
        assert r.message_count == 0


# ---------------------------------------------------------------------------
# reader: cut-short files (what SIGKILL leaves), corrupt and foreign files
# ---------------------------------------------------------------------------
@needs_share
def test_flushed_messages_survive_an_abandoned_writer(tmp_path, typestore):
    """The file as a killed process leaves it: the flushed chunks, nothing after."""
    w = BagWriter(tmp_path / 'k', chunk_size=10**9, share_dirs=SHARE)
    w.add_topic('/heating/power', 'skintrace_msgs/msg/HeatingPower')
    for i in range(20):
        w.write('/heating/power', cdr(typestore, power(typestore, i)), 10 + i)
    w.flush()
    for i in range(20, 25):
        w.write('/heating/power', cdr(typestore, power(typestore, i)), 10 + i)
    assert w.pending_messages == 5
    shutil.copytree(tmp_path / 'k', tmp_path / 'snapshot')  # before close()
    w.close()
    snap = tmp_path / 'snapshot'
    (snap / 'k_0.mcap').rename(snap / 'snapshot_0.mcap')
    meta = yaml.safe_load((snap / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    meta['relative_file_paths'] = ['snapshot_0.mcap']
    (snap / 'metadata.yaml').write_text(yaml.safe_dump({'rosbag2_bagfile_information': meta}))
    assert meta['message_count'] == 20   # metadata.yaml rewritten at the flush
    info = read_info(snap)
    assert info.truncated and info.message_count == 20
    assert any('without an MCAP footer' in p for p in info.problems)
    values = [typestore.deserialize_cdr(m.data, m.type).power_w
              for m in open_bag(snap).messages()]
    assert values == [100.0 * i for i in range(20)]


@needs_share
def test_every_cut_reads_exactly_the_complete_chunks(tmp_path, typestore):
    bag = write_bag(tmp_path / 'full', typestore, n=60, chunk_size=2048)
    data = (bag / 'full_0.mcap').read_bytes()
    with open(bag / 'full_0.mcap', 'rb') as f:
        reader = make_reader(f)
        chunks = reader.get_summary().chunk_indexes
        times = [m.log_time for _, _, m in reader.iter_messages()]
    assert len(chunks) > 5
    # log times increase strictly, so a chunk's messages are those in its time range
    ends = [(ci.chunk_start_offset + ci.chunk_length,
             sum(ci.message_start_time <= t <= ci.message_end_time for t in times))
            for ci in chunks]
    assert sum(n for _, n in ends) == 120
    header_end = chunks[0].chunk_start_offset
    cut_dir = tmp_path / 'cut'
    cut_dir.mkdir()
    for cut in list(range(header_end - 300, len(data), 89)) + [len(data) - 9, len(data) - 1]:
        target = cut_dir / f'c{cut}.mcap'
        target.write_bytes(data[:cut])
        info = read_info(target)
        got = sum(1 for _ in open_bag(target).messages())
        assert got == info.message_count
        if cut < ends[-1][0]:
            assert info.truncated, cut
            assert got == sum(n for end, n in ends if end <= cut), cut
            assert info.chunk_count == sum(1 for end, _ in ends if end <= cut)
        else:
            assert got == 120


@needs_share
def test_a_real_sigkill_of_a_writing_process(tmp_path):
    """A child process writes, flushes, writes more and is SIGKILLed mid-chunk."""
    script = textwrap.dedent(f'''
        import os, signal
        from skintrace_bringup.bag.writer import BagWriter
        w = BagWriter({str(tmp_path / "killed")!r}, chunk_size=512,
                      share_dirs={SHARE!r})
        w.add_topic('/clock', 'rosgraph_msgs/msg/Clock')
        for i in range(1000):
            # a Clock message: CDR header + sec + nanosec
            w.write('/clock', bytes([0, 1, 0, 0]) + i.to_bytes(4, 'little') + bytes(4), i)
            if i == 777:
                os.kill(os.getpid(), signal.SIGKILL)
    ''')
    # the child imports what this process imports (its import path as PYTHONPATH)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    proc = subprocess.run([sys.executable, '-c', script], env=env, timeout=60)
    assert proc.returncode == -signal.SIGKILL
    info = read_info(tmp_path / 'killed')
    assert info.truncated
    flushed = yaml.safe_load((tmp_path / 'killed' / 'metadata.yaml').read_text())[
        'rosbag2_bagfile_information']['message_count']
    secs = [int.from_bytes(m.data[4:8], 'little') for m in open_bag(tmp_path / 'killed').messages()]
    # every chunk written before the kill is there, in order; only the chunk in
    # progress (< 512 bytes of records: 512 / 39 < 14 messages) is lost
    assert secs == list(range(len(secs)))
    assert len(secs) >= flushed and 778 - len(secs) <= 14
    # rosbags wants a complete file; rewrite_bag makes one of what was readable
    from rosbags.rosbag2 import Reader
    meta = rewrite_bag(tmp_path / 'killed', tmp_path / 'repaired')
    assert meta['message_count'] == len(secs)
    with Reader(tmp_path / 'repaired') as r:
        assert [int.from_bytes(raw[4:8], 'little') for _, _, raw in r.messages()] == secs
        assert r.connections[0].msgtype == 'rosgraph_msgs/msg/Clock'


def test_not_a_bag_is_a_one_line_bag_error(tmp_path):
    (tmp_path / 'garbage.mcap').write_bytes(b'PK\x03\x04' + b'x' * 100)
    (tmp_path / 'empty.mcap').write_bytes(b'')
    (tmp_path / 'short.mcap').write_bytes(b'\x89MC')
    sql = tmp_path / 'sqlbag'
    sql.mkdir()
    (sql / 'metadata.yaml').write_text(yaml.safe_dump(
        {'rosbag2_bagfile_information': {'version': 5, 'storage_identifier': 'sqlite3',
                                         'relative_file_paths': ['sqlbag_0.db3']}}))
    (sql / 'sqlbag_0.db3').write_bytes(b'SQLite format 3\x00')
    (tmp_path / 'emptydir').mkdir()
    for p in ['garbage.mcap', 'empty.mcap', 'short.mcap', 'sqlbag', 'emptydir', 'missing']:
        with pytest.raises(BagError) as exc:
            read_info(tmp_path / p)
        assert '\n' not in str(exc.value)
    with pytest.raises(BagError, match='sqlite3'):
        read_info(sql)


def test_foreign_mcap_profile_is_refused(tmp_path):
    from mcap.writer import Writer
    with open(tmp_path / 'foxglove.mcap', 'wb') as f:
        w = Writer(f)
        w.start(profile='', library='test')
        sid = w.register_schema('Thing', 'jsonschema', b'{}')
        cid = w.register_channel('/thing', 'json', sid)
        w.add_message(cid, log_time=1, data=b'{}', publish_time=1)
        w.finish()
    with pytest.raises(BagError, match='not a ROS 2 bag'):
        read_info(tmp_path / 'foxglove.mcap')


@needs_share
def test_corrupt_chunk_is_detected(tmp_path, typestore):
    bag = write_bag(tmp_path / 'bad', typestore, n=40, chunk_size=2048)
    path = bag / 'bad_0.mcap'
    data = bytearray(path.read_bytes())
    with open(path, 'rb') as f:
        ci = make_reader(f).get_summary().chunk_indexes[1]
    data[ci.chunk_start_offset + ci.chunk_length - 20] ^= 0xFF
    path.write_bytes(bytes(data))
    reader = open_bag(bag)         # the summary is intact: info works
    with pytest.raises(BagError, match='corrupt'):
        list(reader.messages())
    # without the summary (cut off), the linear read stops at the bad chunk
    (tmp_path / 'nosummary.mcap').write_bytes(bytes(data[:ci.chunk_start_offset + 5000]))
    info = read_info(tmp_path / 'nosummary.mcap')
    assert info.truncated and any('corrupt chunk' in p for p in info.problems)
    assert info.chunk_count == 1


# ---------------------------------------------------------------------------
# with rclpy: what rclpy serializes reads back equal
# ---------------------------------------------------------------------------
@pytest.mark.ros
@needs_share
def test_rclpy_messages_round_trip(tmp_path):
    rclpy_ser = pytest.importorskip('rclpy.serialization')
    from skintrace_msgs.msg import ControllerState
    from skintrace_bringup.bag.decode import deserialize, flatten
    msgs = []
    with BagWriter(tmp_path / 'cs', share_dirs=SHARE) as w:
        w.add_topic('/ladrc_controller/state', 'skintrace_msgs/msg/ControllerState')
        for i in range(10):
            m = ControllerState()
            m.header.stamp.sec = i
            m.mode = 'run'
            m.setpoint_c = 60.0
            m.observer_states = [1.0 * i, 2.0, 3.0]
            m.trip_over_temperature = i == 9
            msgs.append(m)
            w.write('/ladrc_controller/state', rclpy_ser.serialize_message(m), i)
    got = [rclpy_ser.deserialize_message(x.data, ControllerState)
           for x in open_bag(tmp_path / 'cs').messages()]
    assert got == msgs
    flat = flatten(deserialize('skintrace_msgs/msg/ControllerState',
                               next(open_bag(tmp_path / 'cs').messages()).data))
    assert flat['setpoint_c'] == 60.0 and flat['observer_states[2]'] == 3.0
    assert flat['header.stamp'] == 0.0 and 'mode' not in flat
    assert flat['trip_over_temperature'] == 0
