"""A shutdown, a hold and a restart of the `pipeline` plant through the ROS graph.

The plant reads the announced flow from a scenario file (zero flow for 15 h)
and publishes it on /pipe/flow; the operating mode is switched live with
`./skintrace param set` (the last switch with `ros2 param set` where the
upstream tools are installed) while the lockstep plant is paused. Afterwards the
in-process loop with the mode switches at the samples the controller
reported them reproduces the graph's trajectory to 1e-9 C, and the run is
judged by the shutdown targets: the coldest point never below protection +
margin, less energy than holding 80 C through the same shutdown, the
no-touch time within 10 % of the model run with the heating off.
"""

import json
import os
import subprocess

import numpy as np
import pytest
import yaml

rclpy = pytest.importorskip('rclpy')

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from skintrace_bringup.graph import STATE_READER_QOS, ParamClient, circuit_expectations  # noqa: E402
from skintrace_bringup.graph import graph_ready  # noqa: E402
from skintrace_bringup.launch_file import load, resolve_launch_path  # noqa: E402
from skintrace_bringup.runner import ProcessGroup  # noqa: E402
from skintrace_msgs.msg import ControllerState, FlowMeasurement, PlantState  # noqa: E402

from realtools import missing, tool_env  # noqa: E402
from rosgraph import fresh_domain_id, ros_env, run_cli, wait_for  # noqa: E402

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), '..'))
SKINTRACE = os.path.join(TOP, 'skintrace')
pytestmark = [pytest.mark.ros, pytest.mark.graph]

H_S = 60.0                 # the line's hours in few samples
DURATION_S = 64800.0       # 18 h, 1080 samples
#: (sample index to pause at, mode switched to): 1 h, 12 h, 16 h
SWITCHES = ((60, 'shutdown_hold'), (720, 'preheat'), (960, 'maintain'))


def _files(tmp_path):
    with open(os.path.join(TOP, 'config', 'scenarios', 'shutdown.yaml'), encoding='utf-8') as fh:
        doc = yaml.safe_load(fh)
    sc = doc['scenario']
    sc['sample_period_s'] = H_S
    sc['operating_modes'] = [[0, 'maintain']]          # switched live instead
    sc['sensors'] = ['outlet']                         # the one /pipe/temperature carries
    scen = tmp_path / 'shutdown_live.yaml'
    scen.write_text(yaml.safe_dump(doc))
    params = {
        '/**/pipe_plant': {'ros__parameters': {
            'preset': 'pipeline', 'sample_period_s': H_S, 'scenario': str(scen),
            'f_max_hz': 300.0, 'mode': 'lockstep', 'command_timeout_s': 5.0,
            'republish_period_s': 0.5}},
        '/**/ladrc_controller': {'ros__parameters': {
            'use_sim_time': True, 'controller_type': 'ladrc', 'tuning': 'robust',
            'plant_preset': 'pipeline', 'sample_period_s': H_S, 'f_max_hz': 300.0,
            'setpoint_c': 80.0, 'operating_mode': 'maintain', 'protection_c': 25.0,
            'margin_k': 5.0, 'hold_offset_k': 1.0, 'preheat_rate_k_per_h': 15.0}},
        '/**/frequency_commander': {'ros__parameters': {
            'use_sim_time': True, 'plant_preset': 'pipeline', 'sample_period_s': H_S,
            'f_max_hz': 300.0, 'inverse': 'model', 'slew_rate_hz_per_s': 0.0,
            'watchdog_periods': 1.5}},
    }
    cfg = tmp_path / 'pipeline.yaml'
    cfg.write_text(yaml.safe_dump(params))
    return scen, cfg


def test_shutdown_hold_restart_through_the_graph(tmp_path):
    scen, cfg = _files(tmp_path)
    did = fresh_domain_id()
    env = ros_env(did)
    specs, _ = load(resolve_launch_path('paper.launch.yaml'),
                    {'config': str(cfg), 'duration_s': str(DURATION_S), 'start_paused': 'true',
                     'mode': 'lockstep'})
    group = ProcessGroup(specs, env, str(tmp_path / 'logs')).start()
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=did)
    node = rclpy.create_node('pipeline_tester', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    states, ctl_states, flows = {}, {}, {}
    node.create_subscription(PlantState, '/pipe/state',
                             lambda m: states.__setitem__(m.step, m), STATE_READER_QOS)
    node.create_subscription(ControllerState, '/ladrc_controller/state',
                             lambda m: ctl_states.__setitem__(
                                 m.header.stamp.sec * 10**9 + m.header.stamp.nanosec, m),
                             STATE_READER_QOS)
    node.create_subscription(FlowMeasurement, '/pipe/flow',
                             lambda m: flows.__setitem__(
                                 m.header.stamp.sec * 10**9 + m.header.stamp.nanosec, m),
                             STATE_READER_QOS)
    spin = lambda: ex.spin_once(0.02)  # noqa: E731
    try:
        expect = circuit_expectations(recording=False)
        expect.update({'pipe/state': (1, 1), 'ladrc_controller/state': (1, 1),
                       'pipe/flow': (1, 2)})

        def ready():
            dead = group.poll()
            assert not dead, [(p.spec.label, p.returncode, group.tail(p)) for p in dead]
            return graph_ready(node, expect)
        wait_for(ready, 60.0, spin=spin, what='the pipeline graph to be discovered')
        plant = ParamClient(node, ex, '/pipe_plant')
        assert plant.set({'paused': False}) == {'paused': (True, '')}
        for i, (step, mode) in enumerate(SWITCHES):
            wait_for(lambda: len(states) and max(states) >= step, 120.0, spin=spin,
                     what=f'sample {step}')
            plant.set({'paused': True})
            cmd = [SKINTRACE, 'param', 'set']
            cenv = env
            if i == len(SWITCHES) - 1 and missing() is None:
                # the upstream client, where it is installed, for the last switch
                # (its own discovery waits --timeout s for the node, 1 s by default: too
                # short under the suite's load)
                cmd, cenv = (['ros2', 'param', 'set', '--no-daemon', '--timeout', '30'],
                             tool_env(env, tmp_path / 'ros2'))
            res = subprocess.run(cmd + ['/ladrc_controller', 'operating_mode', mode], env=cenv,
                                 capture_output=True, text=True, timeout=60, cwd=TOP)
            assert res.returncode == 0, res.stdout + res.stderr
            plant.set({'paused': False})
        # a bad mode is refused with the reason, and the mode stays
        res = subprocess.run([SKINTRACE, 'param', 'set', '/ladrc_controller', 'operating_mode',
                              'defrost'], env=env, capture_output=True, text=True, timeout=60,
                             cwd=TOP)
        assert res.returncode == 1, res.stdout + res.stderr
        n = int(round(DURATION_S / H_S))
        wait_for(lambda: len(states) >= n, 240.0, spin=spin, what=f'all {n} samples')
        wait_for(lambda: len(ctl_states) >= n and len(flows) >= n, 30.0, spin=spin,
                 what='every controller state and flow sample')
    finally:
        codes = group.stop()
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    assert set(codes.values()) == {0}, (codes, [group.tail(p) for p in group.procs])

    h_ns = int(H_S * 1e9)
    stamps = sorted(ctl_states)[:n]
    modes = [ctl_states[s].operating_mode for s in stamps]
    schedule = [(stamps[0] * 1e-9, modes[0])] + [
        (stamps[k] * 1e-9, modes[k]) for k in range(1, len(modes)) if modes[k] != modes[k - 1]]
    assert [m for _, m in schedule] == ['maintain', 'shutdown_hold', 'preheat', 'maintain']
    # the flow meter: stamped with the samples, zero through the hold
    assert sorted(flows)[:n] == [k * h_ns for k in range(n)]
    assert flows[int(30000 / H_S) * h_ns].velocity_m_s == 0.0
    assert flows[0].velocity_m_s == 0.5 and ctl_states[stamps[-1]].flow_velocity_m_s == 0.5

    # the same loop in process, the modes switched where the controller reported them
    from skintrace_control.closed_loop import build
    from skintrace_control.operating_scenario import load_scenario
    from skintrace_control.scenario_run import plant_config_for, run_scenario
    from skintrace_control.supervision import SupervisionConfig
    from skintrace_plant.presets import get_preset
    from skintrace_plant.simulator import PlantConfig
    sc = load_scenario(str(scen))
    live = sc.__class__(**{**{f: getattr(sc, f) for f in sc.__dataclass_fields__},
                           'operating_modes': tuple(schedule)})
    pre = get_preset('pipeline')
    pc = plant_config_for(live, PlantConfig())
    ctl, cmd = build('ladrc', 'robust', pc, preset=pre)
    sup = SupervisionConfig(sample_period_s=H_S)
    ref, summary = run_scenario(live, ctl, cmd, pc, pre, supervision=sup)
    true = np.array([states[k].true_temperature_c for k in range(n)])
    np.testing.assert_allclose(true, ref.true_c, rtol=0, atol=1e-9)
    got_ntt = np.array([ctl_states[s].no_touch_time_s for s in stamps])
    np.testing.assert_allclose(got_ntt, ref.operating['no_touch_time_s'], rtol=0, atol=1e-6)

    # the targets of the shutdown
    t = np.arange(n) * H_S
    coldest = np.array([ctl_states[s].coldest_c for s in stamps])
    assert coldest[t >= 3600.0].min() >= 25.0 + 5.0
    assert not any(ctl_states[s].alarm_low_temperature or ctl_states[s].alarm_high_temperature
                   for s in stamps)
    assert any(ctl_states[s].preheat_ready for s in stamps)
    assert np.all(np.abs(true[t >= 60000.0] - 80.0) < 2.0)
    k0 = int(summary['zero_flow_at_s'] / H_S)
    assert ctl_states[stamps[k0]].no_touch_time_s == pytest.approx(
        summary['no_touch_time_model_s'], rel=0.10)
    energy_kwh = sum(states[k].applied_power_w for k in range(n)) * H_S / 3.6e6
    ctl2, cmd2 = build('ladrc', 'robust', pc, preset=pre)
    held, _ = run_scenario(live, ctl2, cmd2, pc, pre, supervision=sup, mode_override='maintain')
    held_kwh = float(np.sum(held.applied_power_w)) * H_S / 3.6e6
    assert energy_kwh < 0.8 * held_kwh
    print(json.dumps({'energy_kwh': energy_kwh, 'energy_maintain_kwh': held_kwh,
                      'coldest_min_c': float(coldest[t >= 3600.0].min()),
                      'no_touch_time_s': ctl_states[stamps[k0]].no_touch_time_s,
                      'no_touch_time_model_s': summary['no_touch_time_model_s'],
                      'schedule': schedule}))


def test_up_runs_a_scenario_from_its_flag(tmp_path):
    """``up --scenario FILE``: the scenario's plant, flow and mode switches reach the nodes
    without a parameter file of its own, and the summary's scenario keys equal
    ``simulate --scenario`` of the same file (the lockstep graph is the in-process loop).
    Two hours: the shutdown begins at 1 h, the flow is 0 from 70 min on."""
    with open(os.path.join(TOP, 'config', 'scenarios', 'shutdown.yaml'), encoding='utf-8') as fh:
        doc = yaml.safe_load(fh)
    sc = doc['scenario']
    sc.update(sample_period_s=H_S, duration_s=7200.0, sensors=['outlet'],
              operating_modes=[[0, 'maintain'], [3600, 'shutdown_hold']])
    scen = tmp_path / 'short_shutdown.yaml'
    scen.write_text(yaml.safe_dump(doc))
    env = ros_env(fresh_domain_id())
    res, up = run_cli(['up', '--scenario', str(scen), '--json',
                       '--log-dir', str(tmp_path / 'logs')], env, timeout_s=300)
    assert res.returncode == 0 and up is not None, res.stdout[-3000:] + res.stderr[-3000:]
    assert up['ok'] and up['steps'] == 120 and up['scenario'] == 'short_shutdown'
    res, sim = run_cli(['simulate', '--scenario', str(scen), '--json'], env, timeout_s=300)
    assert res.returncode == 0 and sim is not None, res.stderr[-3000:]
    assert up['protection_c'] == sim['protection_c'] == 25.0
    assert up['margin_k'] == sim['margin_k'] == 5.0
    assert up['zero_flow_at_s'] == sim['zero_flow_at_s'] == 4200.0
    assert [m['operating_mode'] for m in up['operating_modes']] == ['maintain', 'shutdown_hold']
    assert up['operating_modes'][1]['t_s'] == pytest.approx(3600.0)
    assert up['coldest_min_c'] == pytest.approx(sim['coldest_min_c'], abs=1e-6)
    assert up['coldest_min_c'] >= 25.0 + 5.0
    assert up['no_touch_time_s'] == pytest.approx(sim['no_touch_time_s'], rel=1e-6)
    assert up['no_touch_time_s'] > 3600.0
    assert up['final_temperature_c'] == pytest.approx(sim['final_temperature_c'], abs=1e-6)
    print(json.dumps({k: up[k] for k in ('coldest_min_c', 'no_touch_time_s', 'final_temperature_c',
                                         'energy_kwh', 'steps')}))
