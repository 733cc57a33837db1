"""Commissioning benchmark: `skintrace commission` through the graph on
generated plants, checked against each plant's truth (which only the bench
knows; the command sees the plant only through the recorded topics).

    bash -c 'source scripts/env.sh; python bench/bench_commission.py [--plants N] [--out DIR]'

Per plant: d exact, static gain error, experiment length and its peak
temperature against the limit; the commissioned LADRC through the graph
(settling / floor, overshoot, dip); the same tuning in-process on the
perturbed truth (gain x0.8 and x1.25, d +-1); the IAE of the setpoint step and
of the load disturbance against the three baselines (scored with the
commissioning objective's scenarios on the identified model, i.e. the
scenario set the LADRC and the PID were searched on); the wall time of the
command against a bare graph run (`skintrace up`, same sample count) in the
same script. Writes ``bench/commission_results.json`` and prints a markdown
section for BENCHMARKS.md. Exit code 1 when a run failed.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from skintrace_bringup.perturbed_truth import perturbed_runs

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PAPER_GAIN = 0.67 * 0.0023 / (1 - 0.2308)   # K/Hz^2, the paper's static gain

#: (name, d, a1, static gain x paper, disturbance, noise K, setpoint C, preset or None, v):
#: the plants of skintrace_bringup.commission_sweep.BENCH_PLANTS (one list for the bench,
#: the measurement sweep and its CI gate)
def _plants():
    from skintrace_bringup.commission_sweep import BENCH_PLANTS
    return [(p.name, p.d, None if p.preset else p.a1, None if p.preset else p.gain_x,
             p.disturbance, p.noise_c, p.setpoint_c, p.preset, p.velocity_m_s)
            for p in BENCH_PLANTS]


PLANTS = _plants()


def env():
    e = dict(os.environ)
    e.setdefault('ROS_DOMAIN_ID', '180')
    return e


def write_plant(path, d, a1, gain_x):
    """A Hammerstein plant with k0 = 0.67 and b1 chosen for the static gain."""
    import yaml
    b1 = gain_x * PAPER_GAIN / 0.67 * (1 + a1)
    doc = {'model': {'type': 'hammerstein', 'name': os.path.basename(path), 'k0_w_per_hz2': 0.67,
                     'a1': a1, 'b1': b1, 'd': d, 'sample_period_s': 10.0,
                     'nominal_velocity_m_s': 0.5, 'ambient_c': 0.0, 'source': 'bench'}}
    with open(path, 'w', encoding='utf-8') as fh:
        yaml.safe_dump(doc, fh)
    return path


def identified_problem(plant_dir, setpoint_c, f_max_hz=300.0):
    """What the tuning was given for a commissioned plant of a run's ``--out`` folder: its
    identified ``model.yaml`` as (model, power_min_w, power_max_w, rise_k, model document)."""
    import yaml
    from skintrace_plant.presets import get_preset
    from skintrace_plant.thermal import DiscreteFOPDT
    path = os.path.join(plant_dir, 'model.yaml')
    with open(path, encoding='utf-8') as fh:
        m = yaml.safe_load(fh)['model']
    model = DiscreteFOPDT(m['a1'], m['b1'], m['d'], m['sample_period_s'])
    nl = get_preset(path).nonlinearity(f_max_hz)
    return model, float(nl.power_w(0.0)), float(nl.max_power_w), setpoint_c - m['ambient_c'], m


def truth(preset_path, disturbance, v):
    from skintrace_plant.presets import get_preset
    pre = get_preset(preset_path)
    m = pre.discrete_model(v)
    g = m.gain_k_per_w * (1.5 if disturbance == 'input' else 1.0)
    return pre, m, g


def settling_bounds(pre, m, disturbance, setpoint):
    """What the true plant allows, in floors (:mod:`skintrace_control.settling_bound`): the
    time-optimal settling with perfect knowledge within the converter's power range, and
    the least nominal settling any causal controller reaches while the perturbed truth
    keeps overshoot <= 10 % and settling <= 6 floors (noise-free, a lower bound)."""
    from skintrace_control.settling_bound import robust_settling_bound, time_optimal_settling
    nl = pre.nonlinearity(300.0)
    rise = setpoint - pre.ambient_c
    filt = (1.0, 0.5) if disturbance == 'input' else (1.0,)
    lo, hi = float(nl.power_w(0.0)), float(nl.max_power_w)
    to = time_optimal_settling(m, rise, lo, hi, input_filter=filt)
    rb = robust_settling_bound(m, rise, lo, hi, input_filter=filt)
    return (None if to is None else to['floors']), (None if rb is None else rb['floors'])


def bare_graph_wall(tmp, samples):
    """Wall time of a bare `skintrace up` (paper launch, same number of samples)."""
    t = time.monotonic()
    r = subprocess.run([os.path.join(ROOT, 'skintrace'), 'up', '--duration-s',
                        str(samples * 10.0), '--json', '--log-dir', os.path.join(tmp, 'bare_logs')],
                       env=env(), cwd=ROOT, capture_output=True, text=True)
    return time.monotonic() - t, r.returncode


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument('--plants', type=int, default=len(PLANTS))
    ap.add_argument('--out', default=None)
    ap.add_argument('--experiment', default='open_loop')
    ap.add_argument('--render', action='store_true',
                    help='run nothing new: report the plants whose runs are in --out')
    args = ap.parse_args(argv)
    tmp = args.out or tempfile.mkdtemp(prefix='bench_commission_')
    os.makedirs(tmp, exist_ok=True)
    rows = []
    failed = 0
    bare_path = os.path.join(tmp, 'bare.json')
    if not args.render and not os.path.exists(bare_path):
        # the bare graph run just before the first plant (the paper plant), so that the
        # wall-time ratio compares two runs under the same machine load
        bare, rc = bare_graph_wall(tmp, 150 + 120)
        with open(bare_path, 'w') as fh:
            json.dump([bare, rc, os.getloadavg()[0]], fh)
    for name, d, a1, gx, dist, noise, sp, preset, v in PLANTS[:args.plants]:
        if preset is None:
            preset = write_plant(os.path.join(tmp, f'{name}.yaml'), d, a1, gx)
        v = v or 0.5
        pre, m, g_true = truth(preset, dist, v)
        out = os.path.join(tmp, name)
        cmd = [os.path.join(ROOT, 'skintrace'), 'commission', '--plant-model', preset,
               '--disturbance', dist, '--noise-c', str(noise), '--seed', '1',
               '--setpoint-c', str(sp), '--velocity-m-s', str(v), '--experiment',
               args.experiment, '--out', out, '--json']
        done = os.path.join(out, 'report.json')
        if os.path.exists(done):
            # resumable: a plant already commissioned into --out is read back
            with open(done) as fh:
                res = json.load(fh)
            r = subprocess.CompletedProcess(cmd, 0, json.dumps(res), '')
            wall = res['wall_s']
        elif args.render or os.path.exists(out):
            continue
        else:
            t0 = time.monotonic()
            r = subprocess.run(cmd, env=env(), cwd=ROOT, capture_output=True, text=True)
            wall = time.monotonic() - t0
        if r.returncode != 0:
            failed += 1
            rows.append({'plant': name, 'error': (r.stderr.strip().splitlines() or ['?'])[-1],
                         'command': ' '.join(cmd)})
            print(f'{name}: FAILED {rows[-1]["error"]}', file=sys.stderr, flush=True)
            continue
        res = json.loads(r.stdout.strip().splitlines()[-1])
        wall = res['wall_s']   # the command's own wall time (from its start to the JSON line)
        mod = res['model']
        floor = (m.d + 1) * 10.0
        ver = res['verification']
        b = res['baselines']
        best_sp = min(b[k]['iae_setpoint'] for k in ('pi_simc', 'pi_smith_imc', 'pid_searched'))
        best_ld = min(b[k]['iae_load'] for k in ('pi_simc', 'pi_smith_imc', 'pid_searched'))
        row = {
            'plant': name, 'd_true': int(m.d), 'd_id': int(mod['d']),
            'gain_true_k_per_w': g_true, 'gain_id_k_per_w': mod['static_gain_k_per_w'],
            'gain_error_pct': 100 * (mod['static_gain_k_per_w'] - g_true) / g_true,
            'static_curve': mod['power_curve']['type'],
            'experiment_samples': res['experiment_samples'],
            'experiment_max_c': res['experiment_max_temperature_c'],
            'limit_c': res['max_temperature_c'],
            'settling_floors': (None if ver['settling_time_s'] is None
                                else ver['settling_time_s'] / floor),
            'predicted_settling_floors': (None if res['predicted']['settling_time_s'] is None
                                          else res['predicted']['settling_time_s'] / floor),
            'overshoot_pct': ver['overshoot_pct'], 'undershoot_pct': ver['undershoot_pct'],
            'load_max_deviation_k': ver['load']['max_deviation_k'],
            'iae_ratio_setpoint': b['ladrc']['iae_setpoint'] / best_sp,
            'iae_ratio_load': b['ladrc']['iae_load'] / best_ld,
            'iae_setpoint': {k: b[k]['iae_setpoint'] for k in b},
            'iae_load': {k: b[k]['iae_load'] for k in b},
            'tune_s': res['wall_tune_s'], 'wall_s': wall, 'command': ' '.join(cmd),
            'wall_parts_s': {k: res.get(k) for k in ('wall_experiment_s', 'wall_tune_s',
                                                     'wall_baselines_wait_s', 'wall_verify_s')},
            'wall_breakdown_s': res.get('wall_breakdown_s'),
            'perturbed': perturbed_runs(res['params_file'], pre, dist, v, sp, floor),
        }
        row['bound_time_optimal_floors'], row['bound_robust_floors'] = settling_bounds(
            pre, m, dist, sp)
        rows.append(row)
        print(f"{name}: d {row['d_id']}/{row['d_true']} gain {row['gain_error_pct']:+.2f} % "
              f"settle {row['settling_floors']} fl os {row['overshoot_pct']:.2f} dip "
              f"{row['undershoot_pct']:.2f} iae {row['iae_ratio_setpoint']:.2f}/"
              f"{row['iae_ratio_load']:.2f} wall {wall:.0f} s", file=sys.stderr, flush=True)
    bare = rc = None
    if os.path.exists(bare_path):
        with open(bare_path) as fh:
            bare, rc = json.load(fh)[:2]
    report = {'rows': rows, 'bare_graph_wall_s': bare, 'bare_graph_rc': rc,
              'load_average': os.getloadavg()}
    with open(os.path.join(ROOT, 'bench', 'commission_results.json'), 'w') as fh:
        json.dump(report, fh, indent=1, default=float)
    print(markdown(report))
    # last line: the measurements as JSON (bench/benchlib.py keeps it in the results file)
    print(json.dumps({'plants': len(rows), 'failed': failed, 'targets': TARGETS},
                     default=float))
    # a failed plant or a missed target decides the exit code
    return 1 if failed or not all(t['met'] for t in TARGETS.values()) else 0


TARGETS = {}


def _fmt(x, f='{:.2f}'):
    return '-' if x is None else f.format(x)


def markdown(rep):
    rows = [r for r in rep['rows'] if 'error' not in r]
    lines = ['## Commissioning (`bench/bench_commission.py`)', '',
             f"{len(rep['rows'])} plants, {len(rows)} commissioned; machine load average "
             f"{rep['load_average'][0]:.1f} on 2 cores during the run.", '',
             '| plant | d id/true | gain err % | curve | exp. samples | exp. max / limit C | '
             'settle / floor (pred.) | bound / floor: time-opt., robust | overshoot % | dip % | perturbed worst settle / floor, '
             'overshoot % | IAE ratio step / load | wall s |',
             '| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |']
    for r in rows:
        pv = [p for p in r['perturbed'].values() if p['reachable']]
        ws = max((p['settling_floors'] or 99.0) for p in pv) if pv else None
        wo = max(p['overshoot_pct'] for p in pv) if pv else None
        lines.append(
            f"| {r['plant']} | {r['d_id']}/{r['d_true']} | {r['gain_error_pct']:+.2f} | "
            f"{r['static_curve']} | {r['experiment_samples']} | {r['experiment_max_c']:.1f} / "
            f"{r['limit_c']:g} | {_fmt(r['settling_floors'])} ({_fmt(r['predicted_settling_floors'])}) | "
            f"{_fmt(r.get('bound_time_optimal_floors'))}, {_fmt(r.get('bound_robust_floors'))} | "
            f"{r['overshoot_pct']:.2f} | {r['undershoot_pct']:.2f} | {_fmt(ws)}, {_fmt(wo)} | "
            f"{r['iae_ratio_setpoint']:.2f} / {r['iae_ratio_load']:.2f} | {r['wall_s']:.0f} |")
    for r in rep['rows']:
        if 'error' in r:
            lines.append(f"| {r['plant']} | failed: {r['error']} |")
    if rows:
        st = [r['settling_floors'] if r['settling_floors'] is not None else 99 for r in rows]
        pv = [p for r in rows for p in r['perturbed'].values() if p['reachable']]
        lines += ['', '| target | measured | met |', '| --- | --- | --- |']

        def t(name, val, ok):
            lines.append(f'| {name} | {val} | {"yes" if ok else "no"} |')
            TARGETS[name] = {'measured': val, 'met': bool(ok)}
        t('d exact on every plant', f"{sum(r['d_id'] == r['d_true'] for r in rows)}/{len(rows)}",
          all(r['d_id'] == r['d_true'] for r in rows))
        ge = max(abs(r['gain_error_pct']) for r in rows)
        t('static gain within 5 %', f'max {ge:.2f} %', ge <= 5)
        es = max(r['experiment_samples'] for r in rows)
        t('experiment <= 150 samples', f'max {es}', es <= 150)
        ex = max(r['experiment_max_c'] - r['limit_c'] for r in rows)
        t('max_temperature_c never exceeded', f'closest {ex:+.2f} K to the limit', ex < 0)
        bt = [r.get('bound_time_optimal_floors') for r in rows]
        br = [r.get('bound_robust_floors') for r in rows]
        bound = ''
        if all(b is not None for b in bt + br):
            bound = (f' (bounds: time-optimal max {max(bt):.2f}, robust max {max(br):.2f}; '
                     f'median {float(np.median(bt)):.2f}, {float(np.median(br)):.2f})')
        t('settling <= 4 x floor on every plant', f'max {max(st):.2f}' + bound, max(st) <= 4)
        t('median settling <= 2.5 x floor', f'{float(np.median(st)):.2f}', np.median(st) <= 2.5)
        om = max(r['overshoot_pct'] for r in rows)
        t('overshoot <= 5 %', f'max {om:.2f} %', om <= 5)
        dm = max(r['undershoot_pct'] for r in rows)
        t('no dip > 2 % of the step', f'max {dm:.2f} %', dm <= 2)
        po = max(p['overshoot_pct'] for p in pv)
        ps = max((p['settling_floors'] or 99.0) for p in pv)
        t('perturbed truth: overshoot <= 10 %', f'max {po:.2f} %', po <= 10)
        t('perturbed truth: settling <= 6 x floor', f'max {ps:.2f}', ps <= 6)
        rs = float(np.median([r['iae_ratio_setpoint'] for r in rows]))
        rl = [r['iae_ratio_load'] for r in rows]
        t('setpoint IAE <= best baseline (median plant)', f'median ratio {rs:.3f}', rs <= 1.0)
        t('load IAE <= 0.8 x best baseline', f'median {float(np.median(rl)):.3f}, max '
          f'{max(rl):.3f}', max(rl) <= 0.8)
        paper = [r for r in rows if r['plant'] == 'paper']
        if paper:
            w = paper[0]['wall_s']
            bw = rep['bare_graph_wall_s']
            parts = ''
            wp, bd = paper[0].get('wall_parts_s') or {}, paper[0].get('wall_breakdown_s')
            if bd and all(wp.get(k) is not None for k in ('wall_experiment_s', 'wall_tune_s',
                                                         'wall_baselines_wait_s',
                                                         'wall_verify_s')):
                parts = (f" (experiment {wp['wall_experiment_s']:.1f} s of which start-up "
                         f"{bd['experiment']['startup_s']:.1f}; identification "
                         f"{bd['identify_s']:.1f}; LADRC search {wp['wall_tune_s']:.1f}; "
                         f"baseline wait {wp['wall_baselines_wait_s']:.1f}; verification "
                         f"{wp['wall_verify_s']:.1f} of which start-up "
                         f"{bd['verify']['startup_s']:.1f})")
            t('whole command <= 30 s (paper plant)', f"{w:.1f} s{parts}; bare graph run "
              + (f"{bw:.1f} s (ratio {w / bw:.2f})" if bw else 'not measured'), w <= 30)
    lines += ['', 'Bounds (`skintrace_control.settling_bound`, on the true plant with its D(z) '
              'and power range, noise-free): "time-opt." is the time-optimal settling with '
              'perfect knowledge (full power, then hold: what the converter allows); "robust" '
              'is the least nominal settling any causal controller can reach while the '
              'perturbed truth keeps overshoot <= 10 % and settling <= 6 floors (told the plant '
              'as soon as any measurement could tell it apart: a lower bound).',
              '', 'Where each figure is scored: settling / overshoot / dip are measured on the '
              '*true* plant through the graph (unseen by the tuning: the plant node with its '
              'D(z), noise and true static curve; "pred." is the identified model\'s prediction). '
              'Perturbed truth: the tuning in-process on the true plant with b1 x0.8/x1.25 and '
              'd +-1 (unseen; combinations the converter cannot bring to the setpoint are left '
              'out). IAE ratios: the commissioned LADRC over the best of SIMC PI, IMC '
              'Smith-predictor PI and the searched PID (behind the same model reference, '
              'objective and budget), each scored on the identified model, i.e. the scenario '
              'set the LADRC and the PID were searched on.']
    return '\n'.join(lines)


if __name__ == '__main__':
    import benchlib
    sys.exit(benchlib.run(main))
