"""``skintrace demo``: the paper scenario end to end through ROS 2.

Runs paper.launch.yaml (paper plant, D(z) = 1 + 0.5 z^-1 at the input, LADRC
robust, 80 C, 2000 s of sim time) lockstep as separate node processes, records
a rosbag2 MCAP bag under ``runs/``, prints a summary table, checks the run
against the in-process closed loop of the same configuration, draws the plot
from the bag, and says where everything is.
"""

import argparse
import json
import os
import time

import numpy as np

from .output import print_table


def add_arguments(parser):
    parser.add_argument('--out', default=None, help='run directory (default runs/demo-<time>)')
    parser.add_argument('--duration-s', type=float, default=2000.0, help='sim time [s]')
    parser.add_argument('--json', action='store_true', help='summary as the last JSON line')


def run(args):
    from . import up
    out = os.path.abspath(args.out or os.path.join('runs', time.strftime('demo-%Y%m%d-%H%M%S')))
    if os.path.exists(out) and os.listdir(out):
        raise ValueError(f'{out} exists and is not empty')
    os.makedirs(out, exist_ok=True)
    bag = os.path.join(out, 'bag')
    csv_path = os.path.join(out, 'samples.csv')
    print(f'skintrace demo: paper scenario through ROS 2 (lockstep, {args.duration_s:g} s of sim '
          f'time), recording to {bag}', flush=True)
    parser = argparse.ArgumentParser()
    up.add_arguments(parser)   # every `up` option at its default, then the demo's choices
    up_args = parser.parse_args([
        '--launch', 'paper.launch.yaml', '--duration-s', repr(args.duration_s), '--record', bag,
        '--mode', 'lockstep', '--log-dir', os.path.join(out, 'logs'), '--timeout-s', '600',
        '--ready-timeout-s', '90', '--json', '--csv', csv_path])
    t0 = time.monotonic()
    summary, circuits, interrupted = up.execute(up_args)
    wall = time.monotonic() - t0
    if interrupted:
        return 130
    config = (circuits and summary.get('config')) or None
    check = (_compare_with_simulate(csv_path, args.duration_s, config)
             if os.path.exists(csv_path) and config else None)
    summary['max_abs_diff_vs_simulate_c'] = check
    summary['wall_s'] = wall
    bag_info = None
    if summary['ok'] and os.path.isdir(bag):
        from ..bag.reader import read_info
        info = read_info(bag)
        bag_info = {t: i.count for t, i in info.topics.items()}
    summary['bag_topics'] = bag_info
    with open(os.path.join(out, 'summary.json'), 'w', encoding='utf-8') as fh:
        json.dump(summary, fh, indent=1, default=str)
    print()
    print_table([
        ('settling time (2 % band)', summary['settling_time_s'], 's'),
        ('overshoot', summary['overshoot_pct'], '%'),
        ('IAE', summary['iae'], 'K s'),
        ('final temperature', summary['final_temperature_c'], 'degC'),
        ('final frequency', summary['final_frequency_hz'], 'Hz'),
        ('energy', summary['energy_kwh'], 'kWh'),
        ('samples', summary['steps'], ''),
        ('lockstep steps per wall second (loop)', summary['loop_steps_per_s'], '1/s'),
        ('max |ROS - in-process| temperature', check, 'degC'),
        ('wall time', wall, 's'),
    ])
    print()
    if bag_info:
        print('bag topics: ' + ', '.join(f'{t} ({n})' for t, n in sorted(bag_info.items())))
    print(f'run directory: {out}')
    print(f'  bag:      {bag}   (./skintrace bag info {bag})')
    print(f'  plot:     {summary.get("plot")}')
    print(f'  samples:  {csv_path}')
    print(f'  summary:  {os.path.join(out, "summary.json")}')
    print(f'  logs:     {summary["logs"]}')
    if summary['error']:
        print(f"skintrace demo: {summary['error']}")
    if args.json:
        from .output import print_json
        print_json(summary)
    ok = summary['ok'] and check is not None and check <= 1e-9
    return 0 if ok else 1


def _compare_with_simulate(csv_path, duration_s, config_path):
    """Largest |T_ROS - T_in-process| over all samples [K]: the in-process loop is the
    one the run's parameter file describes (:mod:`skintrace_bringup.scenario`)."""
    import csv
    from ..scenario import load_scenario
    ref = load_scenario(config_path).simulate(duration_s)
    rows = list(csv.DictReader(open(csv_path, encoding='utf-8')))
    if len(rows) != len(ref):
        return float('inf')
    meas = np.array([float(r['measured_c']) for r in rows])
    return float(np.max(np.abs(meas - ref.measured_c)))
