#!/usr/bin/env python3
"""Lockstep throughput over DDS, --circuits scaling, and real-time latency.

- lockstep: `skintrace up` of the paper scenario for 2000 samples; steps per
  wall second after the start gate, against the in-process closed loop
  (`closed_loop.simulate`, same configuration) in the same run.
- circuits: the same with N = 1, 2, 5, 10 circuits; cost per circuit-step
  relative to N = 1 (linear scaling means a ratio near 1 or below).
- real time: realtime mode at 100x (0.1 s wall per 10 s sample); an observer
  node stamps the arrival of each temperature sample and of the frequency
  command answering it (same header stamp); latency = difference, p50/p99,
  against the in-process compute time of one controller+commander step.
"""

import json
import os
import subprocess
import sys
import tempfile
import time

TOP = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(TOP, 'tests'))


def up(args, domain):
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=str(domain))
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


def realtime_latency(samples=300, rtf=100.0, domain=181):
    import numpy as np
    import rclpy
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import Temperature
    from skintrace_bringup.launch_file import load, resolve_launch_path
    from skintrace_bringup.runner import ProcessGroup
    from skintrace_bringup.graph import ParamClient, circuit_expectations, graph_ready
    from skintrace_msgs.msg import FrequencyCommand
    from skintrace_plant.executor import SampleExecutor
    from skintrace_plant.rosutil import COMMAND_QOS
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=str(domain))
    specs, _ = load(resolve_launch_path('paper.launch.yaml'),
                    {'duration_s': repr(samples * 10.0 + 10.0), 'mode': 'realtime',
                     'real_time_factor': repr(rtf), 'start_paused': 'true'})
    with tempfile.TemporaryDirectory() as tmp:
        group = ProcessGroup(specs, env, tmp).start()
        ctx = rclpy.Context()
        rclpy.init(context=ctx, domain_id=domain)
        node = rclpy.create_node('latency_probe', context=ctx)
        ex = SampleExecutor(context=ctx)   # the observer: the leanest executor
        ex.add_node(node)
        t_temp, t_cmd = {}, {}
        key = lambda s: s.sec * 1_000_000_000 + s.nanosec  # noqa: E731
        node.create_subscription(Temperature, '/pipe/temperature',
                                 lambda m: t_temp.setdefault(key(m.header.stamp), time.perf_counter_ns()),
                                 qos_profile_sensor_data)
        node.create_subscription(FrequencyCommand, '/heating/frequency',
                                 lambda m: t_cmd.setdefault(key(m.header.stamp), time.perf_counter_ns()),
                                 COMMAND_QOS)
        try:
            deadline = time.monotonic() + 60
            exp = circuit_expectations(recording=False)
            exp['heating/frequency'] = (1, 3)
            exp['pipe/temperature'] = (1, 2)
            while not graph_ready(node, exp):
                if time.monotonic() > deadline:
                    raise RuntimeError('graph not discovered')
                ex.spin_once(0.05)
            ParamClient(node, ex, '/pipe_plant').set({'paused': False})
            deadline = time.monotonic() + samples * 10.0 / rtf + 30
            while len(t_cmd) < samples and time.monotonic() < deadline:
                ex.spin_once(0.01)
        finally:
            group.stop()
            ex.shutdown()
            node.destroy_node()
            rclpy.try_shutdown(context=ctx)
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


def main():
    steps = 2000
    base = in_process_steps_per_s(steps)
    one = up(['--duration-s', repr(steps * 10.0)], 171)
    circuits = {}
    for n in (1, 2, 5, 10):
        s = up(['--duration-s', repr(500 * 10.0), '--circuits', str(n)], 172 + n)
        circuits[n] = s['run_wall_s'] / (500 * n)
    lat = realtime_latency()
    step_ms = compute_per_step_ms()
    rows = '\n'.join(f'| {n} | {circuits[n] * 1e3:.3f} | {circuits[n] / circuits[1]:.2f} |'
                     for n in circuits)
    print(f'''## ROS 2 graph: lockstep throughput, circuits, real-time latency

Lockstep over DDS (3 node processes, Fast DDS on loopback), paper scenario, {steps} samples:
**{one["steps_per_s"]:.0f} steps/s** (target >= 500), against {base:.0f} steps/s for the
in-process closed loop of the same configuration (ratio DDS / in-process = {one["steps_per_s"] / base:.3f}).

| circuits | wall ms per circuit-step | relative to 1 circuit |
| --- | --- | --- |
{rows}

Real-time mode at 100x, {lat["samples"]} samples: latency from a temperature sample to the
frequency command answering it (both seen by one observer node) p50 **{lat["p50_ms"]:.2f} ms**,
p99 **{lat["p99_ms"]:.2f} ms** (target p99 <= 5 ms), max {lat["max_ms"]:.2f} ms; the pure
controller + commander computation of one sample takes {step_ms:.3f} ms in-process
(p50 latency / compute = {lat["p50_ms"] / step_ms:.1f}).''')
    print(json.dumps({'lockstep_steps_per_s': one['steps_per_s'],
                      'in_process_steps_per_s': base,
                      'circuit_step_ms': {str(k): v * 1e3 for k, v in circuits.items()},
                      'latency_ms': lat, 'compute_per_step_ms': step_ms}))


if __name__ == '__main__':
    main()
