#!/usr/bin/env python3
"""Field loop latency over Modbus TCP on loopback: sample-to-write (the temperature
bridge's read of the first input to the converter bridge's write of the reference,
both seen by the simulated device on one monotonic clock) p50/p99 over N samples of
``up --launch field.launch.yaml`` at a real-time factor, against a bare pymodbus
client's round trip to the same kind of device measured in the same run; and the
Modbus requests per sample.

``python bench/bench_field_latency.py [--samples 1000] [--real-time-factor 20]``
prints one JSON line. Wall-clock figures depend on the machine's load: compare the
ratio of the two, measured in the same run.
"""

import argparse
import json
import os
import socket
import subprocess
import sys
import tempfile
import time

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), '..'))


def free_port():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def bare_round_trips(n):
    """p50/p99 [ms] of n reads by a bare pymodbus client of an in-process device."""
    from skintrace_bringup.field_device import DeviceThread, FieldDevice
    from skintrace_field.profile import load_profile
    from skintrace_plant.simulator import PlantConfig
    from pymodbus.client import ModbusTcpClient
    dev = FieldDevice(load_profile('generic'), PlantConfig(preset='paper'), 20.0)
    with DeviceThread(dev) as t:
        c = ModbusTcpClient('127.0.0.1', port=t.port, timeout=1.0, retries=0)
        c.connect()
        out = []
        for _ in range(n):
            t0 = time.monotonic()
            c.read_input_registers(10, count=4, device_id=1)
            out.append(1000.0 * (time.monotonic() - t0))
        c.close()
    out.sort()
    return out[len(out) // 2], out[min(len(out) - 1, int(0.99 * (len(out) - 1)))]


def markdown(r):
    """The results section of one run's figures ``r`` (the JSON line's keys)."""
    f = r.get('field') or {}
    b = f.get('bridges') or {}
    rows = [('sample to write, p50', r['sample_to_write_p50_ms'], 'ms'),
            ('sample to write, p99', r['sample_to_write_p99_ms'], 'ms'),
            ('bare pymodbus round trip, p50', r['bare_round_trip_p50_ms'], 'ms'),
            ('bare pymodbus round trip, p99', r['bare_round_trip_p99_ms'], 'ms'),
            ('p50 ratio (sample to write / bare round trip)', r['p50_ratio'], ''),
            ('Modbus requests per sample (device count)', r['requests_per_sample'], '')]
    for name in ('temperature_bridge', 'converter_bridge'):
        if name in b:
            rows.append((f'{name} round trip p50 / p99', f"{b[name]['round_trip_p50_ms']:g} / "
                         f"{b[name]['round_trip_p99_ms']:g}", 'ms'))
    lines = ['## bench_field_latency.py', '',
             'The field loop over Modbus TCP on loopback: `up --launch field.launch.yaml` at a '
             f"real-time factor of {r['real_time_factor']:g} for {r['samples']} samples, the "
             'simulated field device timing, on its own monotonic clock, each sample from the '
             "temperature bridge's read of the first input to the converter bridge's write of "
             'the reference (the chain: read, /pipe/temperature, controller, commander, write). '
             'The floor: a bare pymodbus client reading 4 input registers of the same kind of '
             f"device, measured after the run. The run: ok {r['ok']}, final "
             f"{r['final_measured_c']} C measured, {f.get('errors')} Modbus errors, "
             f"{f.get('reconnects')} reconnects.", '',
             '| figure | value | unit |', '| --- | --- | --- |']
    for name, v, unit in rows:
        lines.append(f'| {name} | {v:.3g} | {unit} |' if isinstance(v, float)
                     else f'| {name} | {v} | {unit} |')
    return '\n'.join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--samples', type=int, default=1000)
    ap.add_argument('--real-time-factor', type=float, default=20.0)
    ap.add_argument('--domain', type=int, default=int(os.environ.get('ROS_DOMAIN_ID', '0')))
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix='bench_field_')
    stats = os.path.join(tmp, 'device.json')
    env = dict(os.environ, ROS_DOMAIN_ID=str(a.domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    duration = 10.0 * a.samples
    res = subprocess.run([os.path.join(TOP, 'skintrace'), 'up', '--launch', 'field.launch.yaml',
                          '--real-time-factor', str(a.real_time_factor), '--duration-s',
                          str(duration), '--json', '--log-dir', os.path.join(tmp, 'logs'),
                          '--arg', f'port:={free_port()}', '--arg',
                          f'device_args:=--stats {stats}'],
                         env=env, capture_output=True, text=True, cwd=TOP)
    summary = json.loads(res.stdout.strip().splitlines()[-1])
    bare_p50, bare_p99 = bare_round_trips(max(1000, a.samples))
    with open(stats, encoding='utf-8') as fh:
        dev = json.load(fh)
    result = {
        'real_time_factor': a.real_time_factor, 'samples': summary.get('steps'),
        'ok': summary.get('ok'), 'final_measured_c': summary.get('final_measured_c'),
        'sample_to_write_p50_ms': dev['sample_to_write_p50_ms'],
        'sample_to_write_p99_ms': dev['sample_to_write_p99_ms'],
        'sample_to_write_n': dev['sample_to_write_n'],
        'requests_per_sample': dev['requests_per_sample'],
        'bare_round_trip_p50_ms': bare_p50, 'bare_round_trip_p99_ms': bare_p99,
        'p50_ratio': (dev['sample_to_write_p50_ms'] / bare_p50
                      if dev['sample_to_write_p50_ms'] and bare_p50 else None),
        'field': summary.get('field')}
    print(markdown(result))
    print(json.dumps(result))
    return 0 if summary.get('ok') else 1


if __name__ == '__main__':
    import benchlib
    sys.exit(benchlib.run(main))
