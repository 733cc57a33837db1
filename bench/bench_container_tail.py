#!/usr/bin/env python3
"""The container's latency tail at 1x, run after run: 50 circuits, every sample.

``./skintrace up --container --circuits 50 --mode realtime --real-time-factor 1
--duration-s 60`` ``RUNS`` times (default 4, ``--runs N``), each in a fresh domain;
every sample's latency from the temperature sample to the frequency command answering
it, from the DDS source timestamps of both messages
(:func:`bench_container.realtime_latency`: publication times, so the observer's own
delays do not count). Per run: the worst circuit's p99 (with 6 samples a circuit, its
slowest sample), the first samples apart (each circuit's controller starts on it), and
whether the staggered release ended before the first sample was due
(``release_overlap`` of ``up --json``).

Target (issue contract): the worst circuit's p99 <= 50 ms in every run. Exit code 1 when
it is missed. The results go to ``bench/results/bench_container_tail.json``.
"""

import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_container  # noqa: E402

RUNS = 4
CIRCUITS = 50
WALL_S = 60.0
TARGET_MS = 50.0
HEADING = '## The container\'s latency tail at 1x, run after run (bench/bench_container_tail.py)'


def one_run(domain):
    per, result = bench_container.realtime_latency(CIRCUITS, WALL_S, domain)
    summary = result.get('summary') or {}
    p99 = [float(np.percentile(v, 99)) for v in per.values() if v]
    first = [v[0] for v in per.values() if v]
    rest = [float(np.percentile(v[1:], 99)) for v in per.values() if len(v) > 1]
    allv = np.concatenate([np.array(v) for v in per.values()]) if per else np.array([np.nan])
    return {'circuits': len(per), 'samples': int(sum(len(v) for v in per.values())),
            'p50_ms': float(np.percentile(allv, 50)), 'p99_all_ms': float(np.percentile(allv, 99)),
            'worst_circuit_p99_ms': max(p99) if p99 else float('nan'),
            'first_sample_max_ms': max(first) if first else float('nan'),
            'worst_circuit_p99_after_first_ms': max(rest) if rest else float('nan'),
            'release_overlap': summary.get('release_overlap'), 'ok': summary.get('ok'),
            'load_1min': os.getloadavg()[0]}


def main(argv):
    if '-h' in argv or '--help' in argv:
        print(__doc__)
        return 0
    runs = int(argv[argv.index('--runs') + 1]) if '--runs' in argv else RUNS
    from skintrace_infra.ros_domains import domain_range
    lo, n = domain_range()
    out = []
    for r in range(runs):
        out.append(one_run(lo + r % n))
        x = out[-1]
        print(f"run {r + 1}: {x['circuits']} circuits, worst circuit p99 "
              f"{x['worst_circuit_p99_ms']:.2f} ms (first samples max "
              f"{x['first_sample_max_ms']:.2f} ms), load {x['load_1min']:.1f}", file=sys.stderr,
              flush=True)
    met = [x['circuits'] == CIRCUITS and x['worst_circuit_p99_ms'] <= TARGET_MS for x in out]
    rows = ''.join(
        f"| {i + 1} | {x['circuits']} | {x['samples']} | {x['p50_ms']:.2f} | "
        f"{x['p99_all_ms']:.2f} | **{x['worst_circuit_p99_ms']:.2f}** | "
        f"{x['first_sample_max_ms']:.2f} | {x['worst_circuit_p99_after_first_ms']:.2f} | "
        f"{x['release_overlap']} | {x['load_1min']:.1f} |\n" for i, x in enumerate(out))
    print(f'''{HEADING}

`./skintrace up --container --circuits {CIRCUITS} --mode realtime --real-time-factor 1
--duration-s {WALL_S:g}`, {runs} runs one after the other; latency from the DDS source timestamp
of a temperature sample to that of the frequency command answering it [ms]. The runner
releases the plants staggered (docs/running.md): the first samples come after the last
release, spread over one sample period. Target: the worst circuit's p99 <= {TARGET_MS:g} ms
in every run: {sum(met)} of {runs} ({"met" if all(met) else "MISSED"}).

| run | circuits | samples | p50 | p99 of all | worst circuit's p99 | first samples: max | worst circuit's p99 after its first | release overlap | load (1 min, at the end) |
| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |
{rows}''')
    print(json.dumps({'runs': out, 'target_met_in': sum(met), 'of': runs}))
    return 0 if all(met) else 1


if __name__ == '__main__':
    import benchlib
    sys.exit(benchlib.run(main, sys.argv[1:]))
