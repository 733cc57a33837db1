#!/usr/bin/env python3
"""The paper's Tab. 2 redone: identified {k0, a1, b1, d} against the noise level.

For each noise level 0.1 .. 0.4 and each seed: the paper plant (k0 = 0.67,
a1 = -0.2308, b1 = 0.0023, d = 6, h = 10 s) run open loop on a multi-level
excitation (5 levels 100-250 Hz, hold 2 samples, seeded), L = 100 samples,
identified by the auxiliary-model criterion (Eq. 27) with the paper's PSO
settings (20 particles, w = 0.9 - 0.5 t/N_max, c1 = c2 = 0.15, precision
0.01, N_max = 1000), d enumerated 0..15, scale 'measured-power' (k0 from a
power meter with 0.2 % noise per sample, so all four parameters are estimated;
the linear part is identified from y against the measured P).

Two readings of "noise" (the paper does not define it; docs/identification.md):

- primary: the std of the white measurement noise of the temperature, in K
  (PlantConfig.noise_std_c);
- secondary: a noise-to-signal ratio, noise std = ratio x std of the
  noise-free output over the window (same seeds and excitation).

Writes docs/table2.md and prints one JSON line. Run:
    bash -c 'source scripts/env.sh; python bench/table2.py'
"""

import argparse
import json
import os
import statistics
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
for sub in ('src/skintrace_control', 'src/skintrace_plant'):
    p = os.path.join(HERE, '..', sub)
    if p not in sys.path:
        sys.path.append(p)

from skintrace_control.identification import identify, synthetic_data  # noqa: E402

LEVELS = (0.1, 0.2, 0.3, 0.4)
TRUE = {'k0': 0.67, 'a1': -0.2308, 'b1': 0.0023, 'd': 6}
#: Tab. 2 of the paper (docs/paper.md).
PAPER = {'k0': (0.6713, 0.6697, 0.6693, 0.6704), 'a1': (-0.2320, -0.2315, -0.2288, -0.2289),
         'b1': (0.00206, 0.0023, 0.0026, 0.0029), 'd': (5.9993, 5.9980, 5.9986, 5.9986)}
PARAMS = ('k0', 'a1', 'b1', 'd')
FMT = {'k0': '{:.4f}', 'a1': '{:.4f}', 'b1': '{:.5f}', 'd': '{:.4f}'}
SFMT = {'k0': '{:.4f}', 'a1': '{:.4f}', 'b1': '{:.1e}', 'd': '{:.2f}'}


def run_one(noise_c, seed, window):
    data = synthetic_data(noise_c, seed, n_samples=window + 1)
    r = identify(data.frequency_hz, data.temperature_c, power_w=data.power_w,
                 scale='measured-power', window=window, pso='paper', seed=seed,
                 ambient_c=data.ambient_c)
    return {'k0': r.k0, 'a1': r.a1, 'b1': r.b1, 'd': r.d, 'product': r.product_k0_b1,
            'rmse': r.rmse, 'iterations': r.iterations, 'seconds': r.seconds}


def signal_std(seed, window):
    clean = synthetic_data(0.0, seed, n_samples=window + 1)
    return float(np.std(clean.temperature_c[1:]))


def stats(rows):
    out = {}
    for key in PARAMS + ('product', 'rmse', 'iterations', 'seconds'):
        vals = [r[key] for r in rows]
        out[key] = (statistics.fmean(vals), statistics.stdev(vals) if len(vals) > 1 else 0.0)
    out['d_exact'] = sum(r['d'] == TRUE['d'] for r in rows)
    return out


def table(title, levels_label, results, n, note, paper=True):
    lines = [f'### {title}', '', note, '']
    head = '| parameter | true |' + ''.join(f' {levels_label} {lv:g} |' for lv in LEVELS)
    lines += [head, '| --- | ---: |' + ' ---: |' * len(LEVELS)]
    for key in PARAMS:
        cells = []
        for i, lv in enumerate(LEVELS):
            m, s = results[lv][key]
            c = FMT[key].format(m) + ' &plusmn; ' + SFMT[key].format(s)
            if paper:
                c += ' (paper ' + FMT[key].format(PAPER[key][i]) + ')'
            cells.append(c)
        lines.append(f'| {key} | {TRUE[key]:g} | ' + ' | '.join(cells) + ' |')
    cells = [f"{results[lv]['product'][0]:.4e} &plusmn; {results[lv]['product'][1]:.1e}"
             for lv in LEVELS]
    lines.append(f"| k0*b1 | {TRUE['k0'] * TRUE['b1']:.4e} | " + ' | '.join(cells) + ' |')
    cells = [f"{results[lv]['d_exact']}/{n}" for lv in LEVELS]
    lines.append('| d exact | | ' + ' | '.join(cells) + ' |')
    cells = [f"{results[lv]['rmse'][0]:.3f}" for lv in LEVELS]
    lines.append('| residual rms [K] | | ' + ' | '.join(cells) + ' |')
    cells = [f"{results[lv]['iterations'][0]:.0f}" for lv in LEVELS]
    lines.append('| PSO iterations (mean) | | ' + ' | '.join(cells) + ' |')
    return lines + ['']


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--seeds', type=int, default=20)
    ap.add_argument('--window', type=int, default=100)
    ap.add_argument('--out', default=os.path.join(HERE, '..', 'docs', 'table2.md'))
    args = ap.parse_args(argv)
    if args.seeds < 2:
        raise SystemExit('table2: --seeds must be >= 2 (a std needs two runs)')
    t0 = time.perf_counter()
    seeds = range(args.seeds)
    kelvin = {lv: stats([run_one(lv, s, args.window) for s in seeds]) for lv in LEVELS}
    sig = {s: signal_std(s, args.window) for s in seeds}
    nsr = {lv: stats([run_one(lv * sig[s], s, args.window) for s in seeds]) for lv in LEVELS}
    elapsed = time.perf_counter() - t0
    mean_sig = statistics.fmean(sig.values())

    doc = ['# Table 2 redone: identification against the noise level', '',
           'Generated by `bench/table2.py` (do not edit by hand). Paper plant k0 = 0.67 W/Hz^2, '
           'a1 = -0.2308, b1 = 0.0023 K/W, d = 6, h = 10 s; L = 100 samples of a multi-level '
           'excitation (5 levels 100-250 Hz, hold 2 samples); auxiliary-model criterion (Eq. 27) '
           "minimised by the standard PSO with the paper's settings (20 particles, "
           'w = 0.9 - 0.5 t/N_max, c1 = c2 = 0.15, precision 0.01, N_max = 1000), d enumerated '
           "0..15; scale 'measured-power' (k0 fitted to a power meter with 0.2 % noise per "
           'sample, the linear part identified from y against that measured power). '
           f'Mean &plusmn; std over {args.seeds} seeds per level; the paper\'s value in '
           'brackets. What "noise" means: docs/identification.md.', '']
    doc += table('Noise = std of the white temperature measurement noise [K] (primary reading)',
                 'noise [K]', kelvin, args.seeds,
                 'Noise e(k) of Eq. 22 white, std 0.1 .. 0.4 K on the measured temperature.')
    doc += table('Noise = noise-to-signal ratio (secondary reading)', 'ratio', nsr, args.seeds,
                 f'Noise std = ratio x std of the noise-free output over the window '
                 f'(mean std {mean_sig:.1f} K, so ratio 0.4 is about {0.4 * mean_sig:.0f} K).')
    def dev(res, key, lv):
        return 100 * (res[lv][key][0] - TRUE[key]) / abs(TRUE[key])

    def spread(res, key, lv):
        return 100 * res[lv][key][1] / abs(TRUE[key])

    paper_b1 = [100 * (v - TRUE['b1']) / TRUE['b1'] for v in PAPER['b1']]
    paper_a1 = [100 * (v - TRUE['a1']) / abs(TRUE['a1']) for v in PAPER['a1']]
    doc += ['### Reading the numbers', '',
            f'- Noise in kelvin: the estimates are centred on the true values and tight. At '
            f'0.4 K the mean of a1 is off by {dev(kelvin, "a1", 0.4):+.2f} % (std '
            f'{spread(kelvin, "a1", 0.4):.2f} %), of b1 by {dev(kelvin, "b1", 0.4):+.2f} % '
            f'(std {spread(kelvin, "b1", 0.4):.2f} %); d is exact in '
            f'{kelvin[0.4]["d_exact"]}/{args.seeds} runs. The paper\'s b1 moves by '
            f'{paper_b1[0]:+.0f} % .. {paper_b1[-1]:+.0f} % and its a1 by '
            f'{min(paper_a1):+.1f} % .. '
            f'{max(paper_a1):+.1f} % over the same levels: far more than this estimator spreads '
            'if the noise is a few tenths of a kelvin.',
            f'- Noise as a noise-to-signal ratio: at 0.4 the std of a1 is '
            f'{spread(nsr, "a1", 0.4):.1f} % and of b1 {spread(nsr, "b1", 0.4):.1f} %, the means '
            f'off by {dev(nsr, "a1", 0.4):+.1f} % and {dev(nsr, "b1", 0.4):+.1f} %. The a1 spread '
            "then exceeds the paper's a1 deviations, the b1 spread stays below its b1 drift, and "
            "the paper's monotone rise of b1 with the noise (0.00206 -> 0.0029) appears under "
            'neither reading: the output-error criterion of Eq. 27 has no equation-error bias '
            'under white noise.',
            '- The paper reports d as 5.998 etc.: a mean over runs of a continuous coordinate. '
            'Here d is an integer enumerated in the criterion; its mean is 6 exactly when every '
            'run finds 6.',
            '- k0 comes from the power meter alone (P vs f^2), so it does not depend on the '
            'temperature noise; from f and y alone only k0*b1 is identifiable (docs/paper.md '
            'point 4).', '',
            f'Runtime: {elapsed:.1f} s for {2 * len(LEVELS) * args.seeds} identifications.', '']
    with open(args.out, 'w', encoding='utf-8') as fh:
        fh.write('\n'.join(doc))
    print('\n'.join(doc))

    def jsonable(res):
        return {str(lv): {k: v for k, v in r.items()} for lv, r in res.items()}

    print(json.dumps({'seeds': args.seeds, 'seconds': elapsed, 'kelvin': jsonable(kelvin),
                      'noise_to_signal': jsonable(nsr), 'mean_signal_std_k': mean_sig,
                      'out': os.path.relpath(args.out)}))
    return 0


if __name__ == '__main__':
    sys.exit(main())
