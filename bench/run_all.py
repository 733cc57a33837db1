#!/usr/bin/env python3
"""Run every bench/bench_*.py script and rewrite BENCHMARKS.md from their output.

Each script prints a markdown section on stdout and, as its last line, one JSON
object (its measurements). Timing claims inside a script are ratios against a
baseline measured in the same run. This file records the command, the machine
and the date; it does not invent numbers.
"""

import datetime
import json
import os
import platform
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
TOP = os.path.dirname(HERE)


def machine():
    cpu = ''
    try:
        for line in open('/proc/cpuinfo'):
            if line.startswith('model name'):
                cpu = line.split(':', 1)[1].strip()
                break
    except OSError:
        pass
    return f'{platform.system()} {platform.machine()}, {os.cpu_count()} CPUs ({cpu}), Python {platform.python_version()}'


def main(argv):
    only = argv[1:]
    scripts = sorted(f for f in os.listdir(HERE) if f.startswith('bench_') and f.endswith('.py'))
    if only:
        scripts = [s for s in scripts if any(o in s for o in only)]
    env = dict(os.environ)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    sections, results, failed = [], {}, []
    for s in scripts:
        cmd = [sys.executable, os.path.join('bench', s)]
        print(f'== {s}', flush=True)
        t0 = time.monotonic()
        proc = subprocess.run(cmd, cwd=TOP, env=env, capture_output=True, text=True)
        dt = time.monotonic() - t0
        out = proc.stdout.strip().splitlines()
        try:
            measured = json.loads(out[-1]) if out else None
        except json.JSONDecodeError:
            measured = None
        if proc.returncode != 0 and not isinstance(measured, dict):
            failed.append(s)
            sections.append(f'## {s}\n\nFAILED (exit {proc.returncode}).\n\n```\n'
                            + (proc.stderr or proc.stdout)[-2000:] + '\n```\n')
            print(proc.stderr[-2000:], file=sys.stderr)
            continue
        if isinstance(measured, dict):
            results[s] = measured
            body = '\n'.join(out[:-1])
        else:
            body = '\n'.join(out)
        verdict = ''
        if proc.returncode != 0:
            # the script measured and says a stated target was missed: keep its numbers
            failed.append(s)
            verdict = f' **A stated target was missed (exit {proc.returncode}).**'
        sections.append(f'{body}\n\nCommand: `python bench/{s}` ({dt:.0f} s wall).{verdict}\n')
        print(body, flush=True)
    header = (
        '# BENCHMARKS\n\n'
        'Rewritten by `make bench` (`python bench/run_all.py`); every number below was '
        'measured by the script named under it, in the same run, on this machine:\n\n'
        f'- {machine()}\n- {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M UTC}\n\n'
        'Timings are ratios against a baseline measured in the same run; absolute times '
        'are given for orientation only (they depend on the machine and its load).\n\n')
    with open(os.path.join(TOP, 'BENCHMARKS.md'), 'w', encoding='utf-8') as fh:
        fh.write(header + '\n'.join(sections))
    with open(os.path.join(TOP, 'bench', 'results.json'), 'w', encoding='utf-8') as fh:
        json.dump(results, fh, indent=1, sort_keys=True)
    if failed:
        print('failed or targets missed: ' + ', '.join(failed), file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
