"""``skintrace identify``: Hammerstein identification (auxiliary model + PSO, paper Sec. 4.1).

    skintrace identify --synthetic --noise-c 0.2 --seed 1 --json
    skintrace identify --bag runs/demo_bag --scale measured-power --start 0 --out model.yaml

Data: ``--synthetic`` simulates the paper plant open loop on a multi-level
excitation (white measurement noise of std ``--noise-c`` K, a power meter
with 0.2 % noise); ``--bag`` reads a recorded rosbag2 MCAP bag
(/pipe/temperature, /heating/frequency, optional /pipe/state).
``--out model.yaml`` writes a model file that ``--preset model.yaml`` (or
``PlantConfig(preset='model.yaml')``) reads.

JSON keys (a contract): k0, a1, b1, d, product_k0_b1, rmse, seconds, scale,
plus method, criterion, iterations, evaluations, converged, window,
n_samples, d_range, pso, k0_source, source, out, ``excitation``
(identifiability, min_identifiability, input_cv, output_std_k, sufficient), ok,
and for --synthetic ``truth`` and ``errors``. A window without enough
excitation (identifiability below its minimum: only the steady gain shows in
it) exits 2 with the reason and writes no model file.
"""

import sys

from .output import print_json, print_table


def add_arguments(parser):
    src = parser.add_mutually_exclusive_group(required=True)
    src.add_argument('--synthetic', action='store_true',
                     help='simulate the paper plant on a multi-level excitation')
    src.add_argument('--bag', metavar='DIR', help='rosbag2 (MCAP) bag directory to identify from')
    parser.add_argument('--circuit', metavar='NAME', default=None,
                        help='bag: the circuit (namespace, e.g. circuit_2) of a multi-circuit '
                             "run's bag (default: the bag's only circuit)")
    parser.add_argument('--noise-c', type=float, default=0.2, metavar='S',
                        help='synthetic: std of the white temperature noise [K] (default 0.2)')
    parser.add_argument('--seed', type=int, default=0, metavar='N',
                        help='synthetic data and PSO seed (default 0)')
    parser.add_argument('--method', choices=('pso', 'lsq'), default='pso',
                        help='standard PSO (default) or the scipy least-squares baseline')
    parser.add_argument('--scale', choices=('fixed-k0', 'measured-power', 'normalised'),
                        default='fixed-k0',
                        help='how the k0/b1 split is fixed (only k0*b1 is identifiable from f, y)')
    parser.add_argument('--power-input', choices=('measured', 'fitted'), default='measured',
                        help='measured-power: identify the linear part from y against the '
                             'measured P (default) or against the fitted k0 f^2')
    parser.add_argument('--k0', type=float, default=0.67,
                        help='k0 for --scale fixed-k0 [W/Hz^2] (default 0.67, the paper)')
    parser.add_argument('--window', type=int, default=100, metavar='L',
                        help='criterion window L [samples] (default 100)')
    parser.add_argument('--start', type=int, default=None, metavar='K',
                        help='bag: sample before the window (default: the last L samples)')
    parser.add_argument('--particles', type=int, default=20, help='PSO swarm size (default 20)')
    parser.add_argument('--iterations', type=int, default=1000,
                        help='PSO N_max (default 1000)')
    parser.add_argument('--pso', choices=('paper', 'standard'), default='paper',
                        help="PSO settings: 'paper' (c1 = c2 = 0.15) or 'standard' "
                             '(c1 = c2 = 1.49445); both w = 0.9 - 0.5 t/N_max')
    parser.add_argument('--precision', type=float, default=None,
                        help='PSO search precision (default 0.01; 0 = run all iterations)')
    parser.add_argument('--d-max', type=int, default=15,
                        help='largest dead time enumerated [samples] (default 15)')
    parser.add_argument('--ambient', type=float, default=None,
                        help='ambient temperature [degC] (default: from /pipe/state, else 0 as '
                             'the paper preset)')
    parser.add_argument('--out', metavar='MODEL.yaml', help='write the identified model file')
    parser.add_argument('--name', default='identified', help='model name in the file')
    parser.add_argument('--json', action='store_true', help='print one JSON object')


class _Progress:
    """A one-line progress bar on stderr, only when stderr is a terminal."""

    def __init__(self, stream=None):
        self.stream = stream or sys.stderr
        self.active = hasattr(self.stream, 'isatty') and self.stream.isatty()
        self.drawn = False

    def __call__(self, t, n_max, best):
        if not self.active:
            return
        width = 30
        fill = int(width * t / max(n_max, 1))
        self.stream.write(f'\ridentify [{"#" * fill}{"." * (width - fill)}] {t}/{n_max} '
                          f'J={best:.5g}')
        self.stream.flush()
        self.drawn = True

    def close(self):
        if self.drawn:
            self.stream.write('\n')
            self.stream.flush()


def run(args):
    from skintrace_control.identification import (errors_vs_truth, identify, pso_settings,
                                                  synthetic_data)

    if args.window < 1:
        raise ValueError(f'--window must be >= 1, got {args.window}')
    if args.d_max < 0:
        raise ValueError(f'--d-max must be >= 0, got {args.d_max}')
    if args.out and not args.out.endswith(('.yaml', '.yml')):
        raise ValueError(f'--out must name a .yaml or .yml file, got {args.out!r}')
    settings = pso_settings(args.pso, particles=args.particles, iterations=args.iterations,
                            precision=args.precision)
    progress = _Progress() if args.method == 'pso' else None
    common = dict(scale=args.scale, k0=args.k0, power_input=args.power_input,
                  method=args.method, window=args.window,
                  d_range=(0, args.d_max), pso=settings, seed=args.seed, name=args.name,
                  progress=progress)
    truth = None
    extra = {}
    try:
        if args.synthetic:
            if args.noise_c < 0:
                raise ValueError(f'--noise-c must be >= 0, got {args.noise_c}')
            start = args.start or 0
            data = synthetic_data(args.noise_c, args.seed, n_samples=start + args.window + 1)
            truth = data.truth
            ambient = data.ambient_c if args.ambient is None else args.ambient
            res = identify(data.frequency_hz, data.temperature_c, power_w=data.power_w,
                           ambient_c=ambient, sample_period_s=data.sample_period_s, start=start,
                           source=f'synthetic paper plant, noise {args.noise_c:g} K, '
                                  f'seed {args.seed}', **common)
        else:
            from skintrace_bringup.bag.samples import read_bag
            bag = read_bag(args.bag, circuit=args.circuit)
            if args.scale == 'measured-power' and bag.power_w is None:
                raise ValueError(f"--scale measured-power needs a measured power: bag "
                                 f"{args.bag!r} has no complete /pipe/state (applied_power_w)")
            ambient = args.ambient if args.ambient is not None else (
                bag.ambient_c if bag.ambient_c is not None else 0.0)
            n = bag.n_samples
            start = args.start if args.start is not None else max(0, n - 1 - args.window)
            res = identify(bag.frequency_hz, bag.temperature_c, power_w=bag.power_w,
                           ambient_c=ambient, sample_period_s=bag.sample_period_s, start=start,
                           source=f'bag {args.bag}', **common)
            extra = {'bag': {'path': args.bag, 'circuit': args.circuit, 'samples': n, 'sample_period_s':
                             bag.sample_period_s, 'held_commands': bag.held_commands,
                             'dropped_samples': bag.dropped_samples, 'topics': bag.topics}}
    finally:
        if progress is not None:
            progress.close()
    exc = res.excitation or {}
    if not res.sufficient_excitation:
        print(f"skintrace identify: error: not enough excitation in the window (samples "
              f"{res.start + 1}..{res.start + res.window}): identifiability "
              f"{exc['identifiability']:.3g} < {exc['min_identifiability']:g} (only the steady "
              "gain shows in it; record a step or a multi-level experiment, or move --start); "
              "no model written", file=sys.stderr)
        if args.json:
            out = {'ok': False, 'excitation': exc, 'start': res.start, 'window': res.window,
                   'out': None, 'source': res.source}
            out.update(extra)
            print_json(out)
        return 2
    if args.out:
        res.write_model(args.out, name=args.name)
    d = res.to_dict()
    out = {'k0': res.k0, 'a1': res.a1, 'b1': res.b1, 'd': res.d,
           'product_k0_b1': res.product_k0_b1, 'rmse': res.rmse, 'seconds': res.seconds,
           'scale': res.scale, 'method': res.method, 'criterion': res.criterion,
           'iterations': res.iterations, 'evaluations': res.evaluations,
           'converged': res.converged, 'window': res.window, 'start': res.start,
           'n_samples': res.n_samples, 'd_range': d['d_range'], 'pso': d['pso'],
           'k0_source': res.k0_source, 'dc_gain_k_per_w': d['dc_gain_k_per_w'],
           'time_constant_s': d['time_constant_s'], 'ambient_c': res.ambient_c,
           'source': res.source, 'out': args.out, 'excitation': exc, 'ok': True}
    out.update(extra)
    if truth is not None:
        out['truth'] = truth
        out['errors'] = errors_vs_truth(res, truth)
    if args.json:
        print_json(out)
    else:
        rows = [('k0', res.k0, 'W/Hz^2'), ('a1', res.a1, ''), ('b1', res.b1, 'K/W'),
                ('d', res.d, 'samples'), ('k0*b1', res.product_k0_b1, 'K/Hz^2'),
                ('rmse', res.rmse, 'K'), ('scale', res.scale, ''), ('method', res.method, ''),
                ('iterations', res.iterations, ''), ('converged', res.converged, ''),
                ('seconds', res.seconds, 's')]
        if truth is not None:
            errs = out['errors']
            rows += [(f'error {k}', 100 * v, '%') for k, v in errs.items() if k != 'd_exact']
            rows.append(('d exact', errs['d_exact'], ''))
        if args.out:
            rows.append(('model file', args.out, ''))
        print_table(rows)
    return 0
