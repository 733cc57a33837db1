#!/usr/bin/env python3
"""Matched events against a poll of the matched counts (whether the controller can take its
link's state from matched events instead of a 20 Hz poll).

A peer process holds a subscription and a publisher; this process a publisher and a
subscription on those topics, with matched callbacks (``PublisherEventCallbacks`` /
``SubscriptionEventCallbacks(matched=)``), spun by the project's executor
(:class:`skintrace_infra.executor.SampleExecutor`), and a 20 Hz wall timer that polls
``get_subscription_count`` / ``get_publisher_count`` as the controller did. The peer
exits cleanly (SIGINT) or is SIGKILLed; measured: the time from the signal to the
unmatched event of each endpoint and to the poll's first count of 0 (the middleware's
view: a SIGKILLed participant is noticed when its lease expires, Fast DDS's default 20 s).

``python bench/investigations/bench_link_events.py`` prints one JSON line; bench_container.py runs it
for its BENCHMARKS.md section.
"""

import json
import os
import signal
import subprocess
import sys
import threading
import time

PEER = r'''
import rclpy
from std_msgs.msg import Int32
rclpy.init()
n = rclpy.create_node('link_peer')
s = n.create_subscription(Int32, 'link_probe_in', lambda m: None, 10)
p = n.create_publisher(Int32, 'link_probe_out', 10)
print('up', flush=True)
try:
    rclpy.spin(n)
except BaseException:
    pass
'''


def measure(how, domain, timeout_s=60.0):
    """One peer, stopped by ``how`` ('sigint' or 'sigkill'): seconds from the signal to
    the unmatched events and to the 20 Hz poll's count of 0, per endpoint; and the
    same from the peer's start to the matched events and the poll's count of 1."""
    import rclpy
    from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
    from std_msgs.msg import Int32
    from skintrace_infra.executor import SampleExecutor
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node('link_probe', context=ctx)
    seen = {}            # (endpoint, 'event'|'poll', count) -> first monotonic time

    def note(key):
        seen.setdefault(key, time.monotonic())

    pub = node.create_publisher(Int32, 'link_probe_in', 10, event_callbacks=PublisherEventCallbacks(
        matched=lambda info: note(('pub', 'event', info.current_count))))
    sub = node.create_subscription(
        Int32, 'link_probe_out', lambda m: None, 10, event_callbacks=SubscriptionEventCallbacks(
            matched=lambda info: note(('sub', 'event', info.current_count))))

    def poll():
        note(('pub', 'poll', pub.get_subscription_count()))
        note(('sub', 'poll', sub.get_publisher_count()))

    node.create_timer(0.05, poll)
    ex = SampleExecutor(context=ctx)
    ex.add_node(node)
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            ex.spin_once(0.1)

    th = threading.Thread(target=spin, daemon=True)
    th.start()
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    peer = subprocess.Popen([sys.executable, '-c', PEER], stdout=subprocess.PIPE, text=True,
                            env=env)
    try:
        t_start = time.monotonic()
        peer.stdout.readline()
        keys_up = [(e, k, 1) for e in ('pub', 'sub') for k in ('event', 'poll')]
        keys_down = [(e, k, 0) for e in ('pub', 'sub') for k in ('event', 'poll')]
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not all(k in seen for k in keys_up):
            time.sleep(0.01)
        up = {f'{e}_{k}': seen[(e, k, c)] - t_start for e, k, c in keys_up if (e, k, c) in seen}
        for k in keys_down:
            seen.pop(k, None)
        time.sleep(0.5)
        t_sig = time.monotonic()
        peer.send_signal(signal.SIGKILL if how == 'sigkill' else signal.SIGINT)
        peer.wait(10)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not all(k in seen for k in keys_down):
            time.sleep(0.02)
        down = {f'{e}_{k}': seen[(e, k, c)] - t_sig for e, k, c in keys_down if (e, k, c) in seen}
    finally:
        if peer.poll() is None:
            peer.kill()
            peer.wait(5)
        stop.set()
        th.join(5)
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    return {'how': how, 'matched_after_start_s': up, 'unmatched_after_signal_s': down}


def main():
    from skintrace_infra.ros_domains import domain_range
    lo, _ = domain_range()
    print(json.dumps([measure('sigint', lo), measure('sigkill', lo + 1)]))
    return 0


if __name__ == '__main__':
    sys.exit(main())
