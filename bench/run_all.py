#!/usr/bin/env python3
"""Run one benchmark set and regenerate BENCHMARKS.md from the results files.

    python bench/run_all.py [SET] [--only SUBSTRING ...]

SET is one of :data:`benchlib.SETS` (``default``: what ``make bench`` runs; ``soak``,
``faults``, ``suite``, ``commission``, ``container``: the long runs). Each script
writes its own results file (``bench/results/<script>.json``); BENCHMARKS.md is then
rendered from all stored results files (``bench/benchmarks_md.py``), so the sections of
the sets not run keep their last figures. Exit 1 when a script failed or missed a
stated target.
"""

import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import benchlib  # noqa: E402
import benchmarks_md  # noqa: E402


def main(argv):
    args = list(argv[1:])
    only = []
    if '--only' in args:
        i = args.index('--only')
        only, args = args[i + 1:], args[:i]
    name = args[0] if args else 'default'
    if name not in benchlib.SETS:
        print(f'run_all: unknown set {name!r} (one of {", ".join(benchlib.SETS)})',
              file=sys.stderr)
        return 2
    scripts = [s for s in benchlib.SETS[name] if not only or any(o in s for o in only)]
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    failed = []
    for s in scripts:
        print(f'== {s}', flush=True)
        t0 = time.monotonic()
        script, *args = s.split()
        rc = subprocess.run([sys.executable, os.path.join('bench', script), *args],
                            cwd=benchlib.TOP, env=env).returncode
        print(f'== {s}: exit {rc}, {time.monotonic() - t0:.0f} s', flush=True)
        if rc != 0:
            failed.append(f'{s} (exit {rc})')
    benchmarks_md.main([])
    if failed:
        print('failed or targets missed: ' + ', '.join(failed), file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
