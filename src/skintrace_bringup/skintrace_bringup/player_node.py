"""``bag_player``: replay a rosbag2 MCAP bag, paced by its log times, without rosbag2.

A thin node over :class:`skintrace_bringup.bag.reader.BagReader`: the recorded
CDR bytes are published as they are (``publisher.publish(bytes)``), so nothing
is deserialized and a malformed record cannot crash the node.

- Pacing: message i goes out at ``start + (t_i - t_0) / rate`` of wall (steady)
  time; a late message goes out at once (no catching up by dropping). ``t`` is
  the log time (``pace_by: log_time``, the default, as ``ros2 bag play``) or the
  header stamp of the message (``pace_by: header_stamp``): a bag recorded under
  lockstep sim time logs each sample at the recorder's clock when it took it,
  which may be samples late or early when the loop runs hundreds of steps per
  second; the stamp is the sample's own time, so a what-if replay by stamp
  presents every sample at its sample time.
- ``publish_clock`` (default true): the player is the time source. Before each
  message it publishes ``/clock`` = that message's time ``t``, and in between at
  ``clock_rate_hz`` the bag time reached so far (never backwards) (so ``use_sim_time`` nodes see
  time flow between sparse samples). A recorded ``/clock`` is then not replayed.
- Start: when every played topic has a matched subscriber (at most
  ``wait_for_subscribers_s``), then after ``start_delay_s``.
- QoS per topic: the recorded publishers' offer (reliability and durability when
  they agree, else reliable/volatile), history keep_last ``qos_depth``.
- The node exits with 0 at the end of the bag (unless ``loop``), 2 when the bag
  cannot be opened, 1 when it turns out corrupt part way.
"""

import sys
import threading
import time

from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from rosgraph_msgs.msg import Clock

from skintrace_infra.node_main import run_node
from skintrace_infra.params import declare_all
from skintrace_infra.stamps import ns_to_time

from .bag_params import BAG_PLAYER
from .bag import qos as qos_mod
from .bag.decode import has_header, header_stamp_ns, message_class
from .bag.reader import BagError, open_bag
from .bag.samples import circuit_topics

CLOCK_TOPIC = '/clock'


class BagPlayer(Node):
    """The player node; see the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('bag_player', **kwargs)
        v = declare_all(self, BAG_PLAYER)
        self.input_dir, self.rate, topics = v['input_dir'], v['rate'], v['topics']
        self.loop, self.publish_clock = v['loop'], v['publish_clock']
        self.clock_rate, self.wait_subscribers = v['clock_rate_hz'], v['wait_for_subscribers_s']
        self.min_subscribers, self.start_delay = v['min_subscribers'], v['start_delay_s']
        self.pace_by, self.depth = v['pace_by'], v['qos_depth']
        if not self.input_dir:
            raise ValueError('parameter input_dir is required (the bag to play)')
        self.reader = open_bag(self.input_dir)
        info = self.reader.info
        for problem in info.problems:
            self.get_logger().warning(f'{self.input_dir}: {problem}')
        wanted = circuit_topics(topics, info.topics, v['circuit'], self.input_dir)
        self.publishers_ = {}
        for name, t in info.topics.items():
            if wanted and name not in wanted:
                continue
            if (self.publish_clock and name == CLOCK_TOPIC) or t.count == 0:
                continue
            cls = message_class(t.type)
            if cls is None:
                self.get_logger().error(f'{name}: type {t.type} is not installed; not played')
                continue
            if self.pace_by == 'header_stamp' and not has_header(cls):
                raise ValueError(f"pace_by 'header_stamp': {name} ({t.type}) has no "
                                 'std_msgs/Header first; play it by log_time')
            profile = qos_mod.dict_to_profile(qos_mod.adapt_offer(t.qos_profiles),
                                              depth=self.depth)
            self.publishers_[name] = self.create_publisher(cls, name, profile)
        self.clock_pub = None
        if self.publish_clock:
            self.clock_pub = self.create_publisher(
                Clock, CLOCK_TOPIC, QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        self.finished = threading.Event()
        self.done = Future()   # run_node spins until the playback thread has ended
        self._stop = threading.Event()
        self.exit_code = 0
        self.published = 0
        self._thread = None
        self.get_logger().info(
            f'playing {info.path}: {sum(info.topics[n].count for n in self.publishers_)} '
            f'messages on {len(self.publishers_)} topics, {info.duration_ns * 1e-9:.3f} s '
            f'at rate {self.rate:g}' + (' (loop)' if self.loop else ''))

    # -- playback -------------------------------------------------------------
    def start(self):
        self._thread = threading.Thread(target=self._run, name='bag_player', daemon=True)
        self._thread.start()

    def stop(self):
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)

    def flush(self, timeout_s=5.0):
        """Wait (at most ``timeout_s`` per publisher) until reliable subscribers have
        acknowledged what was played, so the end of the bag is not lost at exit."""
        from rclpy.duration import Duration
        for pub in list(self.publishers_.values()) + [self.clock_pub]:
            if pub is not None:
                pub.wait_for_all_acked(Duration(seconds=timeout_s))

    def _run(self):
        try:
            deadline = time.monotonic() + self.wait_subscribers
            need = self.min_subscribers
            while any(p.get_subscription_count() < need for p in self.publishers_.values()):
                if time.monotonic() >= deadline:
                    silent = [n for n, p in self.publishers_.items()
                              if p.get_subscription_count() < need]
                    self._log('info', f'no subscriber on {", ".join(silent)}: playing anyway')
                    break
                if self._stop.wait(0.02):
                    return
            if self._stop.wait(self.start_delay):
                return
            while not self._stop.is_set():
                self._play_once()
                if not self.loop or self.published == 0:
                    break
        except BagError as exc:
            self.exit_code = 1
            self._log('error', f'playback stopped: {exc}')
        except Exception as exc:  # noqa: BLE001 - report, do not hang the node
            self.exit_code = 1
            self._log('error', f'playback stopped: {type(exc).__name__}: {exc}')
        finally:
            self._log('info', f'played {self.published} messages')
            self.finished.set()
            self.done.set_result(self.exit_code)

    def _log(self, level, text):
        if self.context.ok():
            getattr(self.get_logger(), level)(text)
        else:
            print(f'[bag_player] {text}', file=sys.stderr, flush=True)

    def _advance_clock(self, clock_ns, t_ns):
        """Publish /clock = t_ns unless that would move it back; the clock now."""
        if clock_ns is not None and t_ns <= clock_ns:
            return clock_ns
        self._publish_clock(t_ns)
        return t_ns

    def _publish_clock(self, ns):
        if self.clock_pub is not None:
            msg = Clock(clock=ns_to_time(ns))
            self.clock_pub.publish(msg)

    def _play_once(self):
        topics = list(self.publishers_)
        if not topics and self.clock_pub is None:
            return
        wall0 = None
        bag0 = None
        clock_period = 1.0 / self.clock_rate
        next_clock = 0.0
        by_stamp = self.pace_by == 'header_stamp'
        # By log time, the bag's log times drive /clock even for topics not replayed;
        # by stamp, only the played messages have a time.
        source = self.reader.messages(None if self.clock_pub is not None and not by_stamp
                                      else topics)
        clock_ns = None   # the last /clock published: it never goes back
        for m in source:
            if self._stop.is_set():
                return
            if by_stamp:
                try:
                    t_ns = header_stamp_ns(m.data)
                except ValueError as exc:
                    self._log('warning', f'{m.topic}: record not played ({exc})')
                    continue
            else:
                t_ns = m.log_time_ns
            if wall0 is None:
                wall0, bag0 = time.monotonic(), t_ns
                next_clock = wall0
            due = wall0 + (t_ns - bag0) * 1e-9 / self.rate
            while True:
                now = time.monotonic()
                if now >= due:
                    break
                if self.clock_pub is not None and now >= next_clock:
                    bag_now = bag0 + int((now - wall0) * self.rate * 1e9)
                    clock_ns = self._advance_clock(clock_ns, min(bag_now, t_ns))
                    next_clock = now + clock_period
                wake = min(due, next_clock) if self.clock_pub is not None else due
                if self._stop.wait(max(0.0, wake - time.monotonic())):
                    return
            if self.clock_pub is not None:
                clock_ns = self._advance_clock(clock_ns, t_ns)
                next_clock = time.monotonic() + clock_period
            pub = self.publishers_.get(m.topic)
            if pub is None:
                continue
            try:
                pub.publish(m.data)
                self.published += 1
            except Exception as exc:  # noqa: BLE001 - a bad record is skipped, not fatal
                self._log('warning', f'{m.topic}: record not published ({exc})')


def main(args=None):
    # run_node: start() the playback thread, spin until it is done, flush() what was
    # played, exit with exit_code; stop() on every way out; a bad parameter or not a
    # bag (ValueError): one line, exit 2
    return run_node(BagPlayer, args, name='bag_player')


if __name__ == '__main__':
    sys.exit(main())
