#!/usr/bin/env python3
"""In-process sweep of the heater-gap bridge: compound faults on the paper plant.

No ROS: the supervised loop (:class:`~skintrace_control.supervised_loop.SupervisedLoop`)
with the robust LADRC, the paper plant (D(z) at the input) in-process, the converter
reporting what it applied. From sample 300 on, seeded at random:

- heater gaps: each interval has a 4 % chance of 0 Hz whatever the loop asked (the
  commander's watchdog before a late answer), and the converter's report of it, with its
  watchdog flag, asks for a restart 1-3 samples later (reports late under load);
- controller kills: each sample has a 2 % chance that the controller dies for 2-6
  samples (the converter's watchdog holds 0 Hz) and a new one starts from the
  converter's history (``note_applied`` + ``initialise``, as a restarted node does).

Far denser than the fault campaign (bench_faults.py runs one fault at a time from a
settled loop), and the plant's flow differs from the one the controller was designed for
(0.3 and 0.8 m/s against 0.5). Reports the peak true temperature from sample 300 on, per
seed, and how many seeds exceed setpoint + 2 K (the campaign's target).

    python bench/bench_bridge_sweep.py [SEEDS]     # default 40 seeds per flow
"""

import json
import sys

import numpy as np

from skintrace_control.compound_faults import SETPOINT_C, compound_fault_peak_c as scenario

FLOWS_M_S = (0.5, 0.3, 0.8)


def main(argv):
    seeds = int(argv[0]) if argv else 40
    out = {}
    for v in FLOWS_M_S:
        peaks = [scenario(s, flow_velocity_m_s=v) for s in range(seeds)]
        out[str(v)] = {'seeds': seeds, 'max_peak_c': max(peaks),
                       'median_peak_c': float(np.median(peaks)),
                       'above_setpoint_plus_2k': sum(p > SETPOINT_C + 2.0 for p in peaks),
                       'worst_seed': int(np.argmax(peaks))}
        r = out[str(v)]
        print(f"flow {v} m/s: {seeds} seeds, peak max {r['max_peak_c']:.3f} C (seed "
              f"{r['worst_seed']}), median {r['median_peak_c']:.3f} C, above "
              f"{SETPOINT_C + 2.0:g} C: {r['above_setpoint_plus_2k']}", flush=True)
    print(f'\n## Compound faults in-process (bench/bench_bridge_sweep.py)\n\n'
          'No ROS: the supervised loop with the robust LADRC on the paper plant (D(z) at the '
          'input), the converter reporting what it applied. From sample 300 of 700, seeded at '
          'random: each interval at 0 Hz with 4 % chance (a late answer), its watchdog report '
          'asking for a restart 1-3 samples later; each sample a 2 % chance that the controller '
          'dies for 2-6 samples and a new one starts from the converter\'s history. Far denser '
          'than the fault campaign (one fault at a time from a settled loop), at three flows '
          'against the design\'s 0.5 m/s. Peak true temperature from sample 300 on; target: '
          f'no seed above setpoint + 2 K ({SETPOINT_C + 2.0:g} C). Deterministic (CPU only).\n')
    print('| flow [m/s] | seeds | peak max [C] (seed) | peak median [C] | seeds above target |')
    print('| --- | --- | --- | --- | --- |')
    for v, r in out.items():
        print(f"| {v} | {r['seeds']} | {r['max_peak_c']:.3f} ({r['worst_seed']}) | "
              f"{r['median_peak_c']:.3f} | {r['above_setpoint_plus_2k']} |")
    print(json.dumps(out))
    return 0 if all(r['above_setpoint_plus_2k'] == 0 for r in out.values()) else 1


if __name__ == '__main__':
    import benchlib
    sys.exit(benchlib.run(main, sys.argv[1:]))
