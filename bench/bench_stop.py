"""How long every node takes to stop after SIGINT, and where a slow stop waits.

Target: every node stops within 2 s of SIGINT, and a slow stop shows where it
waits. This benchmark starts the paper
circuit (recorder, plant, controller, commander: separate processes, as
``paper.launch.yaml`` describes them), lets the loop run for a while, sends
SIGINT to every node at once (what ``ros2 launch`` does at Ctrl-C), and measures
each process's exit time and code, ``--cycles`` times, optionally under a CPU
hog on every core (``--hog``).

A process still alive ``--probe-after-s`` after the SIGINT has its native
stacks taken with gdb (``thread apply all bt``: where the C/C++ side waits;
gdb stops the process while it reads, so a probed process's stop time includes
the probe, and gdb is told to pass signals on)
before the node's own stop deadline dumps its Python stacks into its log
(``skintrace_infra.node_main.STOP_DEADLINE_S``); both are kept in ``--out``.
A process that died of a signal (exit code < 0, e.g. -11) has its log kept
too: every node enables faulthandler, so a crash writes the Python stack of
every thread to the log.

Usage::

    python bench/bench_stop.py --cycles 30 --hog --mode realtime --rtf 20 --out /tmp/stops

The last line is JSON: per process the slowest stop [s], the exit codes seen,
and the number of probes taken.
"""

import argparse
import collections
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

TOP = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(TOP, 'bench'))

ORDER = ('bag_recorder', 'pipe_plant', 'ladrc_controller', 'frequency_commander')


def native_stacks(pid, timeout_s=20.0):
    """Every thread's native stack of process ``pid`` (gdb batch), or why not."""
    gdb = shutil.which('gdb')
    if gdb is None:
        return 'gdb not found: no native stacks'
    try:
        # gdb keeps a SIGINT for itself by default: a node being probed must still get
        # the SIGINT it was sent (handle ... pass, before the attach: -iex)
        res = subprocess.run([gdb, '-batch', '-nx', '-iex', 'handle SIGINT nostop noprint pass',
                              '-iex', 'handle SIGTERM nostop noprint pass',
                              '-p', str(pid), '-ex', 'set pagination off',
                              '-ex', 'thread apply all bt 40'], capture_output=True, text=True,
                             timeout=timeout_s)
        return res.stdout + res.stderr
    except subprocess.TimeoutExpired:
        return f'gdb did not finish within {timeout_s} s'


def one_cycle(k, args, env, out_dir):
    """Start the circuit, run ``args.run_s``, SIGINT every node; what each did."""
    from bench_faults import Circuit
    work = tempfile.mkdtemp(prefix=f'stop{k}_', dir=out_dir)
    circ = Circuit(args.mode, args.rtf, env, work, args.domain)
    circ.session.start()
    circ.session.wait_ready(120.0)
    circ.session.release()
    time.sleep(args.run_s)   # the loop runs: a wall-clock span is what is measured here
    procs = circ.procs
    t0 = time.monotonic()
    for exe in procs:    # every node at once, as ros2 launch does at Ctrl-C
        if procs[exe].poll() is None:
            procs[exe].send_signal(signal.SIGINT)
    probes, result = {}, {}

    def watch(exe, p):
        # each process on its own thread: its exit time is its own, not the sum of
        # the waits before it
        try:
            p.wait(args.probe_after_s)
        except subprocess.TimeoutExpired:
            probes[exe] = native_stacks(p.pid)
        try:
            p.wait(max(0.0, 15.0 - (time.monotonic() - t0)))
            result[exe] = (time.monotonic() - t0, p.returncode)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(5)
            result[exe] = (float('inf'), p.returncode)

    threads = [threading.Thread(target=watch, args=(e, procs[e])) for e in ORDER]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    circ.session.stop()      # the graph's other processes (the limiter), and its own node
    circ.session.close()
    result = {e: result[e] for e in ORDER}
    keep = bool(probes) or any(code != 0 for _, code in result.values())
    for exe, text in probes.items():
        with open(os.path.join(work, f'{exe}.gdb.txt'), 'w') as fh:
            fh.write(text)
    if not keep:
        shutil.rmtree(work, ignore_errors=True)
    return result, probes, (work if keep else None)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--cycles', type=int, default=10)
    ap.add_argument('--mode', choices=('lockstep', 'realtime'), default='realtime')
    ap.add_argument('--rtf', type=float, default=20.0, help='real-time factor (realtime mode)')
    ap.add_argument('--run-s', type=float, default=4.0, help='wall seconds the loop runs')
    ap.add_argument('--probe-after-s', type=float, default=0.9,
                    help='take native stacks of a process still alive this long after SIGINT')
    ap.add_argument('--hog', action='store_true', help='a busy-looping process per core')
    ap.add_argument('--hog-procs', type=int, default=None,
                    help='busy-looping processes of the hog (default: one per core)')
    ap.add_argument('--domain', type=int, default=int(os.environ.get('ROS_DOMAIN_ID', '0') or 0) or 89)
    ap.add_argument('--out', default=None, help='folder for the logs of slow or failed stops')
    args = ap.parse_args(argv)
    from bench_faults import Hog
    from skintrace_infra.ros_domains import ros_env
    env = ros_env(args.domain)
    out_dir = args.out or tempfile.mkdtemp(prefix='bench_stop_')
    os.makedirs(out_dir, exist_ok=True)
    worst = collections.defaultdict(float)
    codes = collections.defaultdict(collections.Counter)
    n_probes = collections.Counter()
    kept = []
    hog = Hog(args.hog_procs) if args.hog else None
    if hog:
        hog.__enter__()
    try:
        for k in range(args.cycles):
            result, probes, work = one_cycle(k, args, env, out_dir)
            for exe, (dt, code) in result.items():
                worst[exe] = max(worst[exe], dt)
                codes[exe][code] += 1
            for exe in probes:
                n_probes[exe] += 1
            if work:
                kept.append(work)
            line = ', '.join(f'{e} {dt:.2f} s ({c})' for e, (dt, c) in result.items())
            print(f'cycle {k}: {line}' + (f'  kept {work}' if work else ''), flush=True)
    finally:
        if hog:
            hog.__exit__(None, None, None)
    summary = {'cycles': args.cycles, 'mode': args.mode, 'rtf': args.rtf, 'hog': args.hog,
               'slowest_stop_s': {e: round(worst[e], 3) for e in ORDER},
               'exit_codes': {e: dict(codes[e]) for e in ORDER},
               'probes': dict(n_probes), 'kept': kept}
    ok = all(worst[e] <= 2.0 for e in ORDER) and all(set(codes[e]) <= {0} for e in ORDER)
    total = sum(sum(codes[e].values()) for e in ORDER)
    zeros = sum(codes[e][0] for e in ORDER)
    other = ', '.join(f'{n} x {c} ({e})' for e in ORDER for c, n in codes[e].items() if c != 0)
    print(f'''
## Stop after SIGINT (bench/bench_stop.py)

The paper circuit (recorder, plant, controller, commander as separate processes, {args.mode}
{f"at {args.rtf:g}x" if args.mode == "realtime" else ""}) is started, runs for {args.run_s:g} wall seconds, and every node gets
SIGINT at once; per node the time to exit and the exit code, {args.cycles} cycles
{"under a CPU hog" if args.hog else "without a hog"}. Target: every node stopped within 2 s, exit code 0.

| node | slowest stop [s] | exit codes |
| --- | --- | --- |''')
    for e in ORDER:
        print(f'| {e} | {worst[e]:.2f} | {dict(codes[e])} |')
    print(f'\n{zeros} of {total} exits 0{"; other exits: " + other if other else ""}; '
          f'target {"met" if ok else "MISSED"}.')
    print(json.dumps(summary))
    return 0 if ok else 1


if __name__ == '__main__':
    import benchlib
    raise SystemExit(benchlib.run(main))
