"""A rosbag2 (Jazzy) compatible MCAP bag writer on the ``mcap`` library. Pure Python.

A bag is a directory ``<dir>/`` holding ``metadata.yaml`` (version 9) and
``<dir>_0.mcap`` (profile ``ros2``, schemas ``ros2msg``, channels ``cdr`` with
the ``offered_qos_profiles`` and ``topic_type_hash`` metadata, a ``rosbag2``
metadata record at open and at close). See docs/bags.md.

Chunks and the loss bound
-------------------------
Messages are collected in an in-memory chunk; a chunk is written to the file
(one ``write`` system call per record, no user-space buffering) when its
uncompressed size reaches ``chunk_size`` (default 768 KiB, as rosbag2) or when
``flush()`` is called (the recorder calls it on a timer). A process killed with
SIGKILL therefore loses at most the chunk in progress: fewer than
``chunk_size`` bytes of records, and no more than what arrived since the last
``flush()``. Everything written before survives (it is in the OS page cache; only
a power loss before the kernel writes it back can lose more). ``metadata.yaml``
is written at open and rewritten (atomically: temp file + rename) after every
flush, so on a killed bag it describes what was already on disk. ``close()``
writes the last chunk, the summary section (schemas, channels, statistics,
chunk and metadata indexes), the footer and the final metadata.yaml.

Usage::

    with BagWriter('out/run1') as bag:
        bag.add_topic('/pipe/temperature', 'sensor_msgs/msg/Temperature',
                      qos_profiles=[...], type_hash='RIHS01_...')
        bag.write('/pipe/temperature', cdr_bytes, log_time_ns, publish_time_ns)
"""

import os

import yaml
from mcap.writer import CompressionType, Writer

from . import qos as qos_mod
from . import schema as schema_mod

DEFAULT_CHUNK_SIZE = 768 * 1024
METADATA_FILE = 'metadata.yaml'
METADATA_VERSION = 9
ROS_DISTRO = 'jazzy'
LIBRARY = 'skintrace_bringup.bag (mcap-python {})'
# Bytes of a Message record besides its data: opcode, length, channel id,
# sequence, log time, publish time.
_MESSAGE_OVERHEAD = 1 + 8 + 2 + 4 + 8 + 8


class BagWriterError(ValueError):
    """Bad use of the writer (unknown topic, closed bag, existing directory ...)."""


class _DirectFile:
    """A write-only file without user-space buffering: each write() reaches the OS.

    Not an ``io.RawIOBase`` on purpose, so that mcap's Writer does not wrap it in
    a BufferedWriter (which would hold the tail of a finished chunk in memory).
    """

    def __init__(self, path):
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        self._pos = 0

    def write(self, data):
        view = memoryview(data)
        while view:
            n = os.write(self._fd, view)
            view = view[n:]
            self._pos += n
        return len(data)

    def tell(self):
        return self._pos

    def flush(self):
        pass

    def fsync(self):
        os.fsync(self._fd)

    def close(self):
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


class _Topic:
    __slots__ = ('name', 'type', 'qos_profiles', 'type_hash', 'channel_id', 'count',
                 'flushed_count', 'sequence')

    def __init__(self, name, type_name, qos_profiles, type_hash, channel_id):
        self.name = name
        self.type = type_name
        self.qos_profiles = qos_profiles
        self.type_hash = type_hash
        self.channel_id = channel_id
        self.count = 0
        self.flushed_count = 0
        self.sequence = 0


class BagWriter:
    """Write one rosbag2 MCAP bag directory.

    :param path: the bag directory; created, must not exist (or be empty).
    :param chunk_size: uncompressed chunk size in bytes that triggers a chunk write.
    :param compression: '' (none, the rosbag2 default) or 'zstd' / 'lz4' per chunk.
    :param custom_data: str -> str mapping stored as metadata ``custom_data``.
    :param share_dirs: where to look for .msg/.json files (default: AMENT_PREFIX_PATH).
    :param ros_distro: the ``ros_distro`` field of the metadata.
    """

    def __init__(self, path, chunk_size=DEFAULT_CHUNK_SIZE, compression='',
                 custom_data=None, share_dirs=None, ros_distro=ROS_DISTRO):
        chunk_size = int(chunk_size)
        if chunk_size < 1:
            raise BagWriterError(f'chunk_size must be >= 1 byte, got {chunk_size}')
        comp = {'': CompressionType.NONE, 'none': CompressionType.NONE,
                'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4}.get(
                    str(compression).lower())
        if comp is None:
            raise BagWriterError(f"compression must be '', 'zstd' or 'lz4', got {compression!r}")
        self.path = os.path.abspath(os.fspath(path))
        name = os.path.basename(self.path.rstrip(os.sep))
        if not name:
            raise BagWriterError(f'not a usable bag directory: {path!r}')
        if os.path.exists(self.path):
            if not os.path.isdir(self.path) or os.listdir(self.path):
                raise BagWriterError(f'bag directory exists and is not empty: {self.path}')
        else:
            os.makedirs(self.path)
        self.file_name = f'{name}_0.mcap'
        self.mcap_path = os.path.join(self.path, self.file_name)
        self.metadata_path = os.path.join(self.path, METADATA_FILE)
        self.chunk_size = chunk_size
        self.compression = comp
        self.custom_data = {str(k): str(v) for k, v in (custom_data or {}).items()}
        self.ros_distro = ros_distro
        self._share_dirs = share_dirs
        self._topics = {}
        self._schemas = {}
        self._start_ns = None
        self._end_ns = None
        self._flushed_start_ns = None
        self._flushed_end_ns = None
        self._pending_bytes = 0
        self._pending_messages = 0
        self._chunks = 0
        self._closed = False
        self._file = _DirectFile(self.mcap_path)
        import mcap
        version = getattr(mcap, '__version__', None)
        if version is None:
            from importlib.metadata import version as _v
            version = _v('mcap')
        # chunk_size is ours to enforce (so we know when data is on disk): the
        # library's own threshold is set out of reach.
        self._mcap = Writer(self._file, chunk_size=2**62, compression=comp,
                            enable_crcs=True)
        self._mcap.start(profile='ros2', library=LIBRARY.format(version))
        self._mcap.add_metadata('rosbag2', {'serialized_metadata': self._serialized()})
        self._write_metadata_file(final=False)

    # -- topics ---------------------------------------------------------------
    def add_topic(self, name, type_name, qos_profiles=(), type_hash=None,
                  schema_encoding=None, schema_text=None):
        """Declare a topic. Idempotent for the same name and type.

        :param qos_profiles: the publishers' offered profiles (rclpy QoSProfile or
            version-9 dicts), stored in the channel metadata and metadata.yaml.
        :param type_hash: ``RIHS01_...``; default: from the installed ``<Type>.json``.
        :param schema_text: the ros2msg definition; default: from the installed .msg files.
        """
        self._check_open()
        if not isinstance(name, str) or not name.startswith('/'):
            raise BagWriterError(f'topic name must be an absolute name, got {name!r}')
        type_name = schema_mod.full_type(type_name)
        old = self._topics.get(name)
        if old is not None:
            if old.type != type_name:
                raise BagWriterError(
                    f'topic {name} already has type {old.type}, not {type_name}')
            return
        profiles = [qos_mod.profile_to_dict(p) for p in qos_profiles]
        if type_hash is None:
            type_hash = schema_mod.type_hash(type_name, self._share_dirs)
        schema_id = self._schemas.get(type_name)
        if schema_id is None:
            if schema_text is None:
                try:
                    schema_encoding, schema_text = schema_mod.message_definition(
                        type_name, self._share_dirs)
                except schema_mod.SchemaNotFoundError:
                    # As rosbag2: a bag without the definition is still a bag.
                    schema_encoding, schema_text = 'unknown', ''
            elif schema_encoding is None:
                schema_encoding = 'ros2msg'
            data = schema_text.encode('utf-8')
            schema_id = self._mcap.register_schema(type_name, schema_encoding, data)
            self._schemas[type_name] = schema_id
            self._pending_bytes += 9 + 2 + 4 + len(type_name) + 4 + len(schema_encoding) \
                + 4 + len(data)
        metadata = {'offered_qos_profiles': qos_mod.dump_profiles(profiles),
                    'topic_type_hash': str(type_hash or '')}
        channel_id = self._mcap.register_channel(name, 'cdr', schema_id, metadata)
        self._pending_bytes += 9 + 2 + 2 + 4 + len(name) + 4 + 3 + 4 + sum(
            8 + len(k) + len(v) for k, v in metadata.items())
        self._topics[name] = _Topic(name, type_name, profiles, str(type_hash or ''),
                                    channel_id)

    def has_topic(self, name):
        return name in self._topics

    # -- messages -------------------------------------------------------------
    def write(self, topic, data, log_time_ns, publish_time_ns=None):
        """Append one serialized (CDR) message. Times in nanoseconds of the clock in use."""
        self._check_open()
        t = self._topics.get(topic)
        if t is None:
            raise BagWriterError(f'unknown topic {topic!r}: add_topic() it first')
        log_time_ns = int(log_time_ns)
        publish_time_ns = log_time_ns if publish_time_ns is None else int(publish_time_ns)
        if log_time_ns < 0 or publish_time_ns < 0:
            raise BagWriterError(
                f'negative time: log {log_time_ns} ns, publish {publish_time_ns} ns')
        data = bytes(data)
        t.sequence = (t.sequence + 1) & 0xFFFFFFFF
        self._mcap.add_message(t.channel_id, log_time=log_time_ns, data=data,
                               publish_time=publish_time_ns, sequence=t.sequence)
        t.count += 1
        self._pending_messages += 1
        self._pending_bytes += _MESSAGE_OVERHEAD + len(data)
        if self._start_ns is None or log_time_ns < self._start_ns:
            self._start_ns = log_time_ns
        if self._end_ns is None or log_time_ns > self._end_ns:
            self._end_ns = log_time_ns
        if self._pending_bytes >= self.chunk_size:
            self.flush()

    def flush(self):
        """Write the chunk in progress to the file and rewrite metadata.yaml.

        A no-op when no message is pending. After it returns, every message
        written so far survives a SIGKILL of this process.
        """
        self._check_open()
        if self._pending_messages == 0:
            return False
        self._mcap.flush()
        self._chunks += 1
        self._pending_bytes = 0
        self._pending_messages = 0
        for t in self._topics.values():
            t.flushed_count = t.count
        self._flushed_start_ns, self._flushed_end_ns = self._start_ns, self._end_ns
        self._write_metadata_file(final=False)
        return True

    def close(self):
        """Finish the bag: last chunk, rosbag2 metadata record, summary, footer,
        final metadata.yaml. Returns the metadata dict. Safe to call twice."""
        if self._closed:
            return self.metadata()
        if self._pending_messages:
            self._mcap.flush()
            self._chunks += 1
        self._pending_bytes = self._pending_messages = 0
        for t in self._topics.values():
            t.flushed_count = t.count
        self._flushed_start_ns, self._flushed_end_ns = self._start_ns, self._end_ns
        try:
            self._mcap.add_metadata('rosbag2', {'serialized_metadata': self._serialized()})
            self._mcap.finish()
            try:
                self._file.fsync()
            except OSError:
                pass
        finally:
            self._file.close()
            self._closed = True
        self._write_metadata_file(final=True)
        return self.metadata()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    # -- state ----------------------------------------------------------------
    @property
    def closed(self):
        return self._closed

    @property
    def message_count(self):
        return sum(t.count for t in self._topics.values())

    @property
    def counts(self):
        """topic -> messages written (including the chunk in progress)."""
        return {name: t.count for name, t in self._topics.items()}

    @property
    def pending_messages(self):
        """Messages in the chunk in progress (what a SIGKILL now would lose)."""
        return self._pending_messages

    @property
    def chunk_count(self):
        return self._chunks

    def metadata(self, flushed_only=False):
        """The ``rosbag2_bagfile_information`` body (version 9, rosbag2 field order)."""
        if flushed_only:
            start, end = self._flushed_start_ns, self._flushed_end_ns
            counts = {n: t.flushed_count for n, t in self._topics.items()}
        else:
            start, end = self._start_ns, self._end_ns
            counts = {n: t.count for n, t in self._topics.items()}
        start = 0 if start is None else start
        duration = 0 if end is None else end - start
        total = sum(counts.values())
        topics = []
        for name, t in self._topics.items():
            topics.append({
                'topic_metadata': {
                    'name': name,
                    'type': t.type,
                    'serialization_format': 'cdr',
                    'offered_qos_profiles': [dict(p) for p in t.qos_profiles],
                    'type_description_hash': t.type_hash,
                },
                'message_count': counts[name],
            })
        return {
            'version': METADATA_VERSION,
            'storage_identifier': 'mcap',
            'duration': {'nanoseconds': duration},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': total,
            'topics_with_message_count': topics,
            'compression_format': '',
            'compression_mode': '',
            'relative_file_paths': [self.file_name],
            'files': [{
                'path': self.file_name,
                'starting_time': {'nanoseconds_since_epoch': start},
                'duration': {'nanoseconds': duration},
                'message_count': total,
            }],
            'custom_data': dict(self.custom_data),
            'ros_distro': self.ros_distro,
        }

    # -- internals ------------------------------------------------------------
    def _check_open(self):
        if self._closed:
            raise BagWriterError(f'bag {self.path} is closed')

    def _serialized(self):
        return dump_yaml(self.metadata(flushed_only=True))

    def _write_metadata_file(self, final):
        body = self.metadata(flushed_only=not final)
        text = dump_yaml({'rosbag2_bagfile_information': body})
        tmp = f'{self.metadata_path}.tmp.{os.getpid()}'
        with open(tmp, 'w', encoding='utf-8') as f:
            f.write(text)
        os.replace(tmp, self.metadata_path)


def dump_yaml(data):
    """Block-style YAML with the keys in the given order (as yaml-cpp emits them)."""
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=False,
                          allow_unicode=True, width=1000)


def rewrite_bag(src, dst, topics=None, chunk_size=DEFAULT_CHUNK_SIZE):
    """Copy the readable part of bag ``src`` into a new, complete bag ``dst``.

    For a bag cut short by a SIGKILL (no summary, no footer): the result has
    them, so readers that need a complete file (rosbags, ``ros2 bag``) take it.
    Topics keep their type, QoS profiles, type hash and schema. Returns the
    metadata dict of the new bag.
    """
    from .reader import open_bag
    reader = open_bag(src)
    wanted = None if topics is None else set(topics)
    custom = (reader.info.metadata or {}).get('custom_data') or {}
    with BagWriter(dst, chunk_size=chunk_size,
                   custom_data=custom if isinstance(custom, dict) else None) as out:
        for t in reader.info.topics.values():
            if wanted is not None and t.name not in wanted:
                continue
            text = t.schema_text or None
            out.add_topic(t.name, t.type, qos_profiles=t.qos_profiles,
                          type_hash=t.type_hash or None,
                          schema_encoding=t.schema_encoding if text else None,
                          schema_text=text)
        for m in reader.messages(None if wanted is None else sorted(wanted)):
            out.write(m.topic, m.data, m.log_time_ns, m.publish_time_ns)
    return out.metadata()
