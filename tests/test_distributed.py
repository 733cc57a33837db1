"""Distributed: the plant in one network namespace, controller and commander in
another, joined by a veth pair with addresses from 198.18.0.0/15 (the
benchmarking range), DDS discovery by static peers only (no multicast). The
link is cut for 60 s of sim time (real-time mode, 20x): both sides go to a safe
state (plant: its converter watchdog drops to 0 Hz; controller: the sensor
counts as failed, named safe mode); when the link is back the loop recovers and
settles at 80 C again. Skips with a reason where namespaces are not available.

Discovery: every process keeps ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and
gets ROS_STATIC_PEERS = the other namespace's address (LOCALHOST with static
peers discovers those peers by unicast, and nothing by multicast). The
namespaces have no route anywhere but to each other.
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from rosgraph import executable, fresh_domain_id, ros_args

pytestmark = [pytest.mark.ros, pytest.mark.graph, pytest.mark.slow]
TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), '..'))
CONFIG = os.path.join(TOP, 'config', 'paper.yaml')

OBSERVER = textwrap.dedent('''
    import json, sys, rclpy
    from rclpy.executors import SingleThreadedExecutor
    from skintrace_msgs.msg import PlantState, ControllerState
    from skintrace_bringup.graph import STATE_READER_QOS as STATE_QOS
    rclpy.init()
    node = rclpy.create_node('observer_' + sys.argv[1])
    out = open(sys.argv[2], 'w', buffering=1)
    if sys.argv[1] == 'plant':
        node.create_subscription(PlantState, '/pipe/state', lambda m: out.write(json.dumps(
            {'k': m.step, 't': m.true_temperature_c, 'f': m.frequency_hz,
             'timeout': m.command_timeout}) + '\\n'), STATE_QOS)
    else:
        node.create_subscription(ControllerState, '/ladrc_controller/state', lambda m: out.write(
            json.dumps({'s': m.header.stamp.sec, 'mode': m.mode,
                        'sensor': m.alarm_sensor_failure}) + '\\n'), STATE_QOS)
    ex = SingleThreadedExecutor(); ex.add_node(node)
    try:
        ex.spin()
    except BaseException:
        pass
    ''')


def sh(*cmd):
    return subprocess.run(cmd, capture_output=True, text=True)


@pytest.fixture
def netns():
    if shutil.which('ip') is None:
        pytest.skip('iproute2 (ip) is not installed')
    n = os.getpid() % 10000
    a, b, va, vb = f'sta{n}', f'stb{n}', f'sta{n}v', f'stb{n}v'
    ok = sh('ip', 'netns', 'add', a)
    if ok.returncode != 0:
        pytest.skip(f'network namespaces not available here: {ok.stderr.strip()}')
    try:
        sh('ip', 'netns', 'add', b)
        for cmd in (['ip', 'link', 'add', va, 'type', 'veth', 'peer', 'name', vb],
                    ['ip', 'link', 'set', va, 'netns', a], ['ip', 'link', 'set', vb, 'netns', b],
                    ['ip', '-n', a, 'addr', 'add', '198.18.0.1/30', 'dev', va],
                    ['ip', '-n', b, 'addr', 'add', '198.18.0.2/30', 'dev', vb],
                    ['ip', '-n', a, 'link', 'set', va, 'up'], ['ip', '-n', b, 'link', 'set', vb, 'up'],
                    ['ip', '-n', a, 'link', 'set', 'lo', 'up'], ['ip', '-n', b, 'link', 'set', 'lo', 'up']):
            res = sh(*cmd)
            if res.returncode != 0:
                pytest.skip(f'cannot set up the veth pair: {" ".join(cmd)}: {res.stderr.strip()}')
        yield a, b, va
    finally:
        sh('ip', 'netns', 'del', a)
        sh('ip', 'netns', 'del', b)


PEER = {'a': '198.18.0.2', 'b': '198.18.0.1'}
#: One domain for the two namespaces, from the harness's one allocator.
DOMAIN_ID = fresh_domain_id()


def ns_env(side):
    env = dict(os.environ)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['ROS_STATIC_PEERS'] = PEER[side]
    env['ROS_DOMAIN_ID'] = str(DOMAIN_ID)   # both sides of the veth pair on one domain
    env['PYTHONUNBUFFERED'] = '1'
    return env


def start(ns, cmd, log):
    side = 'a' if ns.startswith('sta') else 'b'
    return subprocess.Popen(['ip', 'netns', 'exec', ns] + cmd, env=ns_env(side), stdout=log,
                            stderr=subprocess.STDOUT, start_new_session=True)


def read(path):
    try:
        with open(path) as fh:
            return [json.loads(x) for x in fh if x.strip().endswith('}')]
    except FileNotFoundError:
        return []


def wait(pred, timeout_s, what):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if pred():
            return
        time.sleep(0.05)   # polling files written by processes in other namespaces
    raise AssertionError(f'timed out after {timeout_s:g} s waiting for {what}')


def test_cut_link_safe_both_sides_then_recover(netns, tmp_path):
    a, b, va = netns
    common = {'use_sim_time': True}
    procs = []
    logs = [open(tmp_path / f'{n}.log', 'wb') for n in ('plant', 'ctl', 'cmd', 'obs_a', 'obs_b')]
    plant_obs, ctl_obs = tmp_path / 'plant.jsonl', tmp_path / 'ctl.jsonl'
    try:
        procs.append(start(a, [executable('skintrace_plant', 'pipe_plant'), '--ros-args',
                               '--params-file', CONFIG] + ros_args({
                                   'mode': 'realtime', 'real_time_factor': 20.0,
                                   'duration_s': 0.0})[1:], logs[0]))
        procs.append(start(b, [executable('skintrace_control', 'ladrc_controller'), '--ros-args',
                               '--params-file', CONFIG] + ros_args({
                                   'stale_wall_s': 1.0, **common})[1:], logs[1]))
        procs.append(start(b, [executable('skintrace_control', 'frequency_commander'),
                               '--ros-args', '--params-file', CONFIG], logs[2]))
        procs.append(start(a, [sys.executable, '-c', OBSERVER, 'plant', str(plant_obs)], logs[3]))
        procs.append(start(b, [sys.executable, '-c', OBSERVER, 'ctl', str(ctl_obs)], logs[4]))
        near = lambda rows: rows and abs(rows[-1]['t'] - 80.0) <= 1.6  # noqa: E731
        wait(lambda: near(read(plant_obs)), 120.0, 'the loop across the namespaces to reach 80 C')
        k_cut = read(plant_obs)[-1]['k']
        assert sh('ip', '-n', a, 'link', 'set', va, 'down').returncode == 0
        wait(lambda: read(plant_obs)[-1]['k'] >= k_cut + 6, 30.0, '60 s of sim time cut off')
        rows = read(plant_obs)
        cut = [r for r in rows if r['k'] > k_cut + 3]
        assert cut and all(r['f'] == 0.0 and r['timeout'] for r in cut), cut   # plant: safe
        wait(lambda: any(r['mode'] == 'safe_hold' and r['sensor'] for r in read(ctl_obs)), 10.0,
             'the controller to enter its safe mode')
        assert sh('ip', '-n', a, 'link', 'set', va, 'up').returncode == 0
        k_back = read(plant_obs)[-1]['k']
        wait(lambda: read(plant_obs)[-1]['k'] > k_back + 20 and near(read(plant_obs)), 120.0,
             'the loop to recover and settle at 80 C again')
        assert read(ctl_obs)[-1]['mode'] == 'run'
        # the restart knows the gap from the converter's reports (without them: 132 C
        # and a trip; restarted at once with that history: +2.5 K, the ESO half-answered
        # the dip) and bridges it with the power before it until the dip has shown
        # (test_supervised_loop::test_R4_restart_expects_a_heater_gap...: +0.0 K in-process).
        # The target: never above the setpoint + 2 K
        peak = max(r['t'] for r in read(plant_obs) if r['k'] > k_cut)
        print(f'link cut: peak {peak:.3f} C')
        assert peak <= 82.0, peak
        assert not any(r['mode'] == 'tripped' for r in read(ctl_obs))
    finally:
        for p in procs:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGINT)
        for p in procs:
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
        for log in logs:
            log.close()
