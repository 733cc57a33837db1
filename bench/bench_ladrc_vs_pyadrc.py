"""LADRC update vs pyadrc 0.6.1 ``StateSpace`` on the same inputs: agreement and speed.

Both implement the same current discrete ESO and law when
``omega_c = w_cl``, ``omega_o = k_eso * w_cl``, ``dead_time_handling='none'``,
magnitude limits = power limits and the ESO started at [y0, 0(, 0)]
(docs/control.md, "pyadrc mapping"). A measurement sequence is recorded once
from a closed loop on the paper plant; both controllers are then fed the same
(y(k), u(k-1), r(k)) and timed side by side in the same run, interleaved,
best of several repeats.

Prints a markdown section and, last, one JSON line.
Usage: python bench/bench_ladrc_vs_pyadrc.py [--steps N] [--repeats R]
"""

import argparse
import json
import platform
import sys
import time

import numpy as np

from skintrace_control.ladrc import Ladrc, LadrcConfig

PMAX = 0.67 * 300.0 ** 2
CASES = [
    # name, order, omega_c, k_eso (omega_o / omega_c), b0
    ('order 1', 1, 0.2, 1.5, 6.9e-4),
    ('order 2', 2, 0.02, 5.0, 1e-5),
]


def record_inputs(order, wc, k_eso, b0, steps, seed=0):
    """(y(k), u(k-1), r(k)) from a closed loop of our controller on a noisy first-order
    plant with half the model's gain (so the limits are hit now and then)."""
    ctl = Ladrc(LadrcConfig(order=order, omega_c=wc, omega_o=k_eso * wc, b0=b0, power_max_w=PMAX))
    rng = np.random.default_rng(seed)
    y, u, ys, us, rs = 5.0, 0.0, [], [], []
    ctl.reset(y, 0.0)
    for k in range(steps):
        r = 80.0 if (k // 200) % 2 == 0 else 50.0
        ys.append(y)
        us.append(u)
        rs.append(r)
        u = ctl.update(y, r).power_w
        y = 0.2308 * y + 0.0023 * u * 0.5 + float(rng.normal(0.0, 0.2))
    return ys, us, rs


def run_ours(order, wc, k_eso, b0, ys, us, rs):
    ctl = Ladrc(LadrcConfig(order=order, omega_c=wc, omega_o=k_eso * wc, b0=b0, power_max_w=PMAX))
    ctl.reset(ys[0], 0.0)
    out = [0.0] * len(ys)
    update, applied = ctl.update, ctl.set_applied_power
    t0 = time.perf_counter()
    for k in range(len(ys)):
        applied(us[k])
        out[k] = update(ys[k], rs[k]).power_w
    return time.perf_counter() - t0, out


def run_pyadrc(pyadrc, order, wc, k_eso, b0, ys, us, rs):
    init = (ys[0], 0.0) if order == 1 else (ys[0], 0.0, 0.0)
    ctl = pyadrc.StateSpace(order, 10.0, b0, wc, k_eso, eso_init=init, m_lim=(0.0, PMAX))
    out = [0.0] * len(ys)
    t0 = time.perf_counter()
    for k in range(len(ys)):
        out[k] = ctl(ys[k], us[k], rs[k])
    return time.perf_counter() - t0, out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--steps', type=int, default=20000)
    ap.add_argument('--repeats', type=int, default=5)
    args = ap.parse_args(argv)
    try:
        import pyadrc
    except ImportError:
        print('## LADRC vs pyadrc\n\npyadrc is not installed: nothing to compare.')
        print(json.dumps({'bench': 'ladrc_vs_pyadrc', 'skipped': 'pyadrc not installed',
                          'pass': False}))
        print('pyadrc is not installed (requirements/bench.txt): the targets are not checked',
              file=sys.stderr)
        return 1
    rows, results = [], []
    for name, order, wc, k_eso, b0 in CASES:
        ys, us, rs = record_inputs(order, wc, k_eso, b0, args.steps)
        t_ours, t_py = [], []
        for _ in range(args.repeats):
            a, out_ours = run_ours(order, wc, k_eso, b0, ys, us, rs)
            b, out_py = run_pyadrc(pyadrc, order, wc, k_eso, b0, ys, us, rs)
            t_ours.append(a)
            t_py.append(b)
        diff = float(np.max(np.abs(np.array(out_ours) - np.array(out_py))))
        us_ours = min(t_ours) / args.steps * 1e6
        us_py = min(t_py) / args.steps * 1e6
        ratio = us_py / us_ours
        saturated = int(np.count_nonzero((np.array(out_ours) <= 0.0) | (np.array(out_ours) >= PMAX)))
        results.append({'case': name, 'order': order, 'omega_c': wc, 'omega_o': k_eso * wc, 'b0': b0,
                        'steps': args.steps, 'max_abs_diff_w': diff,
                        'us_per_step_ours': us_ours, 'us_per_step_pyadrc': us_py,
                        'speedup': ratio, 'saturated_steps': saturated})
        rows.append(f'| {name} | {args.steps} | {diff:.2e} | {us_ours:.2f} | {us_py:.2f} | '
                    f'{ratio:.1f}x | {"pass" if diff <= 1e-9 and ratio >= 2 else "FAIL"} |')
    ok = all(r['max_abs_diff_w'] <= 1e-9 and r['speedup'] >= 2.0 for r in results)
    print('## LADRC update vs pyadrc 0.6.1\n')
    print(f'Same inputs (y(k), u(k-1), r(k)) to both, {args.steps} steps with limits active '
          f'part of the time; best of {args.repeats} interleaved repeats; Python '
          f'{platform.python_version()}, pyadrc {pyadrc.__version__}.\n')
    print('| case | steps | max abs diff [W] | ours [us/step] | pyadrc [us/step] | speed-up | target (<= 1e-9 W, >= 2x) |')
    print('| --- | --- | --- | --- | --- | --- | --- |')
    print('\n'.join(rows))
    print()
    print(json.dumps({'bench': 'ladrc_vs_pyadrc', 'pass': ok, 'cases': results}))
    return 0 if ok else 1


if __name__ == '__main__':
    import benchlib
    sys.exit(benchlib.run(main))
