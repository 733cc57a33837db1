#!/usr/bin/env python3
"""What one commissioning search costs: the objective per evaluation, and the two
searches alone and side by side (the commission command's wall time).

    python bench/investigations/bench_search_cost.py            # timings, and callgrind counts if valgrind is there
    python bench/investigations/bench_search_cost.py --eval ladrc|pid N   # (internal) N objective evaluations

The model is the paper plant's identified model of a commissioning run (a1, b1, d, the
rest temperature and the converter's range as `skintrace commission` found them,
hard-coded). The instruction counts (valgrind's callgrind, the same script with N and with
0 evaluations) do not depend on the machine's load; the wall times do, so the two searches
are timed alone and side by side in the same run. Prints a markdown section, then one
JSON line.
"""

import json
import os
import re
import shutil
import subprocess
import sys
import time

HERE = os.path.abspath(__file__)

#: the identified model of the paper plant (commission --plant-model paper, seed 0)
MODEL = dict(a1=-0.2301004476590246, b1=0.002296627492523565, d=6, sample_period_s=10.0)
AMBIENT_C = 0.09984262744995544
K0_W_PER_HZ2 = 0.6699999999999998
F_MAX_HZ = 300.0
SETPOINT_C = 80.0


def _problem():
    from skintrace_plant.thermal import DiscreteFOPDT
    m = DiscreteFOPDT(MODEL['a1'], MODEL['b1'], MODEL['d'], MODEL['sample_period_s'])
    return m, SETPOINT_C - AMBIENT_C, 0.0, K0_W_PER_HZ2 * F_MAX_HZ ** 2


def evaluate(which, n):
    """n evaluations of the objective at the first start point of ``which``'s search."""
    from skintrace_control import commission_tuning as ct
    m, rise, pmin, pmax = _problem()
    if which == 'ladrc':
        cfg = ct.ladrc_from_vector((0.432, 1.141, 1.284) + ct.REFERENCE_STARTS[0], m, pmin, pmax)
    else:
        cfg = ct.pid_from_vector((0.0, 0.5, 0.5) + ct.REFERENCE_STARTS[0], m, pmin, pmax)
    j = None
    for _ in range(n):
        j = ct.commissioning_objective(lambda: ct.controller_from_config(cfg), m, rise, pmin, pmax)
    return j


def search(which):
    """One search as `commission` runs it; prints its JSON (seconds, evaluations)."""
    from skintrace_control import commission_tuning as ct
    m, rise, pmin, pmax = _problem()
    t0 = time.perf_counter()
    fn = ct.tune_ladrc if which == 'ladrc' else ct.tune_pid
    _cfg, info = fn(m, rise, pmin, pmax, seed=0)
    print(json.dumps({'which': which, 'seconds': time.perf_counter() - t0,
                      'evaluations': info['evaluations'], 'objective': info['objective']}))


def _child(args):
    return subprocess.Popen([sys.executable, HERE] + args, stdout=subprocess.PIPE, text=True)


def _json(proc):
    out, _ = proc.communicate()
    if proc.returncode != 0:
        raise RuntimeError(f'search child exit {proc.returncode}')
    return json.loads(out.strip().splitlines()[-1])


def instructions(which, n=10):
    """Instructions per evaluation (callgrind), or None without valgrind."""
    if not shutil.which('valgrind'):
        return None

    def count(k):
        res = subprocess.run(['valgrind', '--tool=callgrind', '--callgrind-out-file=/dev/null',
                              sys.executable, HERE, '--eval', which, str(k)],
                             capture_output=True, text=True)
        m = re.search(r'Collected : (\d+)', res.stderr)
        if res.returncode != 0 or not m:
            raise RuntimeError(f'callgrind: exit {res.returncode}\n{res.stderr[-1000:]}')
        return int(m.group(1))
    return (count(n) - count(0)) / n


def main(argv):
    if argv[:1] == ['--eval']:
        print(evaluate(argv[1], int(argv[2])))
        return 0
    if argv[:1] == ['--search']:
        search(argv[1])
        return 0
    load = os.getloadavg()[0]
    alone = {w: _json(_child(['--search', w])) for w in ('ladrc', 'pid')}
    both = [_child(['--search', w]) for w in ('ladrc', 'pid')]
    side = {r['which']: r for r in (_json(p) for p in both)}
    ins = {w: instructions(w) for w in ('ladrc', 'pid')}
    lines = ['## Commissioning search cost (bench/investigations/bench_search_cost.py)', '',
             f'The paper plant\'s identified model; the 1-minute load average was {load:.1f} '
             'at the start on ' f'{os.cpu_count()} CPUs.', '',
             '| search | evaluations | alone [s] | beside the other [s] | slow-down | '
             'instructions per evaluation (callgrind) |', '| --- | --- | --- | --- | --- | --- |']
    for w in ('ladrc', 'pid'):
        a, s = alone[w], side[w]
        i = ins[w]
        lines.append(f"| {w} | {a['evaluations']} | {a['seconds']:.1f} | {s['seconds']:.1f} | "
                     f"{s['seconds'] / a['seconds']:.2f} x | "
                     + (f'{i / 1e6:.1f} M' if i else 'valgrind not installed') + ' |')
    lines.append('')
    print('\n'.join(lines))
    print(json.dumps({'load_1min': load, 'alone_s': {w: alone[w]['seconds'] for w in alone},
                      'side_by_side_s': {w: side[w]['seconds'] for w in side},
                      'instructions_per_evaluation': ins}))
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
