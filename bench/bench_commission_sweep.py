"""Measurement quality against commissioned controllers: every bench plant and 20
generated ones (fixed seeds), each commissioned in-process at its own noise, then its
parameter file on the true plant at noise 0, 0.05, 0.1, 0.3, 0.5 K and with a 0.1 K
resolution transmitter (:mod:`skintrace_bringup.commission_sweep`, the scenarios the
control-target gate shares). Target at every level: overshoot <= 5 % and settling
<= 4 floors ``(d + 1) h`` of the true plant.

    make bench-commission
    bash -c 'source scripts/env.sh; python bench/bench_commission_sweep.py [--generated N]
             [--only NAME ...] [--out-json FILE]'

Prints one line per plant and level and a markdown table; a JSON line last; exit code 1
when a level misses a target. Wall time: about 20 s of tuning per plant on a quiet core.
"""

import argparse
import json
import math
import os
import sys
import tempfile
import time


def report(results, labels, misses, wall_s=None):
    """Print the section (explanation and table) of a sweep's results; return the worst
    overshoot [%] and settling [floors] over every plant and level."""
    print('\n## Measurement quality against commissioned controllers '
          '(bench/bench_commission_sweep.py)\n')
    print('Every bench plant and the generated ones, each commissioned in-process at its own '
          'noise; then its parameter file on the true plant at each measurement level (white '
          'noise of the given standard deviation, and a transmitter of 0.1 K resolution). '
          'Target at every level: overshoot <= 5 % and settling <= 4 floors (d + 1) h of the '
          'true plant. Cells: settling [floors] / overshoot [%].\n')
    print('| plant | d | ' + ' | '.join(labels) + ' |')
    print('| --- | --- | ' + ' | '.join('---' for _ in labels) + ' |')
    for r in results:
        if 'error' in r:
            print(f"| {r['plant']} | - | " + ' | '.join('failed' for _ in labels) + ' |')
            continue
        cells = [f"{row['settling_floors']:.2f} fl / {row['overshoot_pct']:.2f} %"
                 + ('' if row['pass_'] else ' MISS') for row in r['rows']]
        print(f"| {r['plant']} | {r['identified']['d']} | " + ' | '.join(cells) + ' |')
    rows = [row for r in results if 'rows' in r for row in r['rows']]
    worst = {'overshoot_pct': max((row['overshoot_pct'] for row in rows), default=math.nan),
             'settling_floors': max((row['settling_floors'] for row in rows),
                                    default=math.nan)}
    print(f"\n{len(results)} plants x {len(labels)} levels; worst overshoot "
          f"{worst['overshoot_pct']:.2f} %, worst settling {worst['settling_floors']:.2f} "
          f"floors; {misses} misses"
          + (f'; {wall_s:.0f} s' if wall_s is not None else '') + '.')
    return worst


def main(argv=None):
    from skintrace_bringup import commission_sweep as cs
    ap = argparse.ArgumentParser()
    ap.add_argument('--generated', type=int, default=20, help='generated plants (20)')
    ap.add_argument('--seed', type=int, default=2029, help="the generator's seed (2029)")
    ap.add_argument('--only', nargs='*', default=None, help='these plant names only')
    ap.add_argument('--out-json', default=os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                   'commission_sweep.json'),
                    help='the per-plant results (bench/commission_sweep.json)')
    args = ap.parse_args(argv)
    plants = cs.BENCH_PLANTS + (cs.LONG_DELAY_PLANT,) + cs.generated_plants(args.generated,
                                                                             args.seed)
    if args.only:
        plants = tuple(p for p in plants if p.name in args.only)
    results, failures = [], []
    t0 = time.monotonic()
    for plant in plants:
        t = time.monotonic()
        try:
            r = cs.sweep_plant(plant, tempfile.mkdtemp(prefix=f'sweep-{plant.name}-'))
        except Exception as exc:   # a failed commissioning is a result, not the end
            failures.append(f'{plant.name}: commissioning failed: {exc}')
            print(failures[-1], flush=True)
            results.append({'plant': plant.name, 'error': str(exc)})
            continue
        r['wall_s'] = time.monotonic() - t
        results.append(r)
        for row in r['rows']:
            print(f"{plant.name:<16} {row['label']:<17} settling {row['settling_time_s']} s "
                  f"({row['settling_floors']:.2f} floors)  overshoot "
                  f"{row['overshoot_pct']:.2f} %  {'ok' if row['pass_'] else 'MISS'}",
                  flush=True)
            if not row['pass_']:
                failures.append(f"{plant.name} at {row['label']}")
    labels = [lv[0] for lv in cs.MEASUREMENT_LEVELS]
    out = {'plants': len(results), 'levels': labels,
           'worst': report(results, labels, len(failures), time.monotonic() - t0),
           'failures': failures, 'results': results}
    if args.out_json:
        with open(args.out_json, 'w', encoding='utf-8') as fh:
            json.dump(out, fh, indent=1, default=str)
    print(json.dumps({'plants': len(results), 'worst': out['worst'], 'failures': failures}))
    return 1 if failures else 0


if __name__ == '__main__':
    import benchlib
    sys.exit(benchlib.run(main))
