"""In-process check of the commissioning tuning on the identified models of a
`bench_commission.py --out DIR` run: the searches, the true plant and the
perturbed truth, without the graph (minutes instead of the graph's 10-20).

    bash -c 'source scripts/env.sh; python bench/investigations/commission_inprocess.py DIR [--structure S]
             [--out-json FILE] [PLANT ...]'

For each plant in DIR (its identified ``model.yaml``, from the graph's experiment bag):
the LADRC and the PID searched with the commissioning objective (same budget, same
``--structure``: 'reference', the model reference, or 'prefilter', the setpoint prefilter),
the SIMC PI and the IMC Smith PI, all scored on the identified model (the searched
scenario set); then the commissioned LADRC, written as a parameter file with the
command's own ``params_doc`` and built back by ``simulate --controller-params``'s loader,
run in-process (``closed_loop.simulate``) on the *true* plant (its D(z), noise and static
curve; unseen by the tuning) and on the perturbed truth (b1 x0.8/x1.25, d +-1). Prints
one line per plant and a summary; a JSON line last.
"""

import argparse
import json
import os
import sys
import tempfile
import time

import numpy as np
import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, 'bench'))


def true_run(params_file, pre, dist, v, setpoint, noise, seed, floor):
    import argparse as ap
    from skintrace_bringup.cli.simulate import controller_from_params
    from skintrace_control import metrics as M
    from skintrace_control.closed_loop import simulate
    from skintrace_control.commission_tuning import undershoot_pct
    from skintrace_plant.simulator import PlantConfig
    pc = PlantConfig(preset='paper', flow_velocity_m_s=v, disturbance=dist, noise_std_c=noise,
                     seed=seed)
    ctl, cmd = controller_from_params(params_file, pc, ap.Namespace(inverse='model',
                                                                     slew_hz_per_s=None))
    tr = simulate(pc, ctl, cmd, setpoint, max(1500.0, 30 * floor), preset=pre)
    y0 = float(tr.true_c[0])
    ts = M.settling_time_s(tr.time_s, tr.true_c, setpoint, initial=y0)
    return {'settling_floors': None if ts is None else ts / floor,
            'overshoot_pct': M.overshoot_pct(tr.true_c, setpoint, initial=y0),
            'undershoot_pct': undershoot_pct(tr.true_c, setpoint, y0)}


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument('dir')
    ap.add_argument('plants', nargs='*')
    ap.add_argument('--structure', default='reference', choices=('reference', 'prefilter'))
    ap.add_argument('--out-json', default=None)
    ap.add_argument('--no-pid', action='store_true', help='skip the PID search')
    ap.add_argument('--pid-both', action='store_true',
                    help="also search the PID of the other structure ('prefilter' for "
                         "'reference'): the LADRC's IAE ratios against both baseline sets")
    ap.add_argument('--no-truth', action='store_true',
                    help='skip the true-plant and perturbed runs (searches and ratios only)')
    args = ap.parse_args(argv)
    from bench_commission import PLANTS, Perturbed, identified_problem, truth, write_plant
    from skintrace_bringup.commission_io import params_doc
    from skintrace_control import commission_tuning as ct
    tmp = tempfile.mkdtemp(prefix='commission_inprocess_')
    rows = []
    for name, d, a1, gx, dist, noise, sp, preset, v in PLANTS:
        pdir = os.path.join(args.dir, name)
        if (args.plants and name not in args.plants) or not os.path.exists(
                os.path.join(pdir, 'model.yaml')):
            continue
        if preset is None:
            preset = write_plant(os.path.join(tmp, f'{name}.yaml'), d, a1, gx)
        v = v or 0.5
        pre, m_true, _ = truth(preset, dist, v)
        model, pmin, pmax, rise, _ = identified_problem(pdir, sp)
        t0 = time.perf_counter()
        lad, li = ct.tune_ladrc(model, rise, pmin, pmax, seed=1, structure=args.structure)
        t_lad = time.perf_counter() - t0
        entries = [('ladrc', lad, li)]
        if not args.no_pid:
            pid, pi_ = ct.tune_pid(model, rise, pmin, pmax, seed=1, structure=args.structure)
            entries.append(('pid_searched', pid, pi_))
        if args.pid_both:
            other = 'prefilter' if args.structure == 'reference' else 'reference'
            pid2, pi2 = ct.tune_pid(model, rise, pmin, pmax, seed=1, structure=other)
            entries.append((f'pid_searched_{other}', pid2, pi2))
        entries += [('pi_simc', ct.simc_pi(model, pmin, pmax), {}),
                    ('pi_smith_imc', ct.smith_pi(model, pmin, pmax), {})]
        sc = ct._scored(entries, model, rise, pmin, pmax)
        floor_id = ct.floor_s(model)
        floor = (m_true.d + 1) * 10.0
        base = [k for k in sc if k != 'ladrc' and not k.startswith('pid_searched_')]
        det = sc['ladrc']['details']
        best_sp = min(sc[k]['details']['nominal']['iae'] for k in base)
        best_ld = min(sc[k]['details']['load_iae'] for k in base)
        # the other baseline set: the PID of the other structure in place of the same one
        alt = [k for k in sc if k.startswith('pid_searched_')]
        alt_set = [k for k in base if k != 'pid_searched'] + alt
        pfile = os.path.join(tmp, f'{name}-params.yaml')
        with open(pfile, 'w') as fh:
            yaml.safe_dump(params_doc(lad, os.path.join(pdir, 'model.yaml'), sp, 300.0, 10.0),
                           fh)
        tr = (true_run(pfile, pre, dist, v, sp, noise, 2, floor) if not args.no_truth else
              {'settling_floors': None, 'overshoot_pct': float('nan'),
               'undershoot_pct': float('nan')})
        pert = {}
        for g in (0.8, 1.25) if not args.no_truth else ():
            for s in (-1, 1):
                pp = Perturbed(pre, g, s)
                reach = pp.discrete_model(v).gain_k_per_w * (1.5 if dist == 'input' else 1.0)
                if reach * pmax <= sp - pre.ambient_c:
                    continue
                pert[f'x{g:g} d{s:+d}'] = true_run(pfile, pp, dist, v, sp, noise, 3, floor)
        row = {'plant': name, 'objective': sc['ladrc']['objective'],
               'search_s': t_lad, 'x': li['x'],
               'model_nominal_floors': det['nominal']['settling_time_s'] / floor_id,
               'model_box_floors': det['worst_settling_time_s'] / floor_id,
               'model_box_overshoot_pct': det['worst_overshoot_pct'],
               'iae_ratio_setpoint': det['nominal']['iae'] / best_sp,
               'iae_ratio_load': det['load_iae'] / best_ld,
               'iae_ratio_other_set': None if not alt else [
                   det['nominal']['iae'] / min(sc[k]['details']['nominal']['iae'] for k in alt_set),
                   det['load_iae'] / min(sc[k]['details']['load_iae'] for k in alt_set)],
               'iae_setpoint': {k: sc[k]['details']['nominal']['iae'] for k in sc},
               'iae_load': {k: sc[k]['details']['load_iae'] for k in sc},
               'objective_all': {k: sc[k]['objective'] for k in sc},
               'true': tr, 'perturbed': pert}
        rows.append(row)
        ws = max((p['settling_floors'] or 99) for p in pert.values()) if pert else None
        wo = max(p['overshoot_pct'] for p in pert.values()) if pert else None
        print(f"{name}: J {row['objective']:.2f} search {t_lad:.1f} s | model nom "
              f"{row['model_nominal_floors']:.2f} box {row['model_box_floors']:.2f} fl "
              f"{row['model_box_overshoot_pct']:.1f} % | true {tr['settling_floors']} fl "
              f"os {tr['overshoot_pct']:.2f} dip {tr['undershoot_pct']:.2f} | perturbed "
              f"{ws} fl {wo} % | IAE {row['iae_ratio_setpoint']:.3f} / "
              f"{row['iae_ratio_load']:.3f}"
              + ('' if not alt else ' (other PID: {:.3f} / {:.3f})'.format(
                  *row['iae_ratio_other_set'])), flush=True)
    if rows:
        st = [r['true']['settling_floors'] or 99 for r in rows]
        pv = [p for r in rows for p in r['perturbed'].values()]
        summary = {
            'true_settling_floors_median': float(np.median(st)), 'true_settling_floors_max': max(st),
            'true_overshoot_pct_max': max(r['true']['overshoot_pct'] for r in rows),
            'true_dip_pct_max': max(r['true']['undershoot_pct'] for r in rows),
            'perturbed_overshoot_pct_max': max(p['overshoot_pct'] for p in pv) if pv else None,
            'perturbed_settling_floors_max': max((p['settling_floors'] or 99) for p in pv)
            if pv else None,
            'iae_ratio_setpoint_median': float(np.median([r['iae_ratio_setpoint'] for r in rows])),
            'iae_ratio_load_median': float(np.median([r['iae_ratio_load'] for r in rows])),
            'iae_ratio_load_max': max(r['iae_ratio_load'] for r in rows),
            'search_s_median': float(np.median([r['search_s'] for r in rows])),
            'iae_ratio_other_set_median': None if rows[0]['iae_ratio_other_set'] is None else [
                float(np.median([r['iae_ratio_other_set'][i] for r in rows])) for i in (0, 1)],
            'iae_ratio_other_set_load_max': None if rows[0]['iae_ratio_other_set'] is None
            else max(r['iae_ratio_other_set'][1] for r in rows),
            'load_average': os.getloadavg()[0]}
        print(json.dumps(summary))
        if args.out_json:
            with open(args.out_json, 'w') as fh:
                json.dump({'rows': rows, 'summary': summary, 'structure': args.structure}, fh,
                          indent=1, default=float)
    return 0


if __name__ == '__main__':
    sys.exit(main())
