"""``bag_recorder``: record topics into a rosbag2 (Jazzy) MCAP bag, without rosbag2.

A thin node over :class:`skintrace_bringup.bag.writer.BagWriter`: it subscribes
with ``raw=True`` (no deserialization, so a malformed message cannot crash it)
and hands the CDR bytes to the writer.

- log_time = the node's ROS clock when the message is handled (sim time when
  ``use_sim_time`` is true), publish_time = the DDS source timestamp of the
  publisher (its system clock), as rosbag2 records them.
- QoS: the subscription is adapted to the publishers that
  ``get_publishers_info_by_topic`` reports (reliable only when all of them are,
  transient_local only when all of them are); the offered profiles and the type
  hash go into the bag. Topics of the skintrace graph with a fixed convention
  (sensor-data ``pipe/temperature``, reliable ``heating/*``, ``pipe/state``,
  ``ladrc_controller/state``) are subscribed at start, before their publishers
  appear; ``/clock`` and other topics when a publisher is discovered. A topic's
  graph is polled every ``discovery_period_s`` and the subscription re-created
  if the publishers' QoS asks for it.
- Shutdown (SIGINT / SIGTERM): the last chunk, summary and metadata.yaml are
  written: a complete bag. SIGKILL loses at most the chunk in progress: less
  than ``chunk_size_bytes`` and at most ``flush_interval_s`` of data.
"""

import datetime
import os
import time
import sys

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from skintrace_infra.node_main import run_node
from skintrace_infra.params import declare_all

from .bag_params import BAG_RECORDER, GRAPH_TOPICS
from .bag import qos as qos_mod
from .bag import schema as schema_mod
from .bag.decode import message_class
from .bag.writer import BagWriter

DEFAULT_TOPICS = list(GRAPH_TOPICS)
#: Never recorded when ``topics`` is empty (= everything).
IGNORED = ('/rosout', '/parameter_events')
#: Messages taken from one subscription per callback, besides the one delivered.
DRAIN_MAX = 200


def default_output_dir(now=None):
    """rosbag2's default name: ``rosbag2_YYYY_MM_DD-HH_MM_SS``."""
    now = now or datetime.datetime.now()
    return now.strftime('rosbag2_%Y_%m_%d-%H_%M_%S')


class _Topic:
    __slots__ = ('name', 'type', 'cls', 'sub', 'request', 'convention', 'warned')

    def __init__(self, name, type_name, convention):
        self.name = name
        self.type = type_name
        self.cls = None
        self.sub = None
        self.request = None
        self.convention = convention
        self.warned = False


class BagRecorder(Node):
    """The recorder node; see the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('bag_recorder', **kwargs)
        v = declare_all(self, BAG_RECORDER)
        self.output_dir, topics = v['output_dir'], v['topics']
        self.chunk_size, self.flush_interval = v['chunk_size_bytes'], v['flush_interval_s']
        self.depth, self.discovery_period = v['qos_depth'], v['discovery_period_s']

        self.if_exists = v['if_exists']
        if self.if_exists not in ('fail', 'next'):
            raise ValueError(f"if_exists must be 'fail' or 'next', got {self.if_exists!r}")

        self.record_all = len(topics) == 0
        self.topics = {}
        for name in topics:
            self._want(name)
        # subscribe_last: held back until the other graph topics are matched
        self.hold = self._want(v['subscribe_last']) if v['subscribe_last'] else None
        self.hold_timeout_s = v['hold_timeout_s']
        self.hold_since_ns = time.monotonic_ns()
        path = self.output_dir or default_output_dir()
        if self.if_exists == 'next' and os.path.isdir(path) and os.listdir(path):
            n = 1
            while os.path.exists(f'{path}.{n}') and os.listdir(f'{path}.{n}'):
                n += 1
            self.get_logger().warning(f'{path} exists and is not empty: recording to {path}.{n}')
            path = f'{path}.{n}'
        self.writer = BagWriter(path, chunk_size=self.chunk_size)
        self.errors = 0
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._poll_timer = self.create_timer(self.discovery_period, self._poll, clock=steady)
        self._flush_timer = None
        if self.flush_interval > 0:
            self._flush_timer = self.create_timer(self.flush_interval, self._flush,
                                                  clock=steady)
        self._poll()
        what = 'all topics' if self.record_all else ', '.join(self.topics)
        self.get_logger().info(f'recording to {self.writer.path} ({what})')

    # -- topics ---------------------------------------------------------------
    def _want(self, given):
        try:
            name = self.resolve_topic_name(given)
        except Exception as exc:  # noqa: BLE001 - rclpy raises its own invalid-name errors
            raise ValueError(f'invalid topic name {given!r}: {exc}') from None
        if name in self.topics:
            return self.topics[name]
        type_name, convention = None, None
        for key, (t, conv) in GRAPH_TOPICS.items():
            if key == given or self.resolve_topic_name(key) == name:
                type_name, convention = t, conv
                break
        topic = _Topic(name, type_name, convention)
        self.topics[name] = topic
        return topic

    def _poll(self):
        try:
            if self.record_all:
                for name, _types in self.get_topic_names_and_types():
                    if name not in self.topics and name not in IGNORED:
                        self._want(name)
            if self.hold is not None and self._may_release():
                self.hold = None
            for topic in self.topics.values():
                if topic is not self.hold:
                    self._update(topic)
        except Exception as exc:  # noqa: BLE001 - the graph poll must never kill the node
            self.get_logger().error(f'graph poll failed: {exc}')

    def _may_release(self):
        """May ``subscribe_last`` be subscribed now? Once every other recorded graph
        topic has a matched publisher, or after ``hold_timeout_s`` (then a warning)."""
        waiting = [t.name for t in self.topics.values() if t is not self.hold
                   and t.convention is not None
                   and (t.sub is None or t.sub.get_publisher_count() < 1)]
        if not waiting:
            return True
        if (time.monotonic_ns() - self.hold_since_ns) * 1e-9 >= self.hold_timeout_s:
            self.get_logger().warning(
                f'{self.hold.name}: subscribed after {self.hold_timeout_s:g} s although '
                f'{", ".join(waiting)} had no matched publisher: the bag may miss their start')
            return True
        return False

    def _update(self, topic):
        infos = self.get_publishers_info_by_topic(topic.name)
        if infos:
            graph_types = sorted({i.topic_type for i in infos})
            if topic.type is None or (topic.sub is None and topic.type not in graph_types):
                if topic.type is not None and not topic.warned:
                    self.get_logger().warning(
                        f'{topic.name}: publishers use {graph_types[0]}, not {topic.type}')
                topic.type = graph_types[0]
            if len(graph_types) > 1 and not topic.warned:
                self.get_logger().warning(
                    f'{topic.name}: publishers of several types {graph_types}: '
                    f'recording {topic.type}')
                topic.warned = True
            offered = [i.qos_profile for i in infos if i.topic_type == topic.type]
            request = qos_mod.adapt_request(offered)
        elif topic.sub is None and topic.convention is not None:
            # the graph's reliable publishers keep a transient-local history
            # (skintrace_infra.qos.STATE_QOS): ask for it from the start, so the
            # subscription need not be replaced (and lose messages) on discovery
            request = qos_mod.normalize({
                'reliability': topic.convention,
                'durability': 'transient_local' if topic.convention == 'reliable' else 'volatile'})
        else:
            return
        key = (request['reliability'], request['durability'])
        if topic.sub is not None and topic.request == key:
            return
        if topic.cls is None:
            topic.cls = message_class(topic.type)
            if topic.cls is None:
                if not topic.warned:
                    self.get_logger().error(
                        f'{topic.name}: type {topic.type} is not installed; not recorded')
                    topic.warned = True
                return
        if topic.sub is not None:
            self.get_logger().info(
                f'{topic.name}: publishers offer {key[0]}/{key[1]}: re-subscribing')
            self.destroy_subscription(topic.sub)
            topic.sub = None
        profile = qos_mod.dict_to_profile(request, depth=self.depth)
        topic.sub = self.create_subscription(
            topic.cls, topic.name, self._callback(topic), profile, raw=True)
        topic.request = key

    def _callback(self, topic):
        name = topic.name

        def on_message(data, info):
            self._record(name, data, info)
            # Drain what else is queued on this subscription: one executor cycle
            # (wait set, readiness) per message costs more than the recording.
            sub = topic.sub
            for _ in range(DRAIN_MAX):
                try:
                    with sub.handle:
                        taken = sub.handle.take_message(sub.msg_type, True)
                except Exception:  # noqa: BLE001 - destroyed, or an rclpy without it
                    return
                if taken is None:
                    return
                self._record(name, taken[0], taken[1])
        return on_message

    # -- recording ------------------------------------------------------------
    def _record(self, name, data, info):
        try:
            now = self.get_clock().now().nanoseconds
            if not self.writer.has_topic(name):
                self._add_to_bag(name)
            source = int(info.get('source_timestamp', 0) or 0) if isinstance(info, dict) else 0
            self.writer.write(name, data, now, source if source > 0 else now)
        except Exception as exc:  # noqa: BLE001 - one bad message must not stop the recording
            self.errors += 1
            if self.errors <= 10 or self.errors % 1000 == 0:
                self.get_logger().error(f'{name}: message not recorded ({exc}); '
                                        f'{self.errors} so far')

    def _add_to_bag(self, name):
        topic = self.topics[name]
        infos = [i for i in self.get_publishers_info_by_topic(name)
                 if i.topic_type == topic.type]
        type_hash = ''
        if infos:
            type_hash = str(infos[0].topic_type_hash)
        if not type_hash.startswith('RIHS01_') or set(type_hash[7:]) <= {'0'}:
            type_hash = schema_mod.type_hash(topic.type)
        self.writer.add_topic(name, topic.type, qos_profiles=[i.qos_profile for i in infos],
                              type_hash=type_hash)

    def _flush(self):
        try:
            self.writer.flush()
        except Exception as exc:  # noqa: BLE001
            self.get_logger().error(f'flush failed: {exc}')

    def close(self):
        """Complete the bag (idempotent). Topics subscribed but silent are listed too."""
        if self.writer.closed:
            return
        for name, topic in self.topics.items():
            if topic.sub is not None and not self.writer.has_topic(name):
                try:
                    self._add_to_bag(name)
                except Exception:  # noqa: BLE001 - graph may be gone at shutdown
                    try:
                        self.writer.add_topic(name, topic.type)
                    except Exception:  # noqa: BLE001
                        pass
        meta = self.writer.close()
        counts = ', '.join(f'{t["topic_metadata"]["name"]}: {t["message_count"]}'
                           for t in meta['topics_with_message_count']) or 'no topics'
        text = f'bag {self.writer.path} closed: {meta["message_count"]} messages ({counts})'
        if self.context.ok():
            self.get_logger().info(text)
        else:  # after SIGINT the context is shut down: /rosout is gone
            print(f'[bag_recorder] {text}', file=sys.stderr, flush=True)

    def destroy_node(self):
        try:
            self.close()
        finally:
            super().destroy_node()


def main(args=None):
    # a bad parameter (existing directory, invalid name ...): one line, exit 2;
    # destroy_node closes the bag on every way out
    return run_node(BagRecorder, args, name='bag_recorder')


if __name__ == '__main__':
    sys.exit(main())
