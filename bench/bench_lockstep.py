#!/usr/bin/env python3
"""Lockstep throughput of one circuit against its two floors, in one run.

Measured interleaved (REPEATS rounds, default 5; each round runs every item once,
so all items see the same machine load; the floor varies by about 15 % from run to
run), medians:

- ``ring``: the floor the targets are ratios to: three bare rclpy processes pass one
  ``std_msgs/Float64`` sample round a ring (a -> b -> c -> a; reliable, keep-last
  10; rclpy's default executor, SingleThreadedExecutor); trips per wall second;
- ``up``: ``./skintrace up --duration-s 20000 --json`` (the paper scenario,
  2000 samples, three node processes and the runner's monitor), its
  ``loop_steps_per_s``: what a user gets; ``up --container`` (the nodes in one
  process) beside it;
- ``ping-pong``: a bare rclpy loop of three processes with the same hops per
  step, the same message types and the same QoS as the graph: the "plant"
  publishes the applied report of interval k-1 (AppliedHeating, reliable) and
  the measurement k (sensor_msgs/Temperature, best effort); the "controller"
  answers with HeatingPower k once it holds both; the "commander" answers with
  FrequencyCommand k; the plant steps on the command stamped k (lockstep). No
  /clock, no state topics, no diagnostics, no computation (the skeleton below
  without every one of its message groups): what four messages of the loop's
  types cost over the ring's three. Once with skintrace's executor (SampleExecutor) and once with rclpy's
  SingleThreadedExecutor;
- ``in-process``: :func:`skintrace_control.closed_loop.simulate` of the same
  scenario (2000 samples, supervised as the node is), no ROS: the computation
  alone;
- ``up --arg limiter:=false``: the same without the independent temperature limiter
  (a fourth node process; in lockstep the plant steps on its enable beat as well as
  on the command, so its two messages a step are on the loop's path): what the limiter
  costs.

- ``skeleton``: the graph's processes and every message ``up`` carries a step, with
  its types, QoS and subscribers, and no computation; and the skeleton without each of
  its message groups in turn (``SKELETON_GROUPS``): what each group costs a step.

After the rounds, where a step's time goes: two ``up`` runs of different lengths
(``SPLIT_STEPS``), each process's CPU time read from /proc until it exits; the
difference over the difference in steps is each process's CPU per step, start-up and
shutdown cancelling out. Beside the wall time per step it says whether the loop is
bound by CPU (the processes' CPU per step, summed, against the CPUs the machine has)
or by waiting.

Targets (issue contract): ``up`` >= 0.8x and ``up --container`` >= 1.0x the ring
floor (medians). Exit code 1 when a target is missed. The results go to
``bench/results/bench_lockstep.json`` (``--update`` also renders BENCHMARKS.md).
``--repeats N``.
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
REPEATS = 5
RING_TRIPS = 2000
STEPS = 2000
WARMUP = 100
HEADING = '## Lockstep throughput (bench/bench_lockstep.py)'

# one process of the skeleton graph; argv: role executor steps warmup drop (the message
# groups left out, comma-separated: SKELETON_GROUPS)
SKELETON = r"""
import json, sys, time
import rclpy
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Temperature
from skintrace_msgs.msg import (AppliedHeating, ControllerState, FlowMeasurement,
                                FrequencyCommand, HeatingEnable, HeatingPower, LimiterInputs,
                                LimiterState, PlantState)
from skintrace_bringup.graph import STATE_READER_QOS
from skintrace_infra.executor import make_executor
from skintrace_infra.qos import (CLOCK_QOS, COMMAND_PUB_QOS, COMMAND_QOS, HISTORY_QOS,
                                 LATEST_QOS, STATE_QOS)

role, kind, steps, warmup = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
drop = set(filter(None, sys.argv[5].split(',')))
rclpy.init()
sim = [Parameter('use_sim_time', value=True)] \
    if role in ('controller', 'commander') and 'clock' not in drop else []
node = rclpy.create_node('sk_' + role, parameter_overrides=sim)
ex = make_executor(kind)
ex.add_node(node)
H_NS = 10_000_000_000

def stamp_of(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec

def set_stamp(msg, t_ns):
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)

state = {'k': 0, 'done': False, 't_warm': None, 'sent_wall': 0.0, 'freq': -1,
         'enable': None if 'limiter' in drop else -1}
if role == 'plant':
    def pub(group, cls, topic, qos):   # a left-out group has no publisher at all
        return None if group in drop else node.create_publisher(cls, topic, qos)
    clock_pub = pub('clock', Clock, '/clock', CLOCK_QOS)
    temp_pub = node.create_publisher(Temperature, 'pipe/temperature', qos_profile_sensor_data)
    state_pub = pub('states', PlantState, 'pipe/state', STATE_QOS)
    applied_pub = node.create_publisher(AppliedHeating, 'heating/applied', COMMAND_PUB_QOS)
    inputs_pub = pub('limiter', LimiterInputs, 'limiter/inputs', COMMAND_PUB_QOS)
    flow_pub = pub('flow', FlowMeasurement, 'pipe/flow', STATE_QOS)
    want = {temp_pub: 1, applied_pub: 1 if 'applied_commander' in drop else 2,
            inputs_pub: 1, state_pub: 1, clock_pub: 2, flow_pub: 1}
    want = {p: n for p, n in want.items() if p is not None}

    def emit():
        k = state['k']
        if 'clock' not in drop:
            c = Clock()
            c.clock.sec, c.clock.nanosec = divmod(k * H_NS, 1_000_000_000)
            clock_pub.publish(c)
        if k > 0 and 'states' not in drop:
            st = PlantState()
            set_stamp(st, (k - 1) * H_NS)
            st.step = k - 1
            state_pub.publish(st)
        a = AppliedHeating()
        set_stamp(a, (k - 1) * H_NS)
        a.step, a.power_w, a.sample_period_s = max(k - 1, 0), 1.0, 10.0
        applied_pub.publish(a)
        if 'limiter' not in drop:
            li = LimiterInputs()
            set_stamp(li, k * H_NS)
            inputs_pub.publish(li)
        if 'flow' not in drop:
            fl = FlowMeasurement()
            set_stamp(fl, k * H_NS)
            flow_pub.publish(fl)
        t = Temperature()
        set_stamp(t, k * H_NS)
        t.temperature = 20.0
        temp_pub.publish(t)
        state['sent_wall'] = time.monotonic()

    def advance():
        # lockstep: the command and the limiter's enable beat for this sample
        if state['freq'] != state['k'] * H_NS or state['enable'] not in (None, state['k'] * H_NS):
            return
        state['k'] += 1
        if state['k'] == warmup:
            state['t_warm'] = time.perf_counter()
        if state['k'] > steps:
            state['done'] = True
            return
        emit()

    def on_freq(msg):
        state['freq'] = stamp_of(msg)
        advance()

    def on_enable(msg):
        state['enable'] = stamp_of(msg)
        advance()
    node.create_subscription(FrequencyCommand, 'heating/frequency', on_freq, COMMAND_QOS)
    if 'limiter' not in drop:
        node.create_subscription(HeatingEnable, 'heating/enable', on_enable, COMMAND_QOS)
    deadline = time.monotonic() + 60
    while any(pub.get_subscription_count() < n for pub, n in want.items()):
        ex.spin_once(timeout_sec=0.01)
        if time.monotonic() > deadline:
            sys.exit('plant: no subscribers')
    time.sleep(0.5)   # let the reliable pairs finish matching both ways
    emit()
    while not state['done']:
        ex.spin_once(timeout_sec=0.5)
        if not state['done'] and time.monotonic() - state['sent_wall'] > 0.5:
            emit()   # a lost best-effort sample: send it again (as the plant node does)
    dt = time.perf_counter() - state['t_warm']
    print(json.dumps({'steps_per_s': (steps - warmup) / dt}), flush=True)
elif role == 'controller':
    power_pub = node.create_publisher(HeatingPower, 'heating/power', COMMAND_PUB_QOS)
    if 'states' not in drop:
        cstate_pub = node.create_publisher(ControllerState, '~/state', STATE_QOS)
    have = {'temp': None, 'applied': None}

    def answer():
        t, a = have['temp'], have['applied']
        if t is None or a is None or a != t - H_NS:
            return
        p = HeatingPower()
        set_stamp(p, t)
        p.power_w = 1.0
        power_pub.publish(p)
        if 'states' not in drop:
            cs = ControllerState()
            set_stamp(cs, t)
            cstate_pub.publish(cs)

    def on_temp(msg):
        have['temp'] = stamp_of(msg)
        answer()

    def on_applied(msg):
        new = stamp_of(msg)
        if new != have['applied']:
            have['applied'] = new
            answer()
    node.create_subscription(Temperature, 'pipe/temperature', on_temp, qos_profile_sensor_data)
    node.create_subscription(AppliedHeating, 'heating/applied', on_applied, HISTORY_QOS)
    if 'echo' not in drop:
        node.create_subscription(FrequencyCommand, 'heating/frequency', lambda m: None,
                                 LATEST_QOS)
    if 'flow' not in drop:
        node.create_subscription(FlowMeasurement, 'pipe/flow', lambda m: None, LATEST_QOS)
    if 'limiter' not in drop:
        node.create_subscription(LimiterState, 'limiter/state', lambda m: None, LATEST_QOS)
elif role == 'commander':
    freq_pub = node.create_publisher(FrequencyCommand, 'heating/frequency', COMMAND_PUB_QOS)

    def on_power(msg):
        f = FrequencyCommand()
        f.header = msg.header
        f.frequency_hz = 1.0
        freq_pub.publish(f)
    node.create_subscription(HeatingPower, 'heating/power', on_power, LATEST_QOS)
    if 'applied_commander' not in drop:
        node.create_subscription(AppliedHeating, 'heating/applied', lambda m: None, LATEST_QOS)
elif role == 'limiter':
    enable_pub = node.create_publisher(HeatingEnable, 'heating/enable', COMMAND_PUB_QOS)
    lstate_pub = node.create_publisher(LimiterState, 'limiter/state', STATE_QOS)

    def on_inputs(msg):
        e = HeatingEnable(enable=True, sequence=stamp_of(msg) // H_NS)
        e.header = msg.header
        enable_pub.publish(e)
        ls = LimiterState()
        ls.header = msg.header
        lstate_pub.publish(ls)
    node.create_subscription(LimiterInputs, 'limiter/inputs', on_inputs, COMMAND_QOS)
else:   # the runner's monitor
    node.create_subscription(PlantState, 'pipe/state', lambda m: None, STATE_READER_QOS)
    node.create_subscription(ControllerState, 'sk_controller/state', lambda m: None,
                             STATE_READER_QOS)
if role != 'plant':
    try:
        while True:
            ex.spin_once(timeout_sec=0.5)
    except BaseException:
        pass
"""

# one process of the bare Float64 ring; argv: role trips warmup (role a starts and counts)
RING = r'''
import json, sys, time
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy
from std_msgs.msg import Float64

role, trips, warmup = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
nxt = {'a': 'b', 'b': 'c', 'c': 'a'}[role]
rclpy.init()
node = rclpy.create_node('ring_' + role)
ex = SingleThreadedExecutor()
ex.add_node(node)
qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                 history=HistoryPolicy.KEEP_LAST)
pub = node.create_publisher(Float64, 'ring_' + nxt, qos)
state = {'n': 0, 't_warm': None, 'done': False}

def on_msg(msg):
    if role != 'a':
        pub.publish(msg)
        return
    state['n'] += 1
    if state['n'] == warmup:
        state['t_warm'] = time.perf_counter()
    if state['n'] > trips:
        state['done'] = True
        return
    out = Float64()
    out.data = float(state['n'])
    pub.publish(out)
node.create_subscription(Float64, 'ring_' + role, on_msg, qos)
if role == 'a':
    deadline = time.monotonic() + 60
    while pub.get_subscription_count() < 1 or node.count_publishers('ring_a') < 1:
        ex.spin_once(timeout_sec=0.01)
        if time.monotonic() > deadline:
            sys.exit('ring a: the ring did not close')
    time.sleep(0.5)   # let every reliable pair finish matching both ways
    first = Float64()
    pub.publish(first)
    last = (time.monotonic(), 0)
    while not state['done']:
        ex.spin_once(timeout_sec=0.5)
        if state['n'] == last[1] and time.monotonic() - last[0] > 2.0:
            pub.publish(Float64())   # the first sample was sent before a hop matched
        if state['n'] != last[1]:
            last = (time.monotonic(), state['n'])
    dt = time.perf_counter() - state['t_warm']
    print(json.dumps({'trips_per_s': (trips - warmup) / dt}), flush=True)
else:
    try:
        while True:
            ex.spin_once(timeout_sec=0.5)
    except BaseException:
        pass
'''


def env_for(domain):
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=str(domain))
    env.setdefault('FASTDDS_BUILTIN_TRANSPORTS', 'UDPv4')
    return env


def three_processes(domain, program, helpers, leader, args, key):
    """Run ``program`` as two ``helpers`` roles in the background and the ``leader``
    role to its end; the ``key`` of the leader's last JSON line."""
    env = env_for(domain)
    others = [subprocess.Popen([sys.executable, '-c', program, role, *args], env=env,
                               stdout=subprocess.DEVNULL) for role in helpers]
    try:
        lead = subprocess.run([sys.executable, '-c', program, leader, *args], env=env,
                              capture_output=True, text=True, timeout=300)
        if lead.returncode != 0:
            raise RuntimeError(f'{leader} failed: {lead.stderr[-1500:]}')
        return json.loads(lead.stdout.strip().splitlines()[-1])[key]
    finally:
        for p in others:
            p.terminate()
        for p in others:
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()




#: the skeleton's message groups, each of which an ablation leaves out: what it carries
#: per step beyond the ping-pong's four messages
SKELETON_GROUPS = {
    'clock': '/clock to the controller and the commander (their sim-time clocks)',
    'states': '/pipe/state and ~/state to the runner\'s monitor (a fifth process)',
    'limiter': 'the limiter: its readings, enable beat (the plant steps on it) and state',
    'flow': '/pipe/flow to the controller',
    'echo': "the commander's /heating/frequency echo to the controller",
    'applied_commander': '/heating/applied to the commander',
}


def skeleton(domain, drop=(), kind='sample'):
    """Steps per wall second of the skeleton graph (the graph's processes, messages and
    QoS, no computation; after WARMUP steps), without the message groups in ``drop``, its
    nodes on the executor ``kind`` (:func:`skintrace_infra.executor.make_executor`)."""
    roles = ['controller', 'commander'] + (['limiter'] if 'limiter' not in drop else []) \
        + (['monitor'] if 'states' not in drop else [])
    return three_processes(domain, SKELETON, tuple(roles), 'plant',
                           (kind, str(STEPS), str(WARMUP), ','.join(drop)), 'steps_per_s')


def pingpong(domain, kind):
    """Steps per wall second of the bare three-process loop: the skeleton without every
    group, the loop's four messages alone (after WARMUP steps)."""
    return skeleton(domain, tuple(SKELETON_GROUPS), kind)


def ring(domain):
    """Trips per wall second of the bare three-process Float64 ring (after WARMUP)."""
    return three_processes(domain, RING, ('b', 'c'), 'a', (str(RING_TRIPS), str(WARMUP)),
                           'trips_per_s')


def up(domain, container=False, extra=()):
    """``loop_steps_per_s`` of ``./skintrace up --duration-s 20000 --json`` (with
    ``--container``: the three nodes in one process; ``extra``: more arguments)."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [SKINTRACE, 'up', '--json', '--duration-s', str(STEPS * 10.0), '--log-dir', tmp]
        cmd += (['--container'] if container else []) + list(extra)
        res = subprocess.run(cmd, env=env_for(domain), capture_output=True, text=True,
                             timeout=600, cwd=TOP)
    if res.returncode != 0:
        raise RuntimeError(f'up: exit {res.returncode}\n{res.stderr[-1500:]}')
    s = json.loads(res.stdout.strip().splitlines()[-1])
    if s['steps'] != STEPS:
        raise RuntimeError(f'up ran {s["steps"]} steps, not {STEPS}')
    return s['loop_steps_per_s']


#: the node executables of the paper launch, by the label the cost split gives them
NODE_EXECUTABLES = {'pipe_plant': 'plant', 'ladrc_controller': 'controller',
                    'frequency_commander': 'commander', 'temperature_limiter': 'limiter'}
#: steps of the two runs whose difference the cost split is taken over
SPLIT_STEPS = (2000, 12000)


def _cpu_s(pid):
    """User + system CPU time of process ``pid`` [s] (None once it has gone)."""
    try:
        with open(f'/proc/{pid}/stat') as fh:
            fields = fh.read().rsplit(')', 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')
    except (OSError, IndexError, ValueError):
        return None


def _label(pid):
    """The node label of process ``pid`` (None: not one of NODE_EXECUTABLES)."""
    try:
        with open(f'/proc/{pid}/cmdline', 'rb') as fh:
            argv = fh.read().split(b'\0')
    except OSError:
        return None
    for arg in argv:
        name = os.path.basename(arg.decode(errors='replace'))
        if name in NODE_EXECUTABLES:
            return NODE_EXECUTABLES[name]
    return None


def _descendants(pid):
    kids = {}
    for d in os.listdir('/proc'):
        if d.isdigit():
            try:
                with open(f'/proc/{d}/stat') as fh:
                    ppid = int(fh.read().rsplit(')', 1)[1].split()[1])
                kids.setdefault(ppid, []).append(int(d))
            except (OSError, IndexError, ValueError):
                pass
    out, todo = [], [pid]
    while todo:
        for k in kids.get(todo.pop(), []):
            out.append(k)
            todo.append(k)
    return out


def up_cpu(domain, steps):
    """One ``up`` run of ``steps`` samples: ({label: CPU s}, its JSON summary); the runner
    (``up`` itself, its monitor included) is 'runner'. Each process is read every 0.1 s
    until it exits (its last reading is kept)."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [SKINTRACE, 'up', '--json', '--duration-s', str(steps * 10.0), '--log-dir', tmp]
        proc = subprocess.Popen(cmd, env=env_for(domain), stdout=subprocess.PIPE,
                                stderr=subprocess.DEVNULL, text=True, cwd=TOP)
        last, labels = {}, {proc.pid: 'runner'}
        while proc.poll() is None:
            for pid in [proc.pid] + _descendants(proc.pid):
                if pid not in labels:
                    labels[pid] = _label(pid)
                cpu = _cpu_s(pid)
                if cpu is not None and labels[pid] is not None:
                    last[pid] = cpu
            time.sleep(0.1)
        out = proc.stdout.read()
    if proc.returncode != 0:
        raise RuntimeError(f'up: exit {proc.returncode}')
    summary = json.loads(out.strip().splitlines()[-1])
    by_label = {}
    for pid, cpu in last.items():
        by_label[labels[pid]] = by_label.get(labels[pid], 0.0) + cpu
    return by_label, summary


def cost_split(domain_a, domain_b):
    """Each process's CPU per step [ms] and the wall time per step [ms] of the loop."""
    (cpu_a, _), (cpu_b, sum_b) = (up_cpu(d, n) for d, n in zip((domain_a, domain_b),
                                                               SPLIT_STEPS))
    dn = SPLIT_STEPS[1] - SPLIT_STEPS[0]
    per_step = {k: 1e3 * (cpu_b.get(k, 0.0) - cpu_a.get(k, 0.0)) / dn
                for k in sorted(set(cpu_a) | set(cpu_b))}
    return {'cpu_ms_per_step': per_step, 'cpu_ms_per_step_total': sum(per_step.values()),
            'wall_ms_per_step': 1e3 / sum_b['loop_steps_per_s']}


def split_section(split, m):
    """The markdown of the cost split (``m``: the medians, for the limiter's cost)."""
    wall = split['wall_ms_per_step']
    rows = ''.join(f'| {k} | {v:.2f} | {v / wall:.0%} |\n'
                   for k, v in split['cpu_ms_per_step'].items())
    total = split['cpu_ms_per_step_total']
    ncpu = os.cpu_count()
    limiter_ms = 1e3 / m['up'] - 1e3 / m['up_no_limiter']
    return f'''

Where a step's time goes (`up`: each process's CPU time over {SPLIT_STEPS[1]} steps less
that over {SPLIT_STEPS[0]}, per step; wall time per step {wall:.2f} ms in the longer run):

| process | CPU per step [ms] | share of the wall time per step |
| --- | --- | --- |
{rows}| all | {total:.2f} | {total / wall:.0%} ({ncpu} CPUs: {100 * ncpu}% is every CPU busy) |

Without the limiter a step takes {1e3 / m["up_no_limiter"]:.2f} ms against
{1e3 / m["up"]:.2f} ms with it (medians above): its process and its two messages a step
cost {limiter_ms:.2f} ms of wall time per step.'''


def skeleton_section(m, runs):
    """The markdown of the skeleton graph and its ablations (``m``: the medians)."""
    full = m['skeleton']
    extra_ms = 1e3 / m['up'] - 1e3 / full
    pace = ("the messages, not the nodes' computation, set the pace" if full <= 1.15 * m['up']
            else f"the nodes' computation and supervision cost {extra_ms:.2f} ms a step beyond "
                 "the messages")
    rows = ''.join(
        f'| {what} | {m[f"skeleton_no_{g}"]:.0f} | {runs(f"skeleton_no_{g}")} | '
        f'{1e3 / full - 1e3 / m[f"skeleton_no_{g}"]:.2f} |\n'
        for g, what in SKELETON_GROUPS.items())
    return f'''

The skeleton graph: the graph's processes (plant, controller, commander, limiter, the
runner's monitor), every message `up` carries a step with its type, QoS and subscribers
(14 deliveries a step against the ring's 3 and the ping-pong's 4), the sim-time clocks,
the plant stepping on the command and the enable beat; no computation, no diagnostics.
It runs at {full:.0f} steps/s (runs {runs("skeleton")}), {full / m["up"]:.2f}x `up`:
{pace}. Each row leaves one group of
messages out; the last column is what that group costs a step (the skeleton's wall time
per step less the ablation's; the groups overlap on 2 CPUs, so the column does not add up
to the difference to the ping-pong, {1e3 / full - 1e3 / m["pingpong_sample"]:.2f} ms).

| left out of the skeleton | median [steps/s] | runs | cost of the group [ms per step] |
| --- | --- | --- | --- |
{rows}'''


def in_process():
    """Steps per second of closed_loop.simulate on the same scenario (no ROS)."""
    from skintrace_control.closed_loop import build, simulate
    from skintrace_control.supervision import SupervisionConfig
    from skintrace_plant.presets import get_preset
    from skintrace_plant.simulator import PlantConfig
    pc = PlantConfig(preset='paper', sample_period_s=10.0, flow_velocity_m_s=0.5,
                     disturbance='input', f_max_hz=300.0)
    ctl, cmd = build('ladrc', 'robust', pc)
    t0 = time.perf_counter()
    tr = simulate(pc, ctl, cmd, 80.0, STEPS * 10.0, preset=get_preset('paper'),
                  supervision=SupervisionConfig(sample_period_s=10.0))
    dt = time.perf_counter() - t0
    assert len(tr.time_s) == STEPS
    return STEPS / dt


def main(argv):
    if '-h' in argv or '--help' in argv:
        print(__doc__)
        return 0
    repeats = int(argv[argv.index('--repeats') + 1]) if '--repeats' in argv else REPEATS
    subprocess.run([SKINTRACE, '--help'], capture_output=True, cwd=TOP, check=True)
    from skintrace_infra.ros_domains import domain_range   # SKINTRACE_TEST_DOMAINS, as the tests
    lo, n = domain_range()
    if n < 3:
        raise SystemExit('bench_lockstep needs 3 domains (SKINTRACE_TEST_DOMAINS)')
    items = {k: [] for k in ('ring', 'up', 'up_container', 'pingpong_sample', 'pingpong_rclpy',
                             'in_process', 'up_no_limiter', 'skeleton')
             + tuple(f'skeleton_no_{g}' for g in SKELETON_GROUPS)}
    load = []
    domains = iter(lo + i % n for i in range(10 ** 6))   # a fresh domain for every run
    for r in range(repeats):
        load.append(os.getloadavg()[0])
        # the floor alternates with what is measured against it
        items['ring'].append(ring(next(domains)))
        items['up'].append(up(next(domains)))
        items['ring'].append(ring(next(domains)))
        items['up_container'].append(up(next(domains), container=True))
        items['pingpong_sample'].append(pingpong(next(domains), 'sample'))
        items['pingpong_rclpy'].append(pingpong(next(domains), 'single_threaded'))
        items['in_process'].append(in_process())
        items['up_no_limiter'].append(up(next(domains), extra=('--arg', 'limiter:=false')))
        items['skeleton'].append(skeleton(next(domains)))
        for g in SKELETON_GROUPS:
            items[f'skeleton_no_{g}'].append(skeleton(next(domains), (g,)))
    split = cost_split(next(domains), next(domains))
    m = {k: statistics.median(v) for k, v in items.items()}
    floor = m['ring']
    ratio_up, ratio_container = m['up'] / floor, m['up_container'] / floor
    targets = {'up >= 0.8x ring': ratio_up >= 0.8,
               'up --container >= 1.0x ring': ratio_container >= 1.0}
    verdict = lambda key: 'met' if targets[key] else 'MISSED'  # noqa: E731
    runs = lambda k: ', '.join(f'{x:.0f}' for x in items[k])  # noqa: E731
    section = f'''{HEADING}

One circuit, the paper scenario, {STEPS} samples per run; {repeats} interleaved rounds in
one run (the ring twice a round, before `up` and before `up --container`), medians [steps
or trips per wall second]; the 1-minute load average at the start of each round was
{", ".join(f"{x:.1f}" for x in load)} on {os.cpu_count()} CPUs.

| item | median [1/s] | runs | ratio to the ring | target |
| --- | --- | --- | --- | --- |
| floor: three bare rclpy processes, one `std_msgs/Float64` round a ring, reliable, keep-last 10, SingleThreadedExecutor | {floor:.0f} | {runs("ring")} | 1 | |
| `./skintrace up --duration-s 20000 --json`: `loop_steps_per_s` | {m["up"]:.0f} | {runs("up")} | {ratio_up:.2f} | >= 0.8: {verdict("up >= 0.8x ring")} |
| the same with `--container` (the three nodes in one process) | {m["up_container"]:.0f} | {runs("up_container")} | {ratio_container:.2f} | >= 1.0: {verdict("up --container >= 1.0x ring")} |
| bare ping-pong, the loop's four messages, types and QoS, SampleExecutor | {m["pingpong_sample"]:.0f} | {runs("pingpong_sample")} | {m["pingpong_sample"] / floor:.2f} | |
| the same ping-pong with rclpy's SingleThreadedExecutor | {m["pingpong_rclpy"]:.0f} | {runs("pingpong_rclpy")} | {m["pingpong_rclpy"] / floor:.2f} | |
| in-process `closed_loop.simulate` (no ROS) | {m["in_process"]:.0f} | {runs("in_process")} | {m["in_process"] / floor:.1f} | |
| `up --arg limiter:=false` (without the independent limiter's process and its enable beat) | {m["up_no_limiter"]:.0f} | {runs("up_no_limiter")} | {m["up_no_limiter"] / floor:.2f} | |

A ring trip is three hops of one small message. A lockstep step of the ping-pong is
four messages on the loop's critical path (temperature and the applied report plant ->
controller, power controller -> commander, frequency commander -> plant) with the
loop's types and QoS; `up` also carries what the graph has besides: /clock and the
sim-time clocks of the controller and the commander, /pipe/state and ~/state (read by
the runner's monitor, a fourth process, for the summary), the frequency echo to the
controller, the applied report to the commander, the supervision and the controller's
computation, and the independent limiter's readings and enable beat.''' + split_section(split, m) \
        + skeleton_section(m, runs)
    print(section)
    print(json.dumps({'median_per_s': m, 'runs_per_s': items, 'cost_split': split,
                      'ratio_up_to_ring': ratio_up, 'ratio_container_to_ring': ratio_container,
                      'load_average_1min': load, 'targets_met': targets}))
    return 0 if all(targets.values()) else 1

if __name__ == '__main__':
    import benchlib
    sys.exit(benchlib.run(main, sys.argv[1:]))
