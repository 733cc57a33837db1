#!/usr/bin/env python3
"""What one log line costs a node: rclpy's logger against skintrace_infra.event_log.log_here.

    python bench/investigations/bench_log_cost.py [N]     # N lines each (default 200)

Each way runs in a fresh interpreter (the first call of a process is timed apart), with
the console output going to /dev/null. Both end in the same rcutils call; rclpy's logger
first finds its caller (``inspect``, ``os.path.realpath``). Prints a markdown section,
then one JSON line.
"""

import json
import os
import subprocess
import sys

CHILD = r'''
import json, sys, time
import rclpy
from skintrace_infra.event_log import log_here
rclpy.init()
node = rclpy.create_node('log_cost')
log = node.get_logger()
way, n = sys.argv[1], int(sys.argv[2])
def one(i):
    if way == 'rclpy':
        log.info(f'line {i}')
    else:
        log_here(log, 'info', f'line {i}')
t0 = time.perf_counter(); one(-1); first = time.perf_counter() - t0
ts = []
for i in range(n):
    t = time.perf_counter(); one(i); ts.append(time.perf_counter() - t)
ts.sort()
print(json.dumps({'first_ms': first * 1e3, 'median_ms': ts[n // 2] * 1e3,
                  'p90_ms': ts[(9 * n) // 10] * 1e3}), file=sys.__stdout__)
node.destroy_node()
rclpy.shutdown()
'''


def run(way, n):
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    res = subprocess.run([sys.executable, '-c', CHILD, way, str(n)], env=env, text=True,
                         stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, timeout=120)
    if res.returncode != 0:
        raise RuntimeError(f'{way}: exit {res.returncode}')
    return json.loads(res.stdout.strip().splitlines()[-1])


def main(argv):
    n = int(argv[0]) if argv else 200
    out = {way: run(way, n) for way in ('rclpy', 'log_here')}
    r, h = out['rclpy'], out['log_here']
    print('## Log line cost (bench/investigations/bench_log_cost.py)\n')
    print(f'{n} INFO lines each way, console to /dev/null, 1-minute load '
          f'{os.getloadavg()[0]:.1f}.\n')
    print('| way | first call of the process [ms] | median [ms] | p90 [ms] |')
    print('| --- | --- | --- | --- |')
    for way in out:
        o = out[way]
        print(f"| {way} | {o['first_ms']:.2f} | {o['median_ms']:.3f} | {o['p90_ms']:.3f} |")
    print(f"\nmedian ratio rclpy / log_here: {r['median_ms'] / h['median_ms']:.1f}\n")
    print(json.dumps(out))
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
