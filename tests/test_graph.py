"""The ROS 2 graph end to end, launch_testing style: the nodes of
paper.launch.yaml as separate processes, readiness by discovery (deadlines,
no fixed sleeps), active checks while it runs, post-shutdown checks.

Every test runs twice: with one process per node (the reference) and with every
node in one ``node_container`` process (``skintrace up --container``)."""

import csv
import json

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')

from skintrace_bringup.containerize import containerize  # noqa: E402
from skintrace_bringup.graph import ParamClient, circuit_expectations  # noqa: E402
from skintrace_bringup.graph_session import GraphSession  # noqa: E402
from skintrace_bringup.launch_file import load, resolve_launch_path  # noqa: E402
from skintrace_control.closed_loop import build, simulate  # noqa: E402
from skintrace_msgs.msg import PlantState  # noqa: E402
from skintrace_bringup.graph import STATE_READER_QOS as STATE_QOS  # noqa: E402  (every sample)
from skintrace_bringup.scenario import load_scenario  # noqa: E402

from rosgraph import fresh_domain_id, ros_env, run_cli, wait_for  # noqa: E402


pytestmark = [pytest.mark.ros, pytest.mark.graph]

#: how the nodes run: one process each (the reference), or all in the node container
MODES = ['processes', 'container']


@pytest.mark.parametrize('mode', MODES)
def test_lockstep_up_reproduces_simulate(tmp_path, mode):
    """A lockstep ROS run equals `skintrace simulate` of the same configuration
    to 1e-9 C at every sample (config/paper.yaml: paper plant, D(z) at the input,
    LADRC robust, 80 C, 2000 s)."""
    env = ros_env(fresh_domain_id())
    out_csv = tmp_path / 'up.csv'
    res, _ = run_cli(['up', '--duration-s', '2000', '--json', '--csv', str(out_csv),
                   '--log-dir', str(tmp_path / 'logs')]
                  + (['--container'] if mode == 'container' else []), env)
    assert res.returncode == 0, res.stdout + res.stderr
    summary = json.loads(res.stdout.strip().splitlines()[-1])
    assert summary['ok'] and summary['steps'] == 200
    assert set(summary['exit_codes'].values()) == {0}
    assert summary['container'] == (mode == 'container')
    assert {'pipe_plant', 'ladrc_controller', 'frequency_commander'} <= set(summary['exit_codes'])
    rows = list(csv.DictReader(open(out_csv)))
    # the in-process loop of the parameter file the nodes were started with
    scenario = load_scenario(summary['config'])
    assert (scenario.plant.disturbance, scenario.controller_type, scenario.tuning,
            scenario.setpoint_c) == ('input', 'ladrc', 'robust', 80.0)
    ref = scenario.simulate(2000.0)
    assert len(rows) == len(ref)
    meas = np.array([float(r['measured_c']) for r in rows])
    true = np.array([float(r['true_c']) for r in rows])
    freq = np.array([float(r['frequency_hz']) for r in rows])
    np.testing.assert_allclose(meas, ref.measured_c, rtol=0, atol=1e-9)
    np.testing.assert_allclose(true, ref.true_c, rtol=0, atol=1e-9)
    np.testing.assert_allclose(freq, ref.frequency_hz, rtol=0, atol=1e-9)
    # the loop reaches 80 C within 2 %
    assert abs(summary['final_temperature_c'] - 80.0) <= 0.02 * 80.0
    assert summary['final_temperature_c'] == pytest.approx(ref.true_c[-1], abs=1e-9)


@pytest.fixture(params=MODES)
def running_graph(tmp_path, request):
    """paper.launch.yaml, run until stopped, as processes or in the node container,
    in real time at 20x (a sample every 0.5 s: lockstep, a loop run until stopped steps
    as fast as the CPU allows and takes the CPU the CLI calls need; the lockstep graph is
    test_lockstep_up_reproduces_simulate's; not 50x: under a full run's load the
    commander's 0.3 s watchdog fires between late answers, tuning.launch.py tripped);
    yields (node, executor, states, group, env)."""
    did = fresh_domain_id()
    env = ros_env(did)
    specs, _ = load(resolve_launch_path('paper.launch.yaml'),
                    {'duration_s': '0.0', 'start_paused': 'true', 'mode': 'realtime',
                     'real_time_factor': '20.0'})
    container = None
    if request.param == 'container':
        specs, container = containerize(specs, str(tmp_path / 'logs'))
    expect = circuit_expectations(recording=False)
    expect['pipe/state'] = (1, 1)      # this test's reader (the session counts its own)
    session = GraphSession(specs, [{'namespace': '', 'recording': False}],
                           str(tmp_path / 'logs'), env=env, domain_id=did, container=container,
                           expectations=expect, respawn_ok=False)
    states = {}
    with session:
        node, ex = session.monitor.node, session.monitor.ex
        node.create_subscription(PlantState, '/pipe/state',
                                 lambda m: states.__setitem__(m.step, m), STATE_QOS)
        session.wait_ready(60.0)        # any node that dies meanwhile fails the fixture
        yield node, ex, states, session.group, env
    # post-shutdown: every process (every node in the container) exited cleanly on SIGINT
    codes = session.codes
    assert set(codes.values()) == {0}, (codes, [session.group.tail(p) for p in session.group.procs])


def test_parameters_set_and_reject_while_running(running_graph):
    node, ex, states, group, env = running_graph
    spin = lambda: ex.spin_once(0.02)  # noqa: E731
    plant = ParamClient(node, ex, '/pipe_plant')
    assert plant.set({'paused': False}) == {'paused': (True, '')}
    wait_for(lambda: len(states) > 30, 30.0, spin=spin, what='30 samples')
    ctl = ParamClient(node, ex, '/ladrc_controller')
    before = ctl.get(['omega_c', 'setpoint_c', 'power_max_w', 'order'])
    # invalid values are rejected with the node's reason, and nothing changes
    for change, words in [({'omega_c': -1.0}, 'omega_c'), ({'omega_c': float('nan')}, 'finite'),
                          ({'power_max_w': 0.0}, 'power_max_w'), ({'order': 2}, 'read-only'),
                          ({'setpoint_c': 1000.0}, 'setpoint_c')]:
        (ok, reason), = ctl.set(change).values()
        assert not ok, change
        assert any(w.lower() in reason.lower() for w in (words, 'range', 'read')), (change, reason)
    assert ctl.get(list(before)) == before
    # the CLI client talks to the same services
    res, _ = run_cli(['param', 'set', '/ladrc_controller', 'omega_c', '-3'], env, 60)
    assert res.returncode == 1 and 'failed' in res.stdout.lower(), res.stdout + res.stderr
    res, _ = run_cli(['param', 'get', '/ladrc_controller', 'setpoint_c', '--json'], env, 60)
    assert res.returncode == 0 and json.loads(res.stdout)['value'] == 80.0, res.stderr
    # a valid change takes effect at the next sample: the loop follows 60 C
    res, _ = run_cli(['param', 'set', '/ladrc_controller', 'setpoint_c', '60'], env, 60)
    assert res.returncode == 0, res.stdout + res.stderr
    wait_for(lambda: abs(states[max(states)].true_temperature_c - 60.0) <= 0.02 * 60.0, 60.0,
             spin=spin, what='the loop to settle within 2 % of the new setpoint 60 C')
    assert ctl.get(['setpoint_c']) == {'setpoint_c': 60.0}
