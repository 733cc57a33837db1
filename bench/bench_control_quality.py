"""Control quality on the paper plant: the targets, measured, with pass/fail.

Runs the scenario set of ``skintrace report`` (skintrace_bringup.cli.report:
the same code, so the same numbers) and prints a markdown section with the
target table and the scenario table, then one JSON line.

Usage: python bench/bench_control_quality.py [--duration-s 2000]
"""

import argparse
import json
import sys
import time

from skintrace_bringup.cli.report import collect, scenarios_markdown, targets_markdown


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--duration-s', type=float, default=2000.0)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    res, targets, scs = collect(args.duration_s)
    wall = time.perf_counter() - t0
    n_pass = sum(t['pass_'] for t in targets)
    print('## Control quality (paper plant, f 0..300 Hz, 80 C)\n')
    print(f'{len(scs)} closed-loop scenarios of {args.duration_s:g} s in {wall:.1f} s wall time. '
          f'Targets: {n_pass} of {len(targets)} pass.\n')
    print(targets_markdown(targets))
    print()
    print(scenarios_markdown(res, scs))
    print()
    out = {
        'bench': 'control_quality',
        'targets_passed': n_pass,
        'targets_total': len(targets),
        'all_pass': n_pass == len(targets),
        'targets': [{'target': t['target'], 'value': t['value'], 'limit': t['limit'],
                     'pass': t['pass_']} for t in targets],
        'wall_s': wall,
    }
    print(json.dumps(out))
    return 0 if out['all_pass'] else 1


if __name__ == '__main__':
    import benchlib
    sys.exit(benchlib.run(main))
