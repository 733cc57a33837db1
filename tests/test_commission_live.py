"""Commissioning never touches a live circuit: a circuit runs at 80 C in the caller's
ROS domain through a whole `commission --apply-live /ladrc_controller`; the
experiment and the verification run in a domain of their own, the live loop stays in
its band (no alarm, no trip) until the new parameters arrive, and they arrive."""

import os
import signal
import subprocess

import pytest
import yaml

rclpy = pytest.importorskip('rclpy', reason='rclpy (ROS 2) is not installed: live-circuit '
                                            'commissioning test NOT RUN')

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from skintrace_bringup.graph import STATE_READER_QOS, ParamClient  # noqa: E402
from skintrace_msgs.msg import ControllerState, PlantState  # noqa: E402

from rosgraph import SKINTRACE, TOP, fresh_domain_id, ros_env, wait_for  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.graph, pytest.mark.slow]


def test_commission_apply_live_leaves_the_live_circuit_in_its_band(tmp_path):
    live = fresh_domain_id()
    spare = [fresh_domain_id(), fresh_domain_id()]
    env = ros_env(live)
    cenv = dict(env, SKINTRACE_ISOLATED_DOMAINS=f'{min(spare)}-{max(spare)}')
    # a first commissioning (no live circuit yet) gives the controller's structure (its
    # read-only parameters: the Smith predictor, the model reference), which a running
    # controller cannot change; the live circuit runs it with other gains
    first = subprocess.run([SKINTRACE, 'commission', '--no-baselines', '--out',
                            str(tmp_path / 'c1'), '--json'], env=cenv, cwd=TOP,
                           capture_output=True, text=True, timeout=600)
    assert first.returncode == 0, first.stderr[-3000:]
    doc = yaml.safe_load(open(tmp_path / 'c1' / 'params.yaml', encoding='utf-8'))
    ctl = doc['/**/ladrc_controller']['ros__parameters']
    ctl['omega_c'] = 0.8 * ctl['omega_c']
    plant = yaml.safe_load(open(f'{TOP}/config/paper.yaml', encoding='utf-8'))
    doc['/**/pipe_plant'] = plant['/**/pipe_plant']
    # the live circuit resumes at 80 C with the power that holds it (the paper pipe:
    # 80 K / (b1 / (1 + a1)) = 80 / (0.0023 / 0.7692) W), real time at 20x
    doc['/**/pipe_plant']['ros__parameters'].update(
        {'resume_step': 0, 'resume_temperature_c': 80.0, 'resume_power_w': 26755.0,
         'disturbance': 'none'})
    cfg = tmp_path / 'live.yaml'
    cfg.write_text(yaml.safe_dump(doc))
    up = subprocess.Popen([SKINTRACE, 'up', '--arg', f'config:={cfg}', '--duration-s', '0',
                           '--real-time-factor', '20', '--log-dir', str(tmp_path / 'live_logs'),
                           '--json'], env=env, cwd=TOP, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, start_new_session=True)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=live)
    node = rclpy.create_node('live_watcher', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    states, ctrl = [], []
    node.create_subscription(PlantState, '/pipe/state', states.append, STATE_READER_QOS)
    node.create_subscription(ControllerState, '/ladrc_controller/state', ctrl.append,
                             STATE_READER_QOS)
    spin = lambda: ex.spin_once(0.02)  # noqa: E731
    try:
        wait_for(lambda: len(ctrl) >= 5, 120.0, spin=spin, what='the live loop to run')
        before = ParamClient(node, ex, '/ladrc_controller', timeout_s=20.0).get(['omega_c'])
        proc = subprocess.Popen([SKINTRACE, 'commission', '--apply-live', '/ladrc_controller',
                                 '--no-baselines', '--out', str(tmp_path / 'c'), '--json'],
                                env=cenv, cwd=TOP, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
        wait_for(lambda: proc.poll() is not None, 600.0, spin=spin,
                 what='commission to finish')
        out, err = proc.communicate()
        assert proc.returncode == 0, (out[-2000:], err[-3000:])
        n_during = len(ctrl)
        after = ParamClient(node, ex, '/ladrc_controller', timeout_s=20.0).get(['omega_c'])
        spun = len(ctrl)
        wait_for(lambda: len(ctrl) > spun + 5, 60.0, spin=spin, what='the live loop after')
    finally:
        if up.poll() is None:
            up.send_signal(signal.SIGINT)
            try:
                up.wait(60)
            except subprocess.TimeoutExpired:
                os.killpg(up.pid, signal.SIGKILL)
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    # the live loop ran on through the commissioning, in its band, never alarmed or tripped
    assert n_during > 20, n_during
    temps = [s.true_temperature_c for s in states]
    assert 75.0 < min(temps) and max(temps) < 85.0, (min(temps), max(temps))
    assert not any(c.trip_over_temperature or c.alarm_high_temperature
                   or c.alarm_low_temperature for c in ctrl)
    assert {c.mode for c in ctrl} <= {'run', 'wait_link', 'init'}, {c.mode for c in ctrl}
    # and the commissioned gains arrived on the live controller
    import json
    summary = json.loads(out.strip().splitlines()[-1])
    assert summary['applied_live'] and 'omega_c' in summary['applied_live'], summary
    assert after['omega_c'] == pytest.approx(summary['applied_live']['omega_c'])
    assert after['omega_c'] != before['omega_c']
