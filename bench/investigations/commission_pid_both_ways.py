"""The searched PID of the run and another searched PID, on the identified models of a
`bench_commission.py --out DIR` run (the fair-baseline check: the baselines reported both ways).

    bash -c 'source scripts/env.sh; python bench/investigations/commission_pid_both_ways.py DIR [PLANT ...]
             [--other=prefilter]'

The other PID: 1-DOF (default), or behind the setpoint prefilter (``--other=prefilter``:
the structure the baselines had before the model reference; the run's own searched PID is
then the one behind the model reference). The columns "1dof" name the other PID.

For each plant in DIR: the 1-DOF PID (kp, Ti, Td) searched with the commissioning
objective and the same budget as the 2-DOF PID and the LADRC of the run's report, and the
LADRC's setpoint/load IAE ratios against the best baseline with the 1-DOF PID in place of
the 2-DOF one and with both. Everything is scored on the identified model (the searched
scenario set). Prints a markdown table; a JSON line last.
"""

import json
import os
import sys


ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, 'bench'))


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    # --other=prefilter: the PID behind the setpoint prefilter (the structure before the
    # model reference) as the other searched PID, instead of the 1-DOF PID
    other = '1dof'
    for a in list(argv):
        if a.startswith('--other='):
            other = a.split('=', 1)[1]
            argv.remove(a)
    out, only = argv[0], set(argv[1:])
    from bench_commission import PLANTS, identified_problem
    from skintrace_control import commission_tuning as ct
    rows = []
    for name, *_, sp, _preset, _v in [(p[0], p[6], p[7], p[8]) for p in PLANTS]:
        d = os.path.join(out, name)
        if (only and name not in only) or not os.path.exists(os.path.join(d, 'report.json')):
            continue
        with open(os.path.join(d, 'report.json')) as fh:
            rep = json.load(fh)
        model, pmin, pmax, rise, _ = identified_problem(d, sp)
        b = rep['baselines']
        x0 = tuple(b['pid_searched']['search']['x'][:3])
        if other == 'prefilter':
            pid1, _ = ct._search(ct.pid_from_vector, ct.PREFILTER_PID_BOUNDS, model, rise,
                                 pmin, pmax, 1, None, seeds_x=[x0 + (0.0, 0.0)])
        else:
            pid1, _ = ct._search(ct.pid_from_vector, ct.PID_FEEDBACK_BOUNDS, model, rise,
                                 pmin, pmax, 1, None, seeds_x=[x0])
        j, det = ct.commissioning_objective(lambda: ct.controller_from_config(pid1), model,
                                            rise, pmin, pmax, details=True)
        one = {'objective': j, 'iae_setpoint': det['nominal']['iae'], 'iae_load': det['load_iae']}
        base1 = [b['pi_simc'], b['pi_smith_imc'], one]
        both = base1 + [b['pid_searched']]
        lad = b['ladrc']
        rows.append({'plant': name, 'j_pid_1dof': j, 'j_pid_2dof': b['pid_searched']['objective'],
                     'j_ladrc': lad['objective'],
                     'ratio_1dof': [lad['iae_setpoint'] / min(v['iae_setpoint'] for v in base1),
                                    lad['iae_load'] / min(v['iae_load'] for v in base1)],
                     'ratio_both': [lad['iae_setpoint'] / min(v['iae_setpoint'] for v in both),
                                    lad['iae_load'] / min(v['iae_load'] for v in both)]})
        r = rows[-1]
        print(f"| {name} | {r['j_pid_1dof']:.2f} | {r['j_pid_2dof']:.2f} | {r['j_ladrc']:.2f} | "
              f"{r['ratio_1dof'][0]:.3f} / {r['ratio_1dof'][1]:.3f} | "
              f"{r['ratio_both'][0]:.3f} / {r['ratio_both'][1]:.3f} |", flush=True)
    print(json.dumps(rows))
    return 0


if __name__ == '__main__':
    sys.exit(main())
