#!/usr/bin/env python3
"""Wall time of ``make test``, phase by phase, and where the pytest phase goes.

    python bench/bench_suite.py                 # this checkout: the pytest phase
    python bench/bench_suite.py --clone         # a fresh clone of HEAD: every phase
    python bench/bench_suite.py --clone --baseline REV   # and the same for REV, same run
    python bench/bench_suite.py --update-durations       # also rewrite tests/durations.json

The pytest phase runs as ``make test`` runs it (``-n 4 --dist loadfile
--no-loadscope-reorder``) with ``SKINTRACE_TEST_TIMELINE`` (root conftest.py: one line
per test, worker, start, end, CPU seconds), so the report has each file's seconds, each worker's busy
seconds and how long a worker sat idle at the end. ``--clone`` times what CI pays in a
clean clone (.ci/run): bootstrap (.venv from the lock file), colcon build, the upstream
ROS tools (``--upstream-ros DIR``, as ``make test UPSTREAM_ROS=DIR``) and pytest.
``--baseline REV`` measures REV the same way in the same run (interleaved after HEAD),
for the ratio. The load average before each phase is printed beside it: a loaded
machine stretches every phase. Prints a markdown section, then one JSON line.
"""

import argparse
import collections
import json
import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
TOP = os.path.dirname(HERE)
#: the pytest phase of ``make test`` in a fresh clone [s] (exit 1 when a --clone run misses it)
PYTEST_TARGET_S = 210.0
PYTEST_ARGS = '-n 4 --dist loadfile --no-loadscope-reorder -q -p no:randomly'


def load1():
    return os.getloadavg()[0]


def timed(cmd, cwd, env, log):
    t0, la = time.monotonic(), load1()
    with open(log, 'ab') as fh:
        rc = subprocess.run(cmd, cwd=cwd, env=env, stdout=fh, stderr=subprocess.STDOUT,
                            shell=isinstance(cmd, str), executable='/bin/bash').returncode
    return time.monotonic() - t0, la, rc


def pytest_phase(top, env, upstream, log):
    """(seconds, load, exit code, timeline rows) of make test's pytest phase in ``top``."""
    timeline = os.path.join(tempfile.mkdtemp(prefix='suite-'), 'timeline.jsonl')
    env = dict(env, SKINTRACE_TEST_TIMELINE=timeline)
    args = f'PYTEST_ARGS="{PYTEST_ARGS}"' + (f' UPSTREAM_ROS={upstream}' if upstream else '')
    # the tools are installed (idempotent) before the clock starts: that is its own phase
    s, la, rc = timed(f'make test {args}', top, env, log)
    rows = []
    if os.path.exists(timeline):
        rows = [json.loads(line) for line in open(timeline, encoding='utf-8')]
    return s, la, rc, rows


def analyse(rows):
    """(seconds per file, seconds per test, busy seconds per worker, idle seconds at the
    end per worker, CPU seconds per file: the worker's and those of the processes it
    waited for, the nodes a file's tests start and stop; 0 for a timeline without them)"""
    per_file, per_test, cpu_file = collections.Counter(), {}, collections.Counter()
    busy = collections.Counter()
    ends = collections.defaultdict(float)
    for r in rows:
        d = r['end'] - r['start']
        per_test[r['nodeid']] = per_test.get(r['nodeid'], 0.0) + d
        per_file[r['nodeid'].split('::')[0]] += d
        cpu_file[r['nodeid'].split('::')[0]] += r.get('cpu_s', 0.0)
        busy[r['worker']] += d
        ends[r['worker']] = max(ends[r['worker']], r['end'])
    last = max(ends.values()) if ends else 0.0
    idle_end = {w: last - e for w, e in ends.items()}
    return per_file, per_test, busy, idle_end, cpu_file


def measure(top, upstream, clone, log):
    env = dict(os.environ)
    env.setdefault('SKINTRACE_TEST_DOMAINS', '100-119')
    phases = {}
    if clone:
        for name, cmd in (('bootstrap', 'make bootstrap'), ('build', 'make build')):
            phases[name] = timed(cmd, top, env, log)
        if upstream:
            phases['upstream_ros'] = timed(f'scripts/upstream-ros.sh {upstream}', top, env, log)
    s, la, rc, rows = pytest_phase(top, env, upstream, log)
    phases['pytest'] = (s, la, rc)
    return phases, rows


def clone_of(rev, log):
    d = tempfile.mkdtemp(prefix='suite-clone-')
    subprocess.run(['git', 'clone', '-q', TOP, d], check=True)
    subprocess.run(['git', '-C', d, 'checkout', '-q', rev], check=True)
    return d


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--clone', action='store_true', help='a fresh clone of HEAD, every phase')
    ap.add_argument('--baseline', default=None, help='also REV (needs --clone), same run')
    ap.add_argument('--upstream-ros', default=None,
                    help='the upstream ROS tools folder (make test UPSTREAM_ROS=DIR); default $UPSTREAM_ROS')
    ap.add_argument('--timeline', default=None,
                    help='only analyse this SKINTRACE_TEST_TIMELINE file of an earlier run')
    ap.add_argument('--update-durations', action='store_true',
                    help='rewrite tests/durations.json from this run (tests >= 0.5 s)')
    args = ap.parse_args(argv[1:])
    upstream = args.upstream_ros if args.upstream_ros is not None else os.environ.get(
        'UPSTREAM_ROS', '')
    upstream = os.path.abspath(upstream) if upstream else ''
    log = os.path.join(tempfile.gettempdir(), 'bench_suite.log')
    runs = {}
    if args.timeline:
        rows = [json.loads(line) for line in open(args.timeline, encoding='utf-8')]
        wall = max(r['end'] for r in rows) - min(r['start'] for r in rows)
        runs['HEAD'] = ({'pytest (tests only)': (wall, float('nan'), 0)}, rows)
    targets = [] if args.timeline else (
        [('HEAD', 'HEAD')] + ([('baseline', args.baseline)] if args.baseline else []))
    for label, rev in targets:
        top = clone_of(rev, log) if args.clone or label == 'baseline' else TOP
        runs[label] = measure(top, upstream, args.clone or label == 'baseline', log)
    phases, rows = runs['HEAD']
    per_file, per_test, busy, idle_end, cpu_file = analyse(rows)
    total = sum(s for s, _, _ in phases.values())
    print('## Test suite (`make test`, bench/bench_suite.py)\n')
    # the target holds for what a new machine runs: the pytest phase of a fresh clone
    pytest_s = phases.get('pytest', (None,))[0]
    target_met = None
    if args.clone and pytest_s is not None:
        target_met = pytest_s <= PYTEST_TARGET_S
        print(f'Target: the pytest phase of `make test` in a fresh clone <= '
              f'{PYTEST_TARGET_S:g} s: {pytest_s:.1f} s, {"met" if target_met else "MISSED"}.\n')
    else:
        print(f'Target (a fresh clone, `--clone`): the pytest phase <= {PYTEST_TARGET_S:g} s; '
              'this run is not a fresh clone, so the target is not judged.\n')
    print('| phase | ' + ' | '.join(runs) + ' | load (1 min) before |')
    print('| --- |' + ' --- |' * len(runs) + ' --- |')
    for name in phases:
        cells = [f'{runs[k][0][name][0]:.0f} s' + ('' if runs[k][0][name][2] == 0 else
                                                    f' (exit {runs[k][0][name][2]})')
                 if name in runs[k][0] else '-' for k in runs]
        print(f'| {name} | ' + ' | '.join(cells) + f' | {phases[name][1]:.1f} |')
    print(f'| total | ' + ' | '.join(f'{sum(s for s, _, _ in runs[k][0].values()):.0f} s'
                                     for k in runs) + ' | |')
    if 'baseline' in runs:
        base = runs['baseline'][0]
        print('\nRatio HEAD / baseline: ' + ', '.join(
            f'{n} {phases[n][0] / base[n][0]:.2f}' for n in phases if n in base and base[n][0]))
    print(f'\nPytest phase: {len(per_test)} tests, worker busy '
          + ', '.join(f'{w} {b:.0f} s' for w, b in sorted(busy.items()))
          + '; idle at the end ' + ', '.join(f'{w} {i:.0f} s' for w, i in sorted(idle_end.items()))
          + f'; CPU {sum(cpu_file.values()):.0f} s (the workers and the processes they '
          'waited for).\n')
    print('| test file | seconds (set-up + call + tear-down) | CPU seconds |')
    print('| --- | --- | --- |')
    for f, s in per_file.most_common(15):
        print(f'| {f} | {s:.1f} | {cpu_file[f]:.1f} |')
    if args.update_durations and per_test:
        with open(os.path.join(TOP, 'tests', 'durations.json'), 'w', encoding='utf-8') as fh:
            json.dump({k: round(v, 1) for k, v in sorted(per_test.items()) if v >= 0.5}, fh,
                      indent=0, sort_keys=True)
            fh.write('\n')
    print(json.dumps({'phases_s': {k: {n: round(v[0], 1) for n, v in r[0].items()}
                                   for k, r in runs.items()},
                      'total_s': round(total, 1), 'busy_s': busy, 'idle_end_s': idle_end,
                      'per_file_s': dict(per_file.most_common(30)),
                      'cpu_s': round(sum(cpu_file.values()), 1),
                      'per_file_cpu_s': {f: round(cpu_file[f], 1) for f, _ in
                                         per_file.most_common(30)},
                      'pytest_target_s': PYTEST_TARGET_S, 'target_met': target_met}))
    return 0 if all(v[2] == 0 for v in phases.values()) and target_met is not False else 1


if __name__ == '__main__':
    import benchlib
    sys.exit(benchlib.run(main, sys.argv))
