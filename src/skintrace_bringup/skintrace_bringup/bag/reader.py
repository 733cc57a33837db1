"""Read rosbag2 MCAP bags (directory or single ``.mcap`` file). Pure Python, no rclpy.

- ``read_info(path) -> BagInfo``: topics, types, counts, start/end/duration,
  storage, and whether the file was cut short (``truncated``) with the reasons
  in ``problems``.
- ``BagReader(path).messages(topics=None)`` yields ``BagMessage(topic,
  log_time_ns, publish_time_ns, type, data)`` with the raw CDR bytes, in log-time
  order for a complete file, in file order for a cut-short one.

A file cut short by a SIGKILL of the recorder has no summary and footer and may
end inside a record: it is read linearly and everything up to the last complete
record (chunks are checked against their CRC) is returned; ``truncated`` is
True. A file that is not MCAP, an MCAP that is not a ROS 2 bag (profile other
than ``ros2``) or a bag in another storage (sqlite3) raise ``BagError`` (a
ValueError) with a one-line reason.
"""

import io
import os
import struct
from collections import namedtuple
from dataclasses import dataclass, field

import yaml
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import SeekingReader
from mcap.records import Channel, Chunk, Footer, Header, Message, Metadata, Schema
from mcap.data_stream import ReadDataStream
from mcap.stream_reader import breakup_chunk

from . import qos as qos_mod

MAGIC = b'\x89MCAP0\r\n'
METADATA_FILE = 'metadata.yaml'

BagMessage = namedtuple('BagMessage', 'topic log_time_ns publish_time_ns type data')


class BagError(ValueError):
    """The path is not a readable rosbag2 MCAP bag (one-line reason)."""


@dataclass
class TopicInfo:
    name: str
    type: str
    count: int = 0
    qos_profiles: list = field(default_factory=list)
    type_hash: str = ''
    serialization_format: str = 'cdr'
    schema_encoding: str = ''
    schema_text: str = field(default='', repr=False)

    def as_dict(self):
        return {'name': self.name, 'type': self.type, 'count': self.count,
                'serialization_format': self.serialization_format,
                'type_hash': self.type_hash, 'qos_profiles': self.qos_profiles}


@dataclass
class BagInfo:
    path: str
    files: list
    storage: str = 'mcap'
    profile: str = ''
    library: str = ''
    topics: dict = field(default_factory=dict)
    message_count: int = 0
    start_ns: int = 0
    end_ns: int = 0
    chunk_count: int = 0
    truncated: bool = False
    problems: list = field(default_factory=list)
    metadata: dict = field(default=None, repr=False)

    @property
    def duration_ns(self):
        return max(0, self.end_ns - self.start_ns) if self.message_count else 0

    def as_dict(self):
        return {
            'path': self.path, 'storage': self.storage, 'files': list(self.files),
            'profile': self.profile, 'library': self.library,
            'message_count': self.message_count,
            'start_ns': self.start_ns if self.message_count else None,
            'end_ns': self.end_ns if self.message_count else None,
            'duration_s': self.duration_ns * 1e-9,
            'chunk_count': self.chunk_count,
            'truncated': self.truncated, 'problems': list(self.problems),
            'topics': [t.as_dict() for t in self.topics.values()],
        }


# ---------------------------------------------------------------------------
# one MCAP file
# ---------------------------------------------------------------------------
class _McapFile:
    """The content of one .mcap file, from its summary or from a linear scan."""

    def __init__(self, path):
        self.path = path
        self.schemas = {}
        self.channels = {}
        self.counts = {}
        self.start_ns = None
        self.end_ns = None
        self.header = None
        self.rosbag2_metadata = None
        self.chunk_count = 0
        self.truncated = False
        self.problems = []
        self.linear = False
        try:
            self.size = os.path.getsize(path)
        except OSError as exc:
            raise BagError(f'cannot read {path}: {exc.strerror}') from None
        with open(path, 'rb') as f:
            head = f.read(len(MAGIC))
            if len(head) < len(MAGIC):
                if MAGIC.startswith(head) and head:
                    raise BagError(f'{path}: truncated before the end of the MCAP magic')
                raise BagError(f'{path}: empty or not an MCAP file')
            if head != MAGIC:
                raise BagError(f'{path}: not an MCAP file (bad magic bytes)')
            if not self._from_summary(f):
                self.linear = True
                self._scan_all(f)
        if self.header is None:
            raise BagError(f'{path}: truncated or corrupt before the MCAP header record')
        if self.header.profile != 'ros2':
            raise BagError(f'{path}: not a ROS 2 bag (MCAP profile {self.header.profile!r}, '
                           "expected 'ros2')")

    # -- summary path --------------------------------------------------------
    def _from_summary(self, f):
        if self.size < 2 * len(MAGIC) + 9:
            return False
        f.seek(self.size - len(MAGIC))
        if f.read(len(MAGIC)) != MAGIC:
            return False
        try:
            f.seek(0)
            reader = SeekingReader(f, validate_crcs=True)
            summary = reader.get_summary()
            if summary is None or summary.statistics is None:
                self.problems.append('no summary section: read linearly')
                return False
            header = reader.get_header()
            metas = [m for m in reader.iter_metadata() if m.name == 'rosbag2']
        except (McapError, ValueError, struct.error, EOFError, OSError, UnicodeDecodeError) as exc:
            self.problems.append(f'summary section unreadable ({exc or type(exc).__name__}): '
                                 'read linearly')
            return False
        self.header = header
        self.schemas = dict(summary.schemas)
        self.channels = dict(summary.channels)
        stats = summary.statistics
        self.counts = {cid: int(n) for cid, n in stats.channel_message_counts.items()}
        for cid in self.channels:
            self.counts.setdefault(cid, 0)
        if stats.message_count:
            self.start_ns = stats.message_start_time
            self.end_ns = stats.message_end_time
        self.chunk_count = stats.chunk_count
        if metas:
            self.rosbag2_metadata = _parse_serialized(metas[-1], self.problems)
        return True

    # -- linear path ---------------------------------------------------------
    def _records(self, f):
        """Yield (offset, record) of the data section; stops at the footer or at the
        first incomplete/corrupt record (sets truncated and a problem)."""
        f.seek(len(MAGIC))
        pos = len(MAGIC)
        while True:
            if pos == self.size:
                self.truncated = True
                self.problems.append(
                    f'file ends after {pos} bytes without an MCAP footer '
                    '(recording interrupted): read up to the last complete record')
                return
            hdr = f.read(9)
            if len(hdr) < 9:
                self._cut(pos, 'inside a record header')
                return
            opcode, length = struct.unpack('<BQ', hdr)
            if pos + 9 + length > self.size:
                self._cut(pos, f'inside a {_opname(opcode)} record')
                return
            body = f.read(length)
            try:
                records = self._parse(opcode, body)
            except Exception as exc:  # noqa: BLE001 - any decoding failure is corruption
                self.truncated = True
                self.problems.append(
                    f'corrupt {_opname(opcode)} record at byte {pos} '
                    f'({exc or type(exc).__name__}): read up to the record before it')
                return
            pos += 9 + length
            for rec in records:
                yield rec
            if opcode == Opcode.FOOTER:
                return

    def _cut(self, pos, where):
        self.truncated = True
        self.problems.append(
            f'file cut short at byte {self.size} {where} starting at byte {pos} '
            '(recording interrupted): read up to the last complete record')

    @staticmethod
    def _parse(opcode, body):
        stream = ReadDataStream(io.BytesIO(body))
        if opcode == Opcode.CHUNK:
            chunk = Chunk.read(stream)
            return [chunk] + breakup_chunk(chunk, validate_crc=True)
        if opcode == Opcode.MESSAGE:
            return [Message.read(stream, len(body))]
        reader = {Opcode.HEADER: Header, Opcode.SCHEMA: Schema, Opcode.CHANNEL: Channel,
                  Opcode.METADATA: Metadata, Opcode.FOOTER: Footer}.get(opcode)
        return [reader.read(stream)] if reader else []

    def _scan_all(self, f):
        first = True
        for rec in self._records(f):
            if first:
                if not isinstance(rec, Header):
                    raise BagError(f'{self.path}: no MCAP header record at the start')
                first = False
            if isinstance(rec, Header):
                self.header = rec
            elif isinstance(rec, Schema):
                self.schemas[rec.id] = rec
            elif isinstance(rec, Channel):
                self.channels[rec.id] = rec
                self.counts.setdefault(rec.id, 0)
            elif isinstance(rec, Chunk):
                self.chunk_count += 1
            elif isinstance(rec, Message):
                self.counts[rec.channel_id] = self.counts.get(rec.channel_id, 0) + 1
                t = rec.log_time
                self.start_ns = t if self.start_ns is None else min(self.start_ns, t)
                self.end_ns = t if self.end_ns is None else max(self.end_ns, t)
            elif isinstance(rec, Metadata) and rec.name == 'rosbag2':
                self.rosbag2_metadata = _parse_serialized(rec, self.problems)

    # -- messages ------------------------------------------------------------
    def iter_raw(self, topics=None):
        """Yield (channel, message) pairs."""
        with open(self.path, 'rb') as f:
            if not self.linear:
                reader = SeekingReader(f, validate_crcs=True)
                try:
                    for _schema, channel, message in reader.iter_messages(
                            topics=topics, log_time_order=True):
                        yield channel, message
                except (McapError, ValueError, struct.error, EOFError) as exc:
                    raise BagError(f'{self.path}: corrupt data ({exc or type(exc).__name__})') \
                        from None
                return
            channels = {}
            self.problems, problems = [], self.problems  # scan again quietly
            try:
                for rec in self._records(f):
                    if isinstance(rec, Channel):
                        channels[rec.id] = rec
                    elif isinstance(rec, Message):
                        channel = channels.get(rec.channel_id) or self.channels.get(
                            rec.channel_id)
                        if channel is None:
                            continue
                        if topics is None or channel.topic in topics:
                            yield channel, rec
            finally:
                self.problems = problems


def _opname(opcode):
    try:
        return Opcode(opcode).name.lower()
    except ValueError:
        return f'unknown (opcode {opcode:#x})'


def _parse_serialized(meta, problems):
    text = meta.metadata.get('serialized_metadata', '')
    if not text:
        return None
    try:
        data = qos_mod.safe_load(text)
    except yaml.YAMLError as exc:
        problems.append(f'rosbag2 metadata record is not valid YAML ({exc.__class__.__name__})')
        return None
    return data if isinstance(data, dict) else None


# ---------------------------------------------------------------------------
# the bag
# ---------------------------------------------------------------------------
def _load_metadata_yaml(path, problems):
    try:
        with open(path, encoding='utf-8') as f:
            data = qos_mod.safe_load(f)
    except yaml.YAMLError as exc:
        problems.append(f'metadata.yaml is not valid YAML ({exc.__class__.__name__})')
        return None
    except (OSError, UnicodeDecodeError) as exc:
        problems.append(f'metadata.yaml unreadable ({exc})')
        return None
    if not isinstance(data, dict) or not isinstance(
            data.get('rosbag2_bagfile_information'), dict):
        problems.append('metadata.yaml has no rosbag2_bagfile_information mapping')
        return None
    return data['rosbag2_bagfile_information']


class BagReader:
    """A rosbag2 MCAP bag: a directory with metadata.yaml and .mcap files, or one .mcap."""

    def __init__(self, path):
        path = os.fspath(path)
        self.path = os.path.abspath(path)
        problems = []
        metadata = None
        if os.path.isdir(self.path):
            meta_path = os.path.join(self.path, METADATA_FILE)
            if os.path.isfile(meta_path):
                metadata = _load_metadata_yaml(meta_path, problems)
            files = None
            if metadata is not None:
                storage = metadata.get('storage_identifier', 'mcap')
                if storage != 'mcap':
                    raise BagError(f'{path}: storage {storage!r} is not supported '
                                   '(only mcap bags)')
                version = metadata.get('version')
                if isinstance(version, int) and version > 9:
                    problems.append(f'metadata.yaml version {version} is newer than 9')
                rel = metadata.get('relative_file_paths') or []
                if isinstance(rel, list) and rel:
                    files = [os.path.join(self.path, str(p)) for p in rel]
                    missing = [p for p in files if not os.path.isfile(p)]
                    if missing:
                        raise BagError(f'{path}: bag file missing: {os.path.basename(missing[0])}')
            if files is None:
                files = sorted(os.path.join(self.path, n) for n in os.listdir(self.path)
                               if n.endswith('.mcap'))
                if not files:
                    if any(n.endswith('.db3') for n in os.listdir(self.path)):
                        raise BagError(f'{path}: sqlite3 bag, only mcap bags are supported')
                    raise BagError(f'{path}: no metadata.yaml and no .mcap file: not a bag')
                if metadata is None:
                    problems.append('no usable metadata.yaml: read the .mcap files')
        elif os.path.isfile(self.path):
            if self.path.endswith('.db3'):
                raise BagError(f'{path}: sqlite3 bag, only mcap bags are supported')
            files = [self.path]
        else:
            raise BagError(f'{path}: no such bag (file or directory)')
        self.files = files
        self._parts = [_McapFile(p) for p in files]
        self.info = self._build_info(metadata, problems)

    def _build_info(self, metadata, problems):
        info = BagInfo(path=self.path, files=[os.path.basename(p) for p in self.files])
        info.metadata = metadata
        yaml_topics = {}
        from_yaml = metadata is not None
        if metadata is None:
            for part in self._parts:
                if part.rosbag2_metadata:
                    metadata = part.rosbag2_metadata
            info.metadata = metadata
        if metadata is not None:
            for entry in metadata.get('topics_with_message_count') or []:
                try:
                    tm = entry['topic_metadata']
                    yaml_topics[tm['name']] = (tm, int(entry.get('message_count', 0)))
                except (KeyError, TypeError, ValueError):
                    problems.append('metadata.yaml has a malformed topic entry')
        starts, ends = [], []
        for part in self._parts:
            info.profile = info.profile or part.header.profile
            info.library = info.library or part.header.library
            info.chunk_count += part.chunk_count
            info.truncated = info.truncated or part.truncated
            problems.extend(part.problems)
            if part.start_ns is not None:
                starts.append(part.start_ns)
                ends.append(part.end_ns)
            for cid, ch in part.channels.items():
                schema = part.schemas.get(ch.schema_id)
                type_name = schema.name if schema else ''
                t = info.topics.get(ch.topic)
                if t is None:
                    t = TopicInfo(name=ch.topic, type=type_name,
                                  serialization_format=ch.message_encoding)
                    t.type_hash = ch.metadata.get('topic_type_hash', '')
                    try:
                        t.qos_profiles = qos_mod.load_profiles(
                            ch.metadata.get('offered_qos_profiles', ''))
                    except ValueError as exc:
                        problems.append(f'{ch.topic}: {exc}')
                    if schema is not None:
                        t.schema_encoding = schema.encoding
                        t.schema_text = schema.data.decode('utf-8', 'replace')
                    info.topics[ch.topic] = t
                t.count += part.counts.get(cid, 0)
        for name, (tm, count) in yaml_topics.items():
            t = info.topics.get(name)
            if t is None:
                # Declared in the metadata but no channel in the file (a cut-short file,
                # or a topic that got no message).
                t = TopicInfo(name=name, type=str(tm.get('type', '')),
                              type_hash=str(tm.get('type_description_hash', '') or ''))
                try:
                    t.qos_profiles = qos_mod.load_profiles(tm.get('offered_qos_profiles'),
                                                           int(metadata.get('version', 9)))
                except ValueError:
                    pass
                info.topics[name] = t
        info.message_count = sum(t.count for t in info.topics.values())
        if starts:
            info.start_ns, info.end_ns = min(starts), max(ends)
        if from_yaml:
            declared = metadata.get('message_count')
            if isinstance(declared, int) and declared != info.message_count:
                problems.append(f'metadata.yaml lists {declared} messages, the data holds '
                                f'{info.message_count}')
        info.problems = problems
        return info

    def topics(self):
        return dict(self.info.topics)

    def messages(self, topics=None):
        """Yield BagMessage(topic, log_time_ns, publish_time_ns, type, data)."""
        wanted = None if topics is None else set(topics)
        types = {name: t.type for name, t in self.info.topics.items()}
        for part in self._parts:
            for channel, msg in part.iter_raw(None if wanted is None else sorted(wanted)):
                yield BagMessage(channel.topic, msg.log_time, msg.publish_time,
                                 types.get(channel.topic, ''), msg.data)

    def close(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def open_bag(path):
    """BagReader for a bag directory or a .mcap file (BagError if it is not one)."""
    return BagReader(path)


def read_info(path):
    """BagInfo of a bag directory or .mcap file."""
    return BagReader(path).info
