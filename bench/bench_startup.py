#!/usr/bin/env python3
"""Start-up and exit: `skintrace up`, `simulate` and `--help` against the floor.

Measured in one run, interleaved (REPEATS rounds; each round runs every item
once, so all items see the same machine load), medians:

- floor: three Python processes that each import rclpy, create a node and spin
  until they see the other two, then exit (wall time from spawning the first
  to the exit of the last): what any three-node graph must pay here;
- `./skintrace up --json --duration-s 2000` (paper scenario, 200 samples), from
  the command to its exit, as separate processes and with `--container`; and
  where its time goes (`phases_s` of its summary);
- `./skintrace simulate --json` (paper scenario, 200 samples) and
  `./skintrace --help`, against the interpreter's own start: `python -c pass`
  and `python -c "import numpy"` (simulate needs numpy), each as the skintrace
  environment starts them (scripts/env.sh sets the ROS wheels' library path, so
  the venv's Python starts once) and `python -c pass` as a bare venv Python
  starts (ros_wheels_bootstrapper.pth re-executes it once more).

Targets: up <= 4x the floor, simulate <= 0.8 s, --help <= 0.3 s.
Exit code 1 when a target is missed. The results go to
``bench/results/bench_startup.json`` (``--update`` also renders BENCHMARKS.md).
"""

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

TOP = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SKINTRACE = os.path.join(TOP, 'skintrace')
REPEATS = 3
HEADING = '## Start-up and exit (bench/bench_startup.py)'

FLOOR_NODE = r'''
import sys, time
import rclpy
rclpy.init()
me = sys.argv[1]
node = rclpy.create_node(me)
others = {f'floor_{i}' for i in range(3)} - {me}
deadline = time.monotonic() + 60
seen = set()
while not others <= seen:
    if time.monotonic() > deadline:
        sys.exit(1)
    rclpy.spin_once(node, timeout_sec=0.01)
    seen |= set(node.get_node_names())
print('seen', flush=True)
sys.stdin.read()   # stay in the graph until all three have seen each other
node.destroy_node()
rclpy.try_shutdown()
'''


def env_for(domain):
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=str(domain))
    env.setdefault('FASTDDS_BUILTIN_TRANSPORTS', 'UDPv4')
    return env


def floor_s(domain):
    """Three rclpy processes that see each other, spawn to last exit [s]."""
    env = env_for(domain)
    t0 = time.perf_counter()
    procs = [subprocess.Popen([sys.executable, '-c', FLOOR_NODE, f'floor_{i}'], env=env,
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
             for i in range(3)]
    for p in procs:   # each says when it has seen the other two
        p.stdout.readline()
    for p in procs:   # then all leave
        p.stdin.close()
    codes = [p.wait(120) for p in procs]
    dt = time.perf_counter() - t0
    if any(codes):
        raise RuntimeError(f'floor processes failed: {codes}')
    return dt


def timed(cmd, env, timeout=300):
    t0 = time.perf_counter()
    res = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout, cwd=TOP)
    dt = time.perf_counter() - t0
    if res.returncode != 0:
        raise RuntimeError(f'{cmd}: exit {res.returncode}\n{res.stdout[-1500:]}{res.stderr[-1500:]}')
    return dt, res.stdout


def up_s(domain, container):
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [SKINTRACE, 'up', '--json', '--duration-s', '2000', '--log-dir', tmp]
        if container:
            cmd.append('--container')
        dt, out = timed(cmd, env_for(domain))
    summary = json.loads(out.strip().splitlines()[-1])
    if not summary['ok'] or summary['steps'] != 200:
        raise RuntimeError(f'up did not run the 200 samples: {summary}')
    return dt, summary


def med(xs):
    return statistics.median(xs)


def main(argv):
    # build/bootstrap once, outside the timings (every ./skintrace call checks them)
    subprocess.run([SKINTRACE, '--help'], capture_output=True, cwd=TOP, check=True)
    from skintrace_infra.ros_domains import domain_range   # SKINTRACE_TEST_DOMAINS, as the tests
    lo, n = domain_range()
    if n < 9:
        raise SystemExit('bench_startup needs 9 domains (SKINTRACE_TEST_DOMAINS)')
    # the floors run in the environment scripts/env.sh makes (what ./skintrace runs in)
    out = subprocess.run(['bash', '-c', f'source {TOP}/scripts/env.sh && env -0'], check=True,
                         capture_output=True, text=True).stdout
    env = env_for(lo)
    env.update(kv.split('=', 1) for kv in out.split('\0') if '=' in kv)
    env['ROS_DOMAIN_ID'] = str(lo)
    items = {k: [] for k in ('floor', 'up', 'up_container', 'simulate', 'help', 'python',
                             'python_numpy', 'python_bare')}
    # the bare venv interpreter: without the guard the skintrace environment sets
    bare = {k: v for k, v in env.items() if k != '_ROS_WHEELS_BOOTSTRAP_COMPLETE'}
    phases = {}
    load = []
    for r in range(REPEATS):
        load.append(os.getloadavg()[0])
        items['python'].append(timed([sys.executable, '-c', 'pass'], env)[0])
        items['python_numpy'].append(timed([sys.executable, '-c', 'import numpy'], env)[0])
        items['python_bare'].append(timed([sys.executable, '-c', 'pass'], bare)[0])
        items['help'].append(timed([SKINTRACE, '--help'], env)[0])
        items['simulate'].append(timed([SKINTRACE, 'simulate', '--json'], env)[0])
        items['floor'].append(floor_s(lo + (3 * r) % 9))
        dt, s = up_s(lo + (3 * r + 1) % 9, container=False)
        items['up'].append(dt)
        for k, v in s['phases_s'].items():
            phases.setdefault(k, []).append(v)
        dt, s = up_s(lo + (3 * r + 2) % 9, container=True)
        items['up_container'].append(dt)
    m = {k: med(v) for k, v in items.items()}
    ratio_up = m['up'] / m['floor']
    ratio_upc = m['up_container'] / m['floor']
    targets = {'up <= 4x floor': ratio_up <= 4.0, 'simulate <= 0.8 s': m['simulate'] <= 0.8,
               '--help <= 0.3 s': m['help'] <= 0.3}
    runs = lambda k: ', '.join(f'{x:.2f}' for x in items[k])  # noqa: E731
    phase_rows = '\n'.join(f'| {k} | {med(v):.3f} |' for k, v in phases.items())
    section = f'''{HEADING}

{REPEATS} interleaved rounds in one run (every item once per round), medians; the
1-minute load average at the start of each round was {", ".join(f"{x:.1f}" for x in load)}
on {os.cpu_count()} CPUs (the machine was shared while this ran: compare the ratios, not the
absolute seconds).

| item | median [s] | runs [s] | ratio | target |
| --- | --- | --- | --- | --- |
| floor: 3 rclpy processes that see each other | {m["floor"]:.2f} | {runs("floor")} | 1 | |
| `up --json` paper scenario, 200 samples, processes | {m["up"]:.2f} | {runs("up")} | {ratio_up:.2f}x floor | <= 4x: {"met" if targets["up <= 4x floor"] else "MISSED"} |
| the same with `--container` | {m["up_container"]:.2f} | {runs("up_container")} | {ratio_upc:.2f}x floor | |
| `python -c pass` (skintrace environment: one interpreter start) | {m["python"]:.3f} | {runs("python")} | 1 | |
| `python -c pass` (bare venv: the wheels' .pth re-executes it) | {m["python_bare"]:.3f} | {runs("python_bare")} | {m["python_bare"] / m["python"]:.1f}x python | |
| `python -c "import numpy"` | {m["python_numpy"]:.3f} | {runs("python_numpy")} | {m["python_numpy"] / m["python"]:.1f}x python | |
| `./skintrace simulate --json` | {m["simulate"]:.2f} | {runs("simulate")} | {m["simulate"] / m["python_numpy"]:.2f}x numpy | <= 0.8 s: {"met" if targets["simulate <= 0.8 s"] else "MISSED"} |
| `./skintrace --help` | {m["help"]:.3f} | {runs("help")} | {m["help"] / m["python"]:.1f}x python | <= 0.3 s: {"met" if targets["--help <= 0.3 s"] else "MISSED"} |

PYTHONDONTWRITEBYTECODE was {"set (1)" if os.environ.get("PYTHONDONTWRITEBYTECODE") else "not set"} in this run: {"no .pyc is written at import, so the project's modules start from the .pyc files `make build` compiled (scripts/build.sh), or are compiled in memory where edited since" if os.environ.get("PYTHONDONTWRITEBYTECODE") else "Python writes the .pyc files itself"}.

Where `up` (processes) spends its time (`phases_s` of `up --json`, medians; each phase
ends at the named mark): specs = launch file read; spawned = node processes started;
monitor = the runner's own rclpy node (its start-up overlaps the nodes'); discovered =
until every endpoint of the graph is matched; released = parameter gate (paused:=false);
finished = the loop and the plant's exit (its last samples acknowledged); drained,
stopped = the other nodes' exit; summarised = metrics. Before specs: the `./skintrace`
wrapper (bootstrap and build checks, environment) and the CLI's imports.

| phase | median [s] |
| --- | --- |
{phase_rows}'''
    print(section)
    print(json.dumps({'median_s': m, 'runs_s': items, 'ratio_up_to_floor': ratio_up,
                      'ratio_up_container_to_floor': ratio_upc,
                      'phases_median_s': {k: med(v) for k, v in phases.items()},
                      'load_average_1min': load, 'targets_met': targets}))
    return 0 if all(targets.values()) else 1


if __name__ == '__main__':
    import benchlib
    sys.exit(benchlib.run(main, sys.argv[1:]))
