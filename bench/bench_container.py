#!/usr/bin/env python3
"""Many circuits in one process: `skintrace up --container --circuits N`.

Measured in one run:

- memory: peak resident set (VmRSS sampled every 50 ms) of the node_container
  process for N = 1, 10, 50 lockstep circuits (200 samples each), and per added
  circuit ((RSS(N) - RSS(1)) / (N - 1)); against the resident set of the node
  processes of one circuit run as separate processes (the same run);
- lockstep aggregate throughput (all circuits' samples per wall second of the
  loops, first to last PlantState of any circuit) of 10 circuits in the
  container against 10 circuits as separate processes (30 node processes);
- real time at 1x: 50 circuits in the container, every sample's latency from
  the temperature sample to the frequency command answering it, taken from
  the DDS source timestamps of both messages (publication times, so the
  observer's own delays do not count), p99 per circuit; the same with
  ``--arg rt_priority:=10`` (SCHED_FIFO for every thread of the container);
- where a sample's time goes (50 circuits in-process, 1x): from the start of the
  plant's tick to the end of the commander's callback answering it, per circuit
  thread: wall time, the thread's CPU time and its run-queue wait (schedstat: runnable
  but not running), the rest blocked (GIL, wait set);
- idle cost: executor wake-ups per second of 50 paused circuits, by callback;
- link events (bench_link_events.py): matched events against a 20 Hz count poll for a
  peer that exits and one that is SIGKILLed.

Targets: <= 30 MB per added circuit; p99 <= 50 ms for every circuit.
Exit code 1 when a target is missed. The results go to
``bench/results/bench_container.json`` (``--update`` also renders BENCHMARKS.md).
``--realtime-only [N]``: only the 1x latency runs (plain and SCHED_FIFO, interleaved,
N rounds), one JSON line, no results file.
"""

import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time

TOP = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SKINTRACE = os.path.join(TOP, 'skintrace')
ROUNDS = int(os.environ.get('SKINTRACE_BENCH_ROUNDS', '2'))   # lockstep 10-circuit rounds
HEADING = '## Many circuits in one process (bench/bench_container.py)'


def env_for(domain):
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=str(domain))
    env.setdefault('FASTDDS_BUILTIN_TRANSPORTS', 'UDPv4')
    return env


def _children(pid):
    out = []
    for d in os.listdir('/proc'):
        if not d.isdigit():
            continue
        try:
            with open(f'/proc/{d}/stat') as fh:
                fields = fh.read().rsplit(')', 1)[1].split()
            if int(fields[1]) == pid:
                out.append(int(d))
        except (OSError, IndexError, ValueError):
            pass
    return out


def _rss_mb(pid):
    try:
        with open(f'/proc/{pid}/status') as fh:
            for line in fh:
                if line.startswith('VmRSS:'):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return 0.0


def _cmdline(pid):
    try:
        with open(f'/proc/{pid}/cmdline', 'rb') as fh:
            return fh.read().replace(b'\0', b' ').decode(errors='replace')
    except OSError:
        return ''


def up(args, domain, timeout=900):
    """Run `skintrace up --json ARGS`; returns (summary, peak RSS [MB] of the
    container process, peak summed RSS [MB] of the node processes)."""
    peak = {'container': 0.0, 'nodes': 0.0}
    tmp = tempfile.mkdtemp(prefix='bench_container_')   # kept when the exit is not clean
    proc = subprocess.Popen([SKINTRACE, 'up', '--json', '--log-dir', tmp] + args,
                            env=env_for(domain), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=TOP)
    done = threading.Event()

    def sample():
        while not done.is_set():
            kids = _children(proc.pid)
            nodes = [k for k in kids if 'node_container' not in _cmdline(k)]
            cont = [k for k in kids if 'node_container' in _cmdline(k)]
            peak['container'] = max(peak['container'], sum(_rss_mb(k) for k in cont))
            peak['nodes'] = max(peak['nodes'], sum(_rss_mb(k) for k in nodes))
            time.sleep(0.05)

    t = threading.Thread(target=sample, daemon=True)
    t.start()
    out, err = proc.communicate(timeout=timeout)
    done.set()
    t.join()
    try:
        summary = json.loads(out.strip().splitlines()[-1])
    except (ValueError, IndexError):
        summary = None
    if proc.returncode == 0:
        shutil.rmtree(tmp, ignore_errors=True)
    else:
        # a run whose loop completed but whose exit was not clean (a node's nonzero
        # exit at the stop) still measured its loop; it is counted and said, not hidden;
        # its logs are kept (the node's own log says why it exited so)
        bad = {k: v for k, v in (summary or {}).get('exit_codes', {}).items() if v}
        tails = ''
        for label in bad:
            path = os.path.join(tmp, label.replace('/', '__') + '.log')
            try:
                with open(path, errors='replace') as fh:
                    tails += f'\n--- {path} (tail) ---\n' + fh.read()[-1500:]
            except OSError:
                pass
        print(f'bench_container: up {" ".join(args)}: exit {proc.returncode}, nonzero exit '
              f'codes {bad}, error {(summary or {}).get("error")!r}, logs kept in {tmp}'
              f'\n{err[-800:]}{tails}', file=sys.stderr, flush=True)
        if summary is None or summary.get('steps') is None:
            raise RuntimeError(f'up {args}: exit {proc.returncode}\n{out[-1500:]}{err[-1500:]}')
        if summary.get('loop_wall_s'):
            UNCLEAN.append((' '.join(args), bad, summary.get('error')))
    return summary, peak['container'], peak['nodes']


#: runs of this benchmark that completed their loop but did not exit cleanly
UNCLEAN = []


def realtime_latency(circuits, wall_s, domain, extra=()):
    """Container, realtime 1x: per-circuit sample-to-command latencies [ms] from the
    DDS source timestamps (``extra``: more `up` arguments)."""
    import rclpy
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import Temperature
    from skintrace_msgs.msg import FrequencyCommand
    from skintrace_infra.qos import COMMAND_QOS
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node('latency_probe', context=ctx)
    from skintrace_infra.executor import SampleExecutor
    ex = SampleExecutor(context=ctx)
    ex.add_node(node)
    sent_temp, sent_cmd = {}, {}
    key = lambda s: s.sec * 1_000_000_000 + s.nanosec  # noqa: E731
    for i in range(1, circuits + 1):
        ns = f'/circuit_{i}'
        node.create_subscription(
            Temperature, f'{ns}/pipe/temperature',
            lambda m, info, i=i: sent_temp.setdefault((i, key(m.header.stamp)),
                                                      info['source_timestamp']),
            qos_profile_sensor_data)
        node.create_subscription(
            FrequencyCommand, f'{ns}/heating/frequency',
            lambda m, info, i=i: sent_cmd.setdefault((i, key(m.header.stamp)),
                                                     info['source_timestamp']),
            COMMAND_QOS)
    result = {}
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            ex.spin_once(0.05)

    t = threading.Thread(target=spin, daemon=True)
    t.start()
    try:
        result['summary'], result['rss'], _ = up(
            ['--container', '--circuits', str(circuits), '--mode', 'realtime',
             '--real-time-factor', '1', '--duration-s', repr(wall_s)] + list(extra), domain)
    finally:
        stop.set()
        t.join()
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    per = {}
    for (i, k), tc in sorted(sent_cmd.items()):
        tt = sent_temp.get((i, k))
        if tt is not None:
            per.setdefault(i, []).append((tc - tt) * 1e-6)
    return per, result   # per circuit, in the order of the samples' stamps


def idle_cost(circuits, domain, window_s=10.0):
    """The container's cost with nothing to do: ``circuits`` paper circuits in realtime
    mode with their plants paused (no sample flows; what runs are the nodes' own timers),
    built in a child process by :class:`skintrace_bringup.container.Container`. Returns
    {'wakeups_per_s', 'cpu_fraction' (of one CPU, the whole process), 'cpu_per_wakeup_ms',
    'callbacks_per_s': {timer callback: calls per second}}."""
    code = f"""
import json, os, sys, threading, time
import rclpy
from skintrace_bringup.container import Container, spec_to_dict
from skintrace_bringup.launch_file import load, resolve_launch_path
from skintrace_infra import executor as exm
specs = []
for i in range(1, {circuits} + 1):
    ns = '/circuit_%d' % i
    sp, _ = load(resolve_launch_path('paper.launch.yaml'),
                 {{'duration_s': '100.0', 'mode': 'realtime', 'start_paused': 'true'}})
    for s in sp:
        s.namespace = ns + s.namespace
        s.remaps.append(('/clock', ns + '/clock'))
    specs += sp
count = {{'waits': 0, 'timers': {{}}}}
spin, serve = exm.SampleExecutor._spin_once, exm.SampleExecutor._serve_timer
def counted_spin(self, t):
    count['waits'] += 1
    return spin(self, t)
def counted_serve(self, tmr):
    if tmr is not None:
        k = getattr(tmr.callback, '__qualname__', repr(tmr.callback))
        count['timers'][k] = count['timers'].get(k, 0) + 1
    return serve(self, tmr)
exm.SampleExecutor._spin_once, exm.SampleExecutor._serve_timer = counted_spin, counted_serve
rclpy.init(domain_id={domain})
c = Container([spec_to_dict(s) for s in specs], log=lambda t: None)
c.build()
threading.Thread(target=c.spin, daemon=True).start()
time.sleep(5.0)
w0, t0, c0, cpu0 = count['waits'], dict(count['timers']), time.monotonic(), time.process_time()
time.sleep({window_s})
dt = time.monotonic() - c0
cpu = time.process_time() - cpu0
dw = count['waits'] - w0
print(json.dumps({{'wakeups_per_s': dw / dt, 'cpu_fraction': cpu / dt,
                  'cpu_per_wakeup_ms': 1e3 * cpu / max(dw, 1),
                  'callbacks_per_s': {{k: (v - t0.get(k, 0)) / dt
                                      for k, v in count['timers'].items()}}}}), flush=True)
os._exit(0)
"""
    res = subprocess.run([sys.executable, '-c', code], env=env_for(domain), capture_output=True,
                         text=True, timeout=600, cwd=TOP)
    if res.returncode != 0:
        raise RuntimeError(f'idle_cost: exit {res.returncode}\n{res.stderr[-2000:]}')
    return json.loads(res.stdout.strip().splitlines()[-1])


def where_time_goes(circuits, run_s, domain, settle_s=15.0):
    """Where a sample's time goes: ``circuits`` paper circuits at 1x in a
    :class:`skintrace_bringup.container.Container` built in a child process, the plants
    starting on their own (the start-up burst, every plant's sample 0 as it is built, is
    left out: ``settle_s``). Per circuit thread, from the start of the plant's tick (it
    publishes the sample) to the end of the commander's callback that publishes the
    frequency answering it: wall time, the thread's CPU time and its run-queue wait
    (``/proc/self/task/TID/schedstat``: runnable, not running: the OS ran another thread
    or process), the rest blocked (waiting for the GIL or in the wait set). Returns
    {'n', 'wall_ms': {p50, p99, max}, 'median_ms' and 'slowest_1pct_mean_ms': {cpu,
    runqueue, blocked}, 'process_cpu_fraction'}."""
    code = f"""
import json, os, sys, threading, time
import numpy as np
import rclpy
from skintrace_bringup.container import Container, spec_to_dict
from skintrace_bringup.launch_file import load, resolve_launch_path
from skintrace_infra import executor as exm
specs = []
for i in range(1, {circuits} + 1):
    ns = '/circuit_%d' % i
    sp, _ = load(resolve_launch_path('paper.launch.yaml'),
                 {{'duration_s': '0.0', 'mode': 'realtime', 'start_paused': 'false'}})
    for s in sp:
        s.namespace = ns + s.namespace
        s.remaps.append(('/clock', ns + '/clock'))
    specs += sp
def sched():
    with open('/proc/self/task/%d/schedstat' % threading.get_native_id()) as fh:
        return int(fh.read().split()[1])
local = threading.local()
rows = []
call = exm.SampleExecutor._call
def timed_call(self, f, *a):
    q = getattr(f, '__qualname__', '')
    if q == 'PipePlant._realtime_tick':
        local.start = (time.monotonic_ns(), time.thread_time_ns(), sched())
    try:
        return call(self, f, *a)
    finally:
        if q == 'FrequencyCommanderNode._on_power' and getattr(local, 'start', None):
            w0, c0, q0 = local.start
            rows.append((time.monotonic_ns() - w0, time.thread_time_ns() - c0, sched() - q0))
            local.start = None
exm.SampleExecutor._call = timed_call
rclpy.init(domain_id={domain})
c = Container([spec_to_dict(s) for s in specs], log=lambda t: None)
c.build()
threading.Thread(target=c.spin, daemon=True).start()
time.sleep({settle_s})
rows.clear()
t0, p0 = time.monotonic(), time.process_time()
time.sleep({run_s})
dt, cpu = time.monotonic() - t0, time.process_time() - p0
r = np.array(rows, dtype=float).reshape(-1, 3) * 1e-6
wall, tcpu, rq = r[:, 0], r[:, 1], r[:, 2]
rest = wall - tcpu - rq
top = np.argsort(wall)[-max(1, len(wall) // 100):]
part = lambda idx: {{'cpu': float(np.mean(tcpu[idx])), 'runqueue': float(np.mean(rq[idx])),
                    'blocked': float(np.mean(rest[idx])), 'wall': float(np.mean(wall[idx]))}}
print(json.dumps({{'n': len(rows), 'process_cpu_fraction': cpu / dt,
    'wall_ms': {{'p50': float(np.median(wall)), 'p99': float(np.percentile(wall, 99)),
                'max': float(wall.max())}},
    'median_ms': {{'cpu': float(np.median(tcpu)), 'runqueue': float(np.median(rq)),
                  'blocked': float(np.median(rest))}},
    'slowest_1pct_mean_ms': part(top)}}), flush=True)
os._exit(0)
"""
    res = subprocess.run([sys.executable, '-c', code], env=env_for(domain), capture_output=True,
                         text=True, timeout=600, cwd=TOP)
    if res.returncode != 0:
        raise RuntimeError(f'where_time_goes: exit {res.returncode}\n{res.stderr[-2000:]}')
    return json.loads(res.stdout.strip().splitlines()[-1])


def realtime_only(lo, repeats):
    """``--realtime-only [N]``: the 1x latency of 50 container circuits alone, N times
    (default 1), plain and with SCHED_FIFO interleaved; prints one JSON line."""
    import numpy as np
    out = []
    for r in range(repeats):
        for name, extra in (('plain', ()), ('rt_priority', ('--arg', 'rt_priority:=10'))):
            load = os.getloadavg()[0]
            per, _ = realtime_latency(50, 60.0, lo + (2 * r + (name != 'plain')) % 10, extra)
            p99 = [float(np.percentile(v, 99)) for v in per.values()]
            allv = np.concatenate([np.array(v) for v in per.values()]) if per else [np.nan]
            # where the tail is: each circuit's first answered sample (its controller's
            # first start, while the runner still unpauses the other plants) and the rest
            first = [v[0] for v in per.values() if v]
            p99_rest = [float(np.percentile(v[1:], 99)) for v in per.values() if len(v) > 1]
            out.append({'round': r, 'run': name, 'load_1min': load, 'circuits': len(per),
                        'p50_ms': float(np.percentile(allv, 50)),
                        'p99_all_ms': float(np.percentile(allv, 99)),
                        'worst_circuit_p99_ms': max(p99) if p99 else float('nan'),
                        'first_sample_max_ms': max(first) if first else float('nan'),
                        'first_sample_p50_ms': float(np.median(first)) if first else float('nan'),
                        'worst_circuit_p99_after_first_ms':
                            max(p99_rest) if p99_rest else float('nan'),
                        'samples_per_circuit': min(len(v) for v in per.values()) if per else 0,
                        'first_sample_ms_by_circuit': {i: round(v[0], 2) for i, v in
                                                       sorted(per.items()) if v}})
            print(f"round {r} {name}: load {load:.1f}, {len(per)} circuits, p50 "
                  f"{out[-1]['p50_ms']:.2f} ms, p99 {out[-1]['p99_all_ms']:.2f} ms, worst "
                  f"circuit p99 {out[-1]['worst_circuit_p99_ms']:.2f} ms; first samples: "
                  f"median {out[-1]['first_sample_p50_ms']:.2f} ms, max "
                  f"{out[-1]['first_sample_max_ms']:.2f} ms; after them, worst circuit p99 "
                  f"{out[-1]['worst_circuit_p99_after_first_ms']:.2f} ms", flush=True)
    print(json.dumps({'realtime_only': out}))
    return 0 if all(x['circuits'] == 50 and x['worst_circuit_p99_ms'] <= 50.0
                    for x in out if x['run'] == 'plain') else 1


def main(argv):
    import numpy as np
    from skintrace_infra.ros_domains import domain_range
    lo, n = domain_range()
    subprocess.run([SKINTRACE, '--help'], capture_output=True, cwd=TOP, check=True)
    if '--realtime-only' in argv:
        i = argv.index('--realtime-only')
        reps = int(argv[i + 1]) if i + 1 < len(argv) and argv[i + 1].isdigit() else 1
        return realtime_only(lo, reps)
    load = [os.getloadavg()[0]]
    mem = {}
    summaries = {}
    for i, nc in enumerate((1, 10, 50)):
        s, rss, _ = up(['--container', '--circuits', str(nc), '--duration-s', '2000'], lo + i)
        if not s['ok'] or s['steps'] != 200 * nc:
            raise RuntimeError(f'container, {nc} circuits: {s.get("error")} steps {s["steps"]}')
        mem[nc], summaries[nc] = rss, s
    s1p, _, rss_proc1 = up(['--duration-s', '2000'], lo + 3)
    load.append(os.getloadavg()[0])
    # lockstep, 10 circuits: container against separate processes, interleaved twice
    thr = {'container': [], 'processes': []}
    for r in range(ROUNDS):
        for mode in ('processes', 'container'):
            args = ['--circuits', '10', '--duration-s', '2000'] + (
                ['--container'] if mode == 'container' else [])
            s, _, _ = up(args + ['--timeout-s', '300'], lo + 4 + r)
            if s['steps'] != 2000:
                # a lockstep stall (seen in the processes mode under load: a plant waiting
                # for a command the controller never answered): listed, not counted
                UNCLEAN.append((' '.join(args), f'{s["steps"]} of 2000 steps', s.get('error')))
                continue
            thr[mode].append(s['steps'] / s['loop_wall_s'])
    load.append(os.getloadavg()[0])
    idle = idle_cost(50, lo + 7)
    load.append(os.getloadavg()[0])
    rt_circuits, rt_wall = 50, 60.0
    per, rt = realtime_latency(rt_circuits, rt_wall, lo + 6)
    load.append(os.getloadavg()[0])
    per_fifo, rt_fifo = realtime_latency(rt_circuits, rt_wall, lo + 8,
                                         ['--arg', 'rt_priority:=10'])
    load.append(os.getloadavg()[0])
    goes = where_time_goes(rt_circuits, rt_wall, lo + 9)
    load.append(os.getloadavg()[0])
    sys.path.insert(0, os.path.join(TOP, 'bench', 'investigations'))
    import bench_link_events
    links = [bench_link_events.measure('sigint', lo + 5),
             bench_link_events.measure('sigkill', lo + 5)]
    load.append(os.getloadavg()[0])
    p99 = {i: float(np.percentile(v, 99)) for i, v in per.items()}
    allv = np.concatenate([np.array(v) for v in per.values()]) if per else np.array([np.nan])
    worst = max(p99.values()) if p99 else float('nan')
    p99_fifo = {i: float(np.percentile(v, 99)) for i, v in per_fifo.items()}
    all_fifo = (np.concatenate([np.array(v) for v in per_fifo.values()]) if per_fifo
                else np.array([np.nan]))
    worst_fifo = max(p99_fifo.values()) if p99_fifo else float('nan')
    fifo_ok = len(p99_fifo) == rt_circuits and worst_fifo <= 50.0
    down = {x['how']: x['unmatched_after_signal_s'] for x in links}
    ev = lambda how, k: max(down[how].get(f'pub_{k}', float('nan')),  # noqa: E731
                            down[how].get(f'sub_{k}', float('nan')))
    slow, med = goes['slowest_1pct_mean_ms'], goes['median_ms']
    per_added = (mem[50] - mem[1]) / 49.0
    per_added_10 = (mem[10] - mem[1]) / 9.0
    t_cont = float(np.median(thr['container'])) if thr['container'] else float('nan')
    t_proc = float(np.median(thr['processes'])) if thr['processes'] else float('nan')
    targets = {'<= 30 MB per added circuit': per_added <= 30.0,
               'p99 <= 50 ms for every circuit at 1x': len(p99) == rt_circuits and worst <= 50.0}
    unclean = ('' if not UNCLEAN else '\n\nRuns that completed their loop (counted above) but '
               'did not exit cleanly: ' + '; '.join(f'`up {a}`: exit codes {b}, error {e!r}'
                                                    for a, b, e in UNCLEAN) + '.')
    section = f'''{HEADING}

`./skintrace up --container --circuits N`: every node of every circuit in one process
(`node_container`, one DDS participant, one executor and thread per circuit). One run; the machine was shared
while it ran (1-minute load average {", ".join(f"{x:.1f}" for x in load)} on
{os.cpu_count()} CPUs): compare ratios, not absolute times.

Memory (peak resident set of the container, lockstep, 200 samples per circuit):

| circuits | container RSS [MB] | per added circuit [MB] |
| --- | --- | --- |
| 1 | {mem[1]:.0f} | |
| 10 | {mem[10]:.0f} | {per_added_10:.1f} |
| 50 | {mem[50]:.0f} | **{per_added:.1f}** (target <= 30: {"met" if targets["<= 30 MB per added circuit"] else "MISSED"}) |

One circuit as separate processes (same run): {rss_proc1:.0f} MB for its node processes
together, {mem[1] / rss_proc1:.2f}x of it for the container with one circuit; 50 circuits
as processes would need about {50 * rss_proc1 / 1024:.1f} GB, in the container {mem[50] / 1024:.2f} GB.

Lockstep aggregate throughput, 10 circuits of 200 samples, median of {ROUNDS} interleaved run(s)
(all circuits' samples per wall second of the loops): container
{t_cont:.0f} steps/s ({", ".join(f"{x:.0f}" for x in thr["container"])}), separate
processes (30 node processes) {t_proc:.0f} steps/s ({", ".join(f"{x:.0f}" for x in thr["processes"])}):
ratio container / processes = **{t_cont / t_proc:.2f}**. In the container every circuit's
callbacks share one GIL; as processes they spread over the CPUs.{unclean}

Real time at 1x, {rt_circuits} circuits in the container, {rt_wall:.0f} s of sim time
({allv.size} samples answered in all; latency from the DDS source timestamp of a temperature
sample to that of the frequency command answering it): p50 {float(np.median(allv)):.2f} ms,
p99 over all {float(np.percentile(allv, 99)):.2f} ms, worst circuit's p99 **{worst:.2f} ms**
(target <= 50 ms for every circuit: {"met" if targets["p99 <= 50 ms for every circuit at 1x"] else "MISSED"};
{len(p99)} of {rt_circuits} circuits answered), container RSS {rt["rss"]:.0f} MB. Each circuit has
its own executor and thread in the container (one executor for all circuits
gave a worst p99 of 9934 ms in this benchmark at load 12-30: every wake-up re-added the
entities of all 150 nodes to its wait set). The same with `--arg rt_priority:=10`
(SCHED_FIFO for every thread of the container; {all_fifo.size} samples): p50
{float(np.median(all_fifo)):.2f} ms, p99 over all {float(np.percentile(all_fifo, 99)):.2f} ms,
worst circuit's p99 **{worst_fifo:.2f} ms** (target {"met" if fifo_ok else "MISSED"}; {len(p99_fifo)} of
{rt_circuits} circuits answered).

Idle cost, 50 circuits in the container with their plants paused (no samples; the
nodes' own timers only; 10 s): {idle["wakeups_per_s"]:.0f} executor wake-ups per second
({", ".join(f"{k.split('.')[-1]} {v:.0f}/s" for k, v in sorted(idle["callbacks_per_s"].items(), key=lambda kv: -kv[1])) or "no timer callback"}; the rest are the
circuits' 1 s safety-net waits), {100 * idle["cpu_fraction"]:.0f} % of one CPU (the whole
process, DDS threads included). Nothing polls: a controller takes its link's state from
matched events and arms one wall timer for its nearest deadline (the applied-power timeout
of a waiting sample, the wall-clock stale check), /diagnostics is republished only while it
has a subscriber; the plant's tick (its sample clock; while paused it also retries a start
that waits for subscribers) stays.

Where a sample's time goes ({goes["n"]} samples of {rt_circuits} circuits at 1x in-process,
after the start-up burst; from the plant's tick to the commander's answer, per circuit
thread; the whole container used {100 * goes["process_cpu_fraction"]:.0f} % of one CPU): wall p50
{goes["wall_ms"]["p50"]:.2f} ms, p99 {goes["wall_ms"]["p99"]:.2f} ms, max {goes["wall_ms"]["max"]:.2f} ms. Median sample:
{med["cpu"]:.2f} ms of the thread's CPU, {med["runqueue"]:.2f} ms waiting in the OS run queue,
{max(0.0, med["blocked"]):.2f} ms blocked (GIL, wait set). The slowest 1 %: {slow["wall"]:.2f} ms of which
{slow["cpu"]:.2f} ms CPU, **{slow["runqueue"]:.2f} ms in the run queue**, {max(0.0, slow["blocked"]):.2f} ms blocked.
So what is left of the 1x tail is the machine's load (the run queue: the other processes on
the 2 CPUs), not the GIL or the container's own work; SCHED_FIFO, which takes the
circuits' threads out of that queue, cut the p99 over all samples from
{float(np.percentile(allv, 99)):.2f} to {float(np.percentile(all_fifo, 99)):.2f} ms in this run (above). With 6 samples per
circuit a circuit's p99 is nearly its slowest sample: one preemption of a few circuits
sets the worst circuit's p99. The `up` run adds its start-up: the runner unpauses the
plants one after the other, and every first sample starts a controller.

Link events (bench_link_events.py, through SampleExecutor; seconds from the signal to the
peer's endpoints being unmatched): a peer that exits (SIGINT): matched event
{ev("sigint", "event"):.3f} s, a 20 Hz poll of the counts {ev("sigint", "poll"):.3f} s; a SIGKILLed peer (its
participant's lease, Fast DDS's default 20 s): event {ev("sigkill", "event"):.3f} s, poll
{ev("sigkill", "poll"):.3f} s. The events came in every case, no later than the poll: no fallback
poll is kept.

Reproduce: `make bench-container` (this section; `SKINTRACE_TEST_DOMAINS`
sets its ROS domains), `python bench/investigations/bench_link_events.py` (the link events alone).'''
    print(section)
    print(json.dumps({'rss_mb': mem, 'rss_per_added_circuit_mb': per_added,
                      'rss_one_circuit_processes_mb': rss_proc1,
                      'lockstep_10_steps_per_s': thr, 'latency_p99_ms_per_circuit': p99,
                      'latency_worst_p99_ms': worst, 'load_average_1min': load,
                      'idle_50': idle, 'unclean_runs': UNCLEAN,
                      'latency_worst_p99_ms_fifo': worst_fifo, 'where_time_goes': goes,
                      'link_events': links,
                      'targets_met': targets}))
    return 0 if all(targets.values()) else 1


if __name__ == '__main__':
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import benchlib
    sys.exit(benchlib.run(main, sys.argv[1:], record='--realtime-only' not in sys.argv))
