#!/usr/bin/env python3
"""The 7-day lockstep soak (60480 samples of 10 s through the three node processes):
``tests/test_soak.py`` with ``SKINTRACE_SOAK_SAMPLES=60480``, the same checks as the
1-day soak of ``make test`` (no drift, no lost sample, no leak). Prints a markdown
section and, last, one JSON line of the measurements.

    python bench/bench_soak.py [SAMPLES]
"""

import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
TOP = os.path.dirname(HERE)


def main(argv):
    samples = int(argv[1]) if len(argv) > 1 else 7 * 24 * 360
    with tempfile.TemporaryDirectory() as tmp:
        report = os.path.join(tmp, 'soak.json')
        env = dict(os.environ, SKINTRACE_SOAK_SAMPLES=str(samples), SKINTRACE_SOAK_REPORT=report)
        env.setdefault('SKINTRACE_REQUIRE_ROS', '1')
        res = subprocess.run([sys.executable, '-m', 'pytest', '-q', '-p', 'no:randomly',
                              'tests/test_soak.py::test_lockstep_soak_no_drift_no_leak'],
                             cwd=TOP, env=env, capture_output=True, text=True)
        measured = json.load(open(report)) if os.path.exists(report) else None
    days = samples / (24 * 360)
    print(f'## Soak: {days:g} days of sim time in lockstep (bench/bench_soak.py)\n')
    if measured is None:
        print(f'FAILED before measuring (pytest exit {res.returncode}):\n\n```\n'
              f'{res.stdout[-3000:]}\n```')
        print(json.dumps({'samples': samples, 'passed': False}))
        return 1
    print(f'{measured["received"]} of {samples} PlantState samples received, '
          f'{measured["bad_stamps"]} stamps off k h, exit codes {measured["exit_codes"]}; '
          f'{measured["wall_s"]:.0f} s wall ({measured["samples_per_s"]:.0f} samples/s).\n')
    print('| node | RSS at 10 % [KiB] | at 95 % [KiB] | growth [KiB] | fit: 7-day growth [KiB] '
          '| allowed [KiB] | result |')
    print('| --- | --- | --- | --- | --- | --- | --- |')
    for label, v in measured['leak'].items():
        kib = measured['rss_kib'][label]
        print(f'| {label} | {kib[0][1]} | {kib[-1][1]} | {v["growth_kib"]} | '
              f'{v["predicted_7d_kib"]:.0f} | {v["allowed_kib"]:.0f} | '
              f'{"pass" if v["ok"] else "FAIL"} |')
    print(f'\npytest: {"passed" if res.returncode == 0 else "FAILED"}. '
          '`make test` runs the same test for 1 day (tests/test_soak.py).')
    print(json.dumps({'samples': samples, 'passed': res.returncode == 0,
                      'wall_s': measured['wall_s'], 'samples_per_s': measured['samples_per_s'],
                      'leak': measured['leak']}))
    return 0 if res.returncode == 0 else 1


if __name__ == '__main__':
    import benchlib
    sys.exit(benchlib.run(main, sys.argv))
