#!/usr/bin/env python3
"""Our standard PSO against pyswarms 1.3.0 on the same identification problem.

Scenario (the targets of the identification brief): the paper's plant, 101
samples (L = 100), white measurement noise 0.2 K, multi-level excitation, the
paper's PSO settings (20 particles, w = 0.9 - 0.5 t / N_max, c1 = c2 = 0.15,
N_max = 1000), fixed k0 = 0.67, d enumerated 0..15 inside the criterion.

Both optimisers get the very same objective callable (the vectorised Eq. 27
profile over d, on the unit box of the (a1, b1) search range), the same swarm
size, the same number of iterations and the same inertia schedule:

- ours: ``pso_minimise`` with ``precision = 0`` (all 1000 iterations) and, as
  the production setting, with the paper's precision stop 0.01;
- pyswarms: ``GlobalBestPSO(n_particles=20, dimensions=2, options={c1: 0.15,
  c2: 0.15, w: 0.9}, bounds=unit box, velocity_clamp=(-0.2, 0.2),
  oh_strategy={'w': 'lin_variation'}, bh_strategy='nearest',
  vh_strategy='unmodified')``, ``optimize(f, iters=1000, verbose=False)``.
  ``lin_variation`` with its default end value 0.4 gives exactly
  w = 0.9 - 0.5 t / N_max; ``nearest`` clips positions into the box as ours
  does; its clamp is the same 20 % of the range. What pyswarms cannot match:
  its random numbers come from the global numpy stream (seeded here with
  ``np.random.seed``), and its stop rule is a relative cost tolerance, so it
  runs all iterations (ftol = -inf).

Prints a markdown section and, last, one JSON line; exits 1 if any stated
target is missed, the timing ones included (a miss under machine load is a
miss, reported with its numbers). Run:
    bash -c 'source scripts/env.sh; python bench/bench_pso_vs_pyswarms.py'
"""

import argparse
import json
import logging
import os
import statistics
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
for sub in ('src/skintrace_control', 'src/skintrace_plant'):
    p = os.path.join(HERE, '..', sub)
    if p not in sys.path:
        sys.path.append(p)

from skintrace_control.identification import (AuxiliaryModelCriterion, PAPER_PSO,  # noqa: E402
                                              identify, pso_minimise, synthetic_data)
from skintrace_control.identification.identify import (DEFAULT_A1_BOUNDS,  # noqa: E402
                                                       GAIN_BOUND_FACTOR)

TRUE = {'a1': -0.2308, 'b1': 0.0023, 'k0': 0.67, 'd': 6}
TRUE_PRODUCT = TRUE['k0'] * TRUE['b1']
#: pyswarms' own early stop, the nearest it has to our precision rule: relative
#: change of the best cost below precision / L = 1e-4 for 10 iterations in a row.
PYSWARMS_FTOL = PAPER_PSO.precision / 100
PYSWARMS_FTOL_ITER = 10


def make_problem(seed, noise):
    data = synthetic_data(noise, seed, n_samples=101)
    u = TRUE['k0'] * data.frequency_hz ** 2
    crit = AuxiliaryModelCriterion(u, data.temperature_c - data.ambient_c, window=100,
                                   d_range=(0, 15))
    lo = np.array([DEFAULT_A1_BOUNDS[0], 0.0])
    hi = np.array([DEFAULT_A1_BOUNDS[1], GAIN_BOUND_FACTOR * crit.gain_scale()])
    lo[1] = 1e-6 * hi[1]
    span = hi - lo

    def objective_unit(z):
        x = lo + np.asarray(z) * span
        return crit.profile(x[:, 0], x[:, 1])[0]

    return data, crit, lo, hi, span, objective_unit


def score(crit, a1, b1):
    j = crit.evaluate([a1], [b1])[0]
    d = int(crit.d_values[int(np.argmin(j))])
    return {'a1': float(a1), 'b1': float(b1), 'd': d, 'J': float(j.min()),
            'a1_err': abs(a1 - TRUE['a1']) / abs(TRUE['a1']),
            'prod_err': abs(TRUE['k0'] * b1 - TRUE_PRODUCT) / TRUE_PRODUCT}


def run_ours(objective_unit, crit, lo, span, seed, precision):
    s = PAPER_PSO.with_(precision=precision)
    t = time.perf_counter()
    res = pso_minimise(objective_unit, np.zeros(2), np.ones(2), s, seed=seed,
                       cost_scale=lambda j: j / crit.window)
    dt = time.perf_counter() - t
    x = lo + res.x * span
    out = score(crit, *x)
    out.update(seconds=dt, iterations=res.iterations)
    return out


def run_pyswarms(objective_unit, crit, lo, span, seed, iters, ftol=-np.inf, ftol_iter=1):
    import pyswarms as ps
    np.random.seed(seed)
    t = time.perf_counter()
    opt = ps.single.GlobalBestPSO(
        n_particles=PAPER_PSO.particles, dimensions=2,
        options={'c1': PAPER_PSO.c1, 'c2': PAPER_PSO.c2, 'w': PAPER_PSO.w_start},
        bounds=(np.zeros(2), np.ones(2)),
        velocity_clamp=(-PAPER_PSO.velocity_clamp, PAPER_PSO.velocity_clamp),
        oh_strategy={'w': 'lin_variation'}, bh_strategy='nearest', vh_strategy='unmodified',
        ftol=ftol, ftol_iter=ftol_iter)
    _, pos = opt.optimize(objective_unit, iters=iters, verbose=False)
    dt = time.perf_counter() - t
    x = lo + pos * span
    out = score(crit, *x)
    out.update(seconds=dt, iterations=len(opt.cost_history))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--seeds', type=int, default=10)
    ap.add_argument('--noise', type=float, default=0.2)
    ap.add_argument('--iterations', type=int, default=PAPER_PSO.iterations)
    args = ap.parse_args(argv)
    logging.getLogger('pyswarms').setLevel(logging.WARNING)
    rows = {'ours_full': [], 'ours_stop': [], 'pyswarms': [], 'pyswarms_ftol': [], 'identify': []}
    cwd = os.getcwd()
    tmp = tempfile.mkdtemp(prefix='pyswarms-log-')
    for seed in range(args.seeds):
        data, crit, lo, hi, span, f = make_problem(seed, args.noise)
        f(np.random.default_rng(0).random((PAPER_PSO.particles, 2)))    # warm caches
        rows['ours_full'].append(run_ours(f, crit, lo, span, seed, precision=0.0))
        rows['ours_stop'].append(run_ours(f, crit, lo, span, seed, precision=PAPER_PSO.precision))
        os.chdir(tmp)        # pyswarms' Reporter writes report.log into the working directory
        try:
            rows['pyswarms'].append(run_pyswarms(f, crit, lo, span, seed, args.iterations))
            rows['pyswarms_ftol'].append(run_pyswarms(
                f, crit, lo, span, seed, args.iterations,
                ftol=PYSWARMS_FTOL, ftol_iter=PYSWARMS_FTOL_ITER))
        finally:
            os.chdir(cwd)
        t = time.perf_counter()
        r = identify(data.frequency_hz, data.temperature_c, scale='fixed-k0', k0=0.67,
                     window=100, pso='paper', seed=seed)
        rows['identify'].append({'a1': r.a1, 'b1': r.b1, 'd': r.d, 'J': r.criterion,
                                 'a1_err': abs(r.a1 - TRUE['a1']) / abs(TRUE['a1']),
                                 'prod_err': abs(r.product_k0_b1 - TRUE_PRODUCT) / TRUE_PRODUCT,
                                 'seconds': time.perf_counter() - t, 'iterations': r.iterations})

    def summary(name):
        rs = rows[name]
        return {
            'median_s': statistics.median(r['seconds'] for r in rs),
            'max_s': max(r['seconds'] for r in rs),
            'iterations_median': statistics.median(r['iterations'] for r in rs),
            'a1_err_max': max(r['a1_err'] for r in rs),
            'a1_err_mean': statistics.fmean(r['a1_err'] for r in rs),
            'prod_err_max': max(r['prod_err'] for r in rs),
            'prod_err_mean': statistics.fmean(r['prod_err'] for r in rs),
            'd_exact': sum(r['d'] == TRUE['d'] for r in rs),
            'J_mean': statistics.fmean(r['J'] for r in rs),
        }

    s = {k: summary(k) for k in rows}
    ratio = s['pyswarms']['median_s'] / s['ours_full']['median_s']
    ratio_stop = s['pyswarms']['median_s'] / s['ours_stop']['median_s']
    n = args.seeds
    ratio_ftol = s['pyswarms_ftol']['median_s'] / s['ours_stop']['median_s']
    targets = {
        'a1_within_2pct': s['identify']['a1_err_max'] <= 0.02,
        'd_exact': s['identify']['d_exact'] == n,
        'product_within_3pct': s['identify']['prod_err_max'] <= 0.03,
        'one_run_le_1s': s['identify']['max_s'] <= 1.0,
        'speedup_ge_3x_same_iterations': ratio >= 3.0,
        'speedup_ge_3x_with_stop': ratio_stop >= 3.0,
        # equal within the search precision: J within precision * J/L (the stop's own
        # resolution), max parameter errors within 0.01 percentage points
        'error_equal_or_better': (
            s['ours_stop']['J_mean'] <= s['pyswarms']['J_mean']
            * (1 + PAPER_PSO.precision / 100)
            and s['ours_stop']['a1_err_max'] <= s['pyswarms']['a1_err_max'] + 1e-4
            and s['ours_stop']['prod_err_max'] <= s['pyswarms']['prod_err_max'] + 1e-4),
    }
    targets = {k: bool(v) for k, v in targets.items()}
    print(f'## PSO vs pyswarms 1.3.0 (noise {args.noise:g} K, L = 100, {n} seeds, '
          f'paper settings, N_max = {args.iterations})\n')
    print('| run | median s | max s | iterations | max a1 err | max k0*b1 err | d exact | mean J |')
    print('| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |')
    labels = {'ours_full': 'ours, all iterations', 'ours_stop': 'ours, precision stop 0.01',
              'pyswarms': 'pyswarms GlobalBestPSO, all iterations',
              'pyswarms_ftol': f'pyswarms, ftol {PYSWARMS_FTOL:g} x {PYSWARMS_FTOL_ITER} iterations',
              'identify': 'identify() end to end (stop)'}
    for k, lab in labels.items():
        v = s[k]
        print(f"| {lab} | {v['median_s']:.4f} | {v['max_s']:.4f} | {v['iterations_median']:.0f} | "
              f"{100 * v['a1_err_max']:.4f} % | {100 * v['prod_err_max']:.4f} % | "
              f"{v['d_exact']}/{n} | {v['J_mean']:.5f} |")
    ratio_ftol = s['pyswarms_ftol']['median_s'] / s['ours_stop']['median_s']
    print(f'\nspeed-up at equal iterations: {ratio:.1f}x; ours with the precision stop against '
          f'pyswarms over N_max: {ratio_stop:.1f}x; against pyswarms with its ftol stop: '
          f'{ratio_ftol:.1f}x')
    print('targets: ' + ', '.join(f'{k} {"met" if v else "MISSED"}' for k, v in targets.items()))
    print()
    print(json.dumps({'noise_c': args.noise, 'seeds': n, 'iterations': args.iterations,
                      'speedup_same_iterations': ratio, 'speedup_with_stop': ratio_stop,
                      'speedup_vs_pyswarms_ftol': ratio_ftol,
                      'summary': s, 'targets': targets}))
    # every stated target decides the exit code, the timing ones too (a miss under machine
    # load is reported as a miss, with the numbers above)
    return 0 if all(targets.values()) else 1


if __name__ == '__main__':
    import benchlib
    sys.exit(benchlib.run(main))
