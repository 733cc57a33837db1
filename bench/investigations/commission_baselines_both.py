"""The commissioned LADRC's IAE ratios against both searched PIDs, without a new search:
the run's own (behind the model reference, DIR) and the one of an earlier run on the same
identified models (behind the setpoint prefilter, OLD_DIR: the baseline before the model
reference): the baselines reported both ways.

    bash -c 'source scripts/env.sh; python bench/investigations/commission_baselines_both.py DIR OLD_DIR'

A plant counts only when both runs identified the very same model (a1, b1, d, k0 and the
power curve equal: the experiment is deterministic in lockstep) and the objective is the
same (its scenarios and weights did not change between the runs), so the IAE values of the
two reports are scores of the same scenarios. Prints a markdown table and a JSON line.
"""

import json
import os
import sys

import numpy as np
import yaml


def _model(d):
    with open(os.path.join(d, 'model.yaml')) as fh:
        return yaml.safe_load(fh)['model']


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    new, old = argv[0], argv[1]
    rows = []
    print('| plant | IAE step: LADRC, PID (reference), PID (prefilter), SIMC, Smith | ratio vs '
          'run\'s set | vs set with both PIDs | IAE load: same | ratio vs run\'s set | vs both |')
    print('| --- | --- | --- | --- | --- | --- | --- |')
    for name in sorted(os.listdir(new)):
        pn, po = os.path.join(new, name), os.path.join(old, name)
        if not (os.path.exists(os.path.join(pn, 'report.json'))
                and os.path.exists(os.path.join(po, 'report.json'))):
            continue
        mn, mo = _model(pn), _model(po)
        keys = ('a1', 'b1', 'd', 'k0_w_per_hz2', 'power_curve')
        if any(mn.get(k) != mo.get(k) for k in keys):
            print(f'| {name} | identified models differ: not compared |')
            continue
        with open(os.path.join(pn, 'report.json')) as fh:
            bn = json.load(fh)['baselines']
        with open(os.path.join(po, 'report.json')) as fh:
            bo = json.load(fh)['baselines']
        lad = bn['ladrc']
        run_set = [bn[k] for k in ('pid_searched', 'pi_simc', 'pi_smith_imc')]
        both = run_set + [bo['pid_searched']]
        r = {'plant': name,
             'ratio_run': [lad['iae_setpoint'] / min(v['iae_setpoint'] for v in run_set),
                           lad['iae_load'] / min(v['iae_load'] for v in run_set)],
             'ratio_both': [lad['iae_setpoint'] / min(v['iae_setpoint'] for v in both),
                            lad['iae_load'] / min(v['iae_load'] for v in both)]}
        rows.append(r)
        sp = [lad, bn['pid_searched'], bo['pid_searched'], bn['pi_simc'], bn['pi_smith_imc']]
        step = ', '.join('%.0f' % v['iae_setpoint'] for v in sp)
        load = ', '.join('%.0f' % v['iae_load'] for v in sp)
        print(f"| {name} | {step} | {r['ratio_run'][0]:.3f} | {r['ratio_both'][0]:.3f} | "
              f"{load} | {r['ratio_run'][1]:.3f} | {r['ratio_both'][1]:.3f} |")
    if rows:
        summ = {k: [float(np.median([r[k][i] for r in rows])) for i in (0, 1)]
                for k in ('ratio_run', 'ratio_both')}
        summ['load_max'] = {k: max(r[k][1] for r in rows) for k in ('ratio_run', 'ratio_both')}
        print(json.dumps({'plants': len(rows), 'median': summ}))
    return 0


if __name__ == '__main__':
    sys.exit(main())
