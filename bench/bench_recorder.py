#!/usr/bin/env python3
"""bag_recorder keeps up with 1 kHz on one topic with 0 drops.

The recorder runs as its own process with its default parameters (768 KiB
chunks, qos_depth 1000, flush every 1 s) and records /heating/power
(skintrace_msgs/HeatingPower, reliable). This process publishes N messages at
1 kHz (deadline-scheduled, power_w = k) after one acknowledged warm-up message,
waits until metadata.yaml lists them (with a deadline), stops the recorder with SIGINT and reads the bag: drops = N
minus the distinct k recorded, in order. Also: the recorder's CPU time over the
run (from /proc) and the transport latency log_time - publish_time (both the
system clock here).

Usage: python bench/bench_recorder.py [--count N] [--rate HZ] [--depth D]
Prints a markdown section, then one JSON line; exit 1 when a message was lost.
"""

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

TOP = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def cpu_seconds(pid):
    try:
        with open(f'/proc/{pid}/stat') as f:
            fields = f.read().rsplit(')', 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')
    except (OSError, IndexError, ValueError):
        return float('nan')


def metadata_count(bag):
    import yaml
    try:
        with open(os.path.join(bag, 'metadata.yaml')) as f:
            return yaml.safe_load(f)['rosbag2_bagfile_information']['message_count']
    except (OSError, TypeError, KeyError, yaml.YAMLError):
        return -1


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--count', type=int, default=5000, help='messages to publish')
    ap.add_argument('--rate', type=float, default=1000.0, help='publish rate [Hz]')
    ap.add_argument('--depth', type=int, default=1000,
                    help='publisher history depth (keep_last): how long a stall of the '
                         'recorder it bridges, 1000 = 1 s at 1 kHz')
    args = ap.parse_args(argv)
    domain = 100 + (os.getpid() * 11) % 100
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ['ROS_DOMAIN_ID'] = str(domain)

    import numpy as np
    import rclpy
    import rclpy.duration
    from ament_index_python.packages import get_package_prefix
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.serialization import deserialize_message
    from skintrace_msgs.msg import HeatingPower
    from skintrace_bringup.bag.reader import open_bag

    exe = os.path.join(get_package_prefix('skintrace_bringup'), 'lib', 'skintrace_bringup',
                       'bag_recorder')
    tmp = tempfile.mkdtemp(prefix='bench_recorder_')
    bag = os.path.join(tmp, 'bag')
    log = open(os.path.join(tmp, 'recorder.log'), 'wb')
    rec = subprocess.Popen([exe, '--ros-args', '-p', f'output_dir:={bag}',
                            '-p', 'topics:=[/heating/power]'],
                           stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
                           env=dict(os.environ, PYTHONUNBUFFERED='1'))
    rclpy.init()
    node = rclpy.create_node('bench_recorder_publisher')
    qos = QoSProfile(depth=args.depth, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)
    pub = node.create_publisher(HeatingPower, '/heating/power', qos)
    deadline = time.monotonic() + 60
    while pub.get_subscription_count() < 1:
        if time.monotonic() > deadline or rec.poll() is not None:
            raise SystemExit('the recorder did not subscribe within 60 s')
        rclpy.spin_once(node, timeout_sec=0.02)

    # One warm-up message (power_w = -1, not counted), acknowledged by the
    # recorder: both sides of the match are complete before the run starts.
    msg = HeatingPower()
    msg.mode = 'warm-up'
    msg.power_w = -1.0
    pub.publish(msg)
    if not pub.wait_for_all_acked(rclpy.duration.Duration(seconds=30)):
        raise SystemExit('the recorder did not acknowledge the warm-up message within 30 s')
    period = 1.0 / args.rate
    msg.mode = 'run'
    cpu0 = cpu_seconds(rec.pid)
    late = 0
    t0 = time.monotonic()
    for k in range(args.count):
        due = t0 + k * period
        now = time.monotonic()
        if due > now:
            time.sleep(due - now)
        elif now - due > period:
            late += 1
        msg.power_w = float(k)
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * 1_000_000, 10**9)
        pub.publish(msg)
    t_pub = time.monotonic() - t0
    deadline = time.monotonic() + 30
    while metadata_count(bag) < args.count + 1 and time.monotonic() < deadline:
        time.sleep(0.05)
    cpu1 = cpu_seconds(rec.pid)
    t_all = time.monotonic() - t0
    rec.send_signal(signal.SIGINT)
    rc = rec.wait(60)
    log.close()
    node.destroy_node()
    rclpy.try_shutdown()

    values, latency = [], []
    for m in open_bag(bag).messages(['/heating/power']):
        k = int(deserialize_message(m.data, HeatingPower).power_w)
        if k >= 0:
            values.append(k)
            latency.append((m.log_time_ns - m.publish_time_ns) * 1e-6)
    distinct = len(set(values))
    missing = sorted(set(range(args.count)) - set(values))
    in_order = values == sorted(values)
    drops = args.count - distinct
    lat = np.array(latency) if latency else np.array([float('nan')])
    cpu = (cpu1 - cpu0) / t_all * 100.0
    result = {
        'published': args.count, 'recorded': len(values), 'distinct': distinct,
        'drops': drops, 'in_order': in_order, 'rate_hz': args.rate,
        'achieved_rate_hz': round(args.count / t_pub, 1), 'late_publishes': late,
        'recorder_cpu_percent': round(cpu, 1),
        'latency_ms_p50': round(float(np.percentile(lat, 50)), 3),
        'latency_ms_p99': round(float(np.percentile(lat, 99)), 3),
        'publisher_depth': args.depth, 'first_missing': missing[:10],
        'recorder_exit': rc, 'ok': drops == 0 and rc == 0 and in_order,
    }
    print('## bag_recorder at 1 kHz (bench/bench_recorder.py)\n')
    print('The recorder process with default parameters (768 KiB chunks, qos_depth 1000, '
          'flush every 1 s) records /heating/power (HeatingPower, reliable, publisher '
          f'depth {args.depth}) while this process publishes {args.count} messages at '
          f'{args.rate:g} Hz; drops = published minus distinct messages in the bag.\n')
    print('| published | recorded | drops | in order | publish rate | recorder CPU | '
          'latency p50 / p99 |')
    print('|---|---|---|---|---|---|---|')
    print(f'| {args.count} | {len(values)} | {drops} | {"yes" if in_order else "no"} | '
          f'{result["achieved_rate_hz"]:g} Hz | {result["recorder_cpu_percent"]:g} % | '
          f'{result["latency_ms_p50"]:g} / {result["latency_ms_p99"]:g} ms |')
    print()
    print(f'Result: {"0 drops" if result["ok"] else f"{drops} drops (FAILED)"}; '
          f'{late} publishes were more than one period late. Latency is log_time - '
          'publish_time (DDS source timestamp), system clock.')
    print(json.dumps(result))
    return 0 if result['ok'] else 1


if __name__ == '__main__':
    import benchlib
    sys.exit(benchlib.run(main))
