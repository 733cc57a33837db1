#!/usr/bin/env python3
"""Lockstep throughput over DDS, --circuits scaling, and real-time latency.

- lockstep: `skintrace up` of the paper scenario for 2000 samples; steps per
  wall second after the start gate, against the in-process closed loop
  (`closed_loop.simulate`, same configuration) in the same run; the default
  (SampleExecutor, Fast DDS on loopback UDP) interleaved with rclpy's
  SingleThreadedExecutor and with Fast DDS's default transports (SHM + UDP),
  medians of 3 runs each.
- circuits: the same with N = 1, 2, 5 circuits (500 samples each, median of
  3 interleaved runs); wall
  time of the loops (first to last PlantState of any circuit) per circuit-step,
  relative to N = 1 (linear scaling means a ratio near 1 or below).
- real time: realtime mode at 100x (0.1 s wall per 10 s sample); an observer
  node stamps the arrival of each temperature sample and of the frequency
  command answering it (same header stamp); latency = difference, p50/p99,
  against the in-process compute time of one controller+commander step, for
  both executors; and this machine's sleep wake-up jitter, the floor under it.
"""

import json
import os
import subprocess
import sys
import tempfile
import time

TOP = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def up(args, domain, extra_env=None):
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=str(domain))
    env.setdefault('FASTDDS_BUILTIN_TRANSPORTS', 'UDPv4')
    env.update(extra_env or {})
    with tempfile.TemporaryDirectory() as tmp:
        res = subprocess.run([os.path.join(TOP, 'skintrace'), 'up', '--json', '--log-dir', tmp]
                             + args, env=env, capture_output=True, text=True, timeout=900)
    if res.returncode != 0:
        raise RuntimeError(res.stdout[-2000:] + res.stderr[-2000:])
    return json.loads(res.stdout.strip().splitlines()[-1])


def in_process_steps_per_s(steps):
    from skintrace_control.closed_loop import build, simulate
    from skintrace_plant.simulator import PlantConfig
    pc = PlantConfig(disturbance='input')
    ctl, cmd = build('ladrc', 'robust', pc)
    t0 = time.perf_counter()
    simulate(pc, ctl, cmd, 80.0, steps * 10.0)
    return steps / (time.perf_counter() - t0)


def realtime_latency(samples=300, rtf=100.0, domain=81, extra_env=None, rt_priority=0):
    import numpy as np
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import Temperature
    from skintrace_bringup.graph import circuit_expectations
    from skintrace_bringup.graph_session import GraphSession
    from skintrace_bringup.launch_file import load, resolve_launch_path
    from skintrace_msgs.msg import FrequencyCommand
    from skintrace_infra.qos import COMMAND_QOS
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=str(domain))
    env.setdefault('FASTDDS_BUILTIN_TRANSPORTS', 'UDPv4')
    env.update(extra_env or {})
    specs, _ = load(resolve_launch_path('paper.launch.yaml'),
                    {'duration_s': repr(samples * 10.0 + 10.0), 'mode': 'realtime',
                     'real_time_factor': repr(rtf), 'start_paused': 'true',
                     'rt_priority': str(rt_priority)})
    exp = circuit_expectations(recording=False)
    exp['heating/frequency'] = (1, 3)
    exp['pipe/temperature'] = (1, 2)
    t_temp, t_cmd = {}, {}
    key = lambda s: s.sec * 1_000_000_000 + s.nanosec  # noqa: E731
    with tempfile.TemporaryDirectory() as tmp:
        # the observer: the session's bare node (no readers but the two probes) on the
        # leanest executor
        session = GraphSession(specs, [{'namespace': '', 'recording': False}], tmp, env=env,
                               domain_id=domain, expectations=exp, watch=False)
        with session:
            node, ex = session.monitor.node, session.monitor.ex
            node.create_subscription(Temperature, '/pipe/temperature',
                                     lambda m: t_temp.setdefault(key(m.header.stamp),
                                                                 time.perf_counter_ns()),
                                     qos_profile_sensor_data)
            node.create_subscription(FrequencyCommand, '/heating/frequency',
                                     lambda m: t_cmd.setdefault(key(m.header.stamp),
                                                                time.perf_counter_ns()),
                                     COMMAND_QOS)
            session.wait_ready(60.0)
            session.release()
            deadline = time.monotonic() + samples * 10.0 / rtf + 30
            while len(t_cmd) < samples and time.monotonic() < deadline:
                ex.spin_once(0.01)
    lat = np.array([(t_cmd[k] - t_temp[k]) * 1e-6 for k in t_cmd if k in t_temp])
    return {'samples': int(lat.size), 'p50_ms': float(np.percentile(lat, 50)),
            'p99_ms': float(np.percentile(lat, 99)), 'max_ms': float(lat.max())}


def compute_per_step_ms(n=2000):
    from skintrace_control.closed_loop import build
    from skintrace_plant.simulator import PlantConfig
    ctl, cmd = build('ladrc', 'robust', PlantConfig(disturbance='input'))
    ctl.reset(0.0, 0.0)
    t0 = time.perf_counter()
    for k in range(n):
        out = ctl.update(40.0 + (k % 7), 80.0)
        c = cmd.command(out.power_w)
        ctl.set_applied_power(c.expected_power_w)
    return (time.perf_counter() - t0) / n * 1e3


def sleep_jitter_ms(n=3000, period_s=0.002):
    """How late this machine wakes a sleeping thread: the floor under any latency."""
    import numpy as np
    over = []
    for _ in range(n):
        t = time.perf_counter()
        time.sleep(period_s)
        over.append((time.perf_counter() - t - period_s) * 1e3)
    o = np.array(over)
    return {'p50_ms': float(np.percentile(o, 50)), 'p99_ms': float(np.percentile(o, 99)),
            'max_ms': float(o.max())}


# lockstep configurations, each run REPEATS times, interleaved (same run, same load)
CONFIGS = {
    'SampleExecutor, UDPv4 (default)': {'SKINTRACE_EXECUTOR': 'sample',
                                        'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4'},
    "rclpy SingleThreadedExecutor, UDPv4": {'SKINTRACE_EXECUTOR': 'single_threaded',
                                            'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4'},
    'SampleExecutor, Fast DDS default (SHM + UDP)': {'SKINTRACE_EXECUTOR': 'sample',
                                                     'FASTDDS_BUILTIN_TRANSPORTS': 'DEFAULT'},
}
REPEATS = 3
RT_PRIORITY = 10   # SCHED_FIFO priority of the loop nodes in the third latency run


def main():
    import statistics
    steps = 2000
    base = in_process_steps_per_s(steps)
    runs = {k: [] for k in CONFIGS}
    gate_to_exit = {k: [] for k in CONFIGS}
    domain = 80
    for _ in range(REPEATS):
        for name, extra in CONFIGS.items():
            domain += 1
            s = up(['--duration-s', repr(steps * 10.0)], domain, extra)
            runs[name].append(s['loop_steps_per_s'])
            gate_to_exit[name].append(s['steps_per_s'])
    med = {k: statistics.median(v) for k, v in runs.items()}
    med_exit = {k: statistics.median(v) for k, v in gate_to_exit.items()}
    default = next(iter(CONFIGS))
    # (not 10: 41 node processes on the 2-core machine, where a plant's teardown overran
    # its stop deadline or the runner's own teardown hung in Fast DDS in most runs;
    # docs/running.md; many circuits: bench_container.py)
    circuit_runs = {n: [] for n in (1, 2, 5)}
    # a failed run (a node's exit, up's first-sample deadline) is counted with its
    # reason and run once more; a count of circuits that fails twice in a round is
    # reported as failed in its row, never hidden and never averaged in
    failed_runs = []
    for _ in range(REPEATS):
        for n in circuit_runs:
            for attempt in range(2):
                try:
                    s = up(['--duration-s', repr(500 * 10.0), '--circuits', str(n),
                            '--timeout-s', '300'], 172 + n)
                except RuntimeError as exc:
                    why = [ln for ln in str(exc).splitlines() if ln.startswith('skintrace up')]
                    failed_runs.append({'circuits': n, 'why': (why or [str(exc)[-300:]])[-1]})
                    continue
                circuit_runs[n].append(s['loop_wall_s'] / (500 * n))   # the loops only
                break
    circuits = {n: statistics.median(v) for n, v in circuit_runs.items() if v}
    lat = realtime_latency(extra_env=CONFIGS[default])
    lat_rclpy = realtime_latency(domain=82, extra_env=CONFIGS["rclpy SingleThreadedExecutor, UDPv4"])
    lat_rt = realtime_latency(domain=83, extra_env=CONFIGS[default], rt_priority=RT_PRIORITY)
    jitter = sleep_jitter_ms()
    step_ms = compute_per_step_ms()
    def row(n):
        fails = sum(1 for r in failed_runs if r['circuits'] == n)
        note = f' ({fails} failed run(s))' if fails else ''
        if n not in circuits:
            return f'| {n} | every run failed{note} | |'
        rel = f'{circuits[n] / circuits[1]:.2f}' if 1 in circuits else ''
        return f'| {n} | {circuits[n] * 1e3:.3f}{note} | {rel} |'
    rows = '\n'.join(row(n) for n in circuit_runs)
    reasons = sorted({f"{r['circuits']} circuits: {r['why']}" for r in failed_runs})
    lock_rows = '\n'.join(
        f'| {k} | {med[k]:.0f} | {", ".join(f"{x:.0f}" for x in runs[k])} | '
        f'{med[k] / med[default]:.2f} |' for k in CONFIGS)
    print(f'''## ROS 2 graph: lockstep throughput, circuits, real-time latency

Lockstep over DDS (3 node processes and the runner's monitor, loopback), paper scenario,
{steps} samples per run, {REPEATS} runs per configuration interleaved in this run:
**{med[default]:.0f} steps/s** median with the defaults (target >= 500), against {base:.0f}
steps/s for the in-process closed loop of the same configuration (ratio DDS / in-process =
{med[default] / base:.3f}). Steps/s is the loop alone (`loop_steps_per_s` of `up --json`:
first to last PlantState by its DDS source timestamp); from the start gate to the plant's exit
(`steps_per_s`, which also holds the plant's wait for its last samples to be
acknowledged and its exit, 0.2-3 s per run here) the median is {med_exit[default]:.0f}.

| configuration | median steps/s | runs | relative to the default |
| --- | --- | --- | --- |
{lock_rows}

Circuits: median of {REPEATS} interleaved runs of 500 samples each, the node processes
of every circuit side by side (four a circuit with the limiter); a failed run was run once
more, and its reason is listed here: {"; ".join(reasons) or "none failed"}.

| circuits | wall ms per circuit-step | relative to 1 circuit |
| --- | --- | --- |
{rows}

Real-time mode at 100x, {lat["samples"]} samples: latency from a temperature sample to the
frequency command answering it (both seen by one observer node) p50 **{lat["p50_ms"]:.2f} ms**,
p99 **{lat["p99_ms"]:.2f} ms** (target p99 <= 5 ms), max {lat["max_ms"]:.2f} ms with the defaults
(normal scheduling); with rclpy's executor p50 {lat_rclpy["p50_ms"]:.2f} ms, p99
{lat_rclpy["p99_ms"]:.2f} ms; with the loop nodes under SCHED_FIFO priority {RT_PRIORITY}
(`--arg rt_priority:={RT_PRIORITY}`, parameter `realtime_priority`) p50
**{lat_rt["p50_ms"]:.2f} ms**, p99 **{lat_rt["p99_ms"]:.2f} ms**, max {lat_rt["max_ms"]:.2f} ms. The pure
controller + commander computation of one sample takes {step_ms:.3f} ms in-process. The
floor under any latency here: a thread sleeping 2 ms wakes late by p50
{jitter["p50_ms"]:.2f} ms, p99 {jitter["p99_ms"]:.2f} ms, max {jitter["max_ms"]:.1f} ms on this
machine (two wake-ups, controller and commander, sit on the measured path).''')
    targets = {'lockstep_ge_500_steps_per_s': med[default] >= 500.0,
               'realtime_p99_le_5_ms': lat['p99_ms'] <= 5.0,
               'every_circuit_count_ran': all(circuit_runs.values())}
    print('\ntargets: ' + ', '.join(f'{k} {"met" if v else "MISSED"}' for k, v in targets.items()))
    print(json.dumps({'lockstep_steps_per_s': med[default],
                      'lockstep_runs': runs,
                      'lockstep_gate_to_exit_steps_per_s': med_exit[default],
                      'in_process_steps_per_s': base,
                      'circuit_step_ms': {str(k): v * 1e3 for k, v in circuits.items()},
                      'circuit_runs_failed': failed_runs,
                      'latency_ms': lat, 'latency_ms_rclpy_executor': lat_rclpy,
                      'latency_ms_sched_fifo': lat_rt,
                      'sleep_jitter_ms': jitter, 'compute_per_step_ms': step_ms,
                      'targets': targets}))
    # every stated target decides the exit code (a missed one is reported, not hidden)
    return 0 if all(targets.values()) else 1


if __name__ == '__main__':
    import benchlib
    sys.exit(benchlib.run(main))
