"""`skintrace commission` through the graph on two generated plants.

Each run is the whole chain: the experiment graph (plant + exciter + recorder),
identification from its bag, the tuning, the verification graph (plant +
commissioned controller + commander + recorder). The plants' truth is written
here and given to the plant node only; the checks compare what came back with
it. A third run checks the bad-input path (a pipe that does not respond).
"""

import json
import os

import pytest
import yaml

from rosgraph import fresh_domain_id, ros_env, run_cli

PAPER_GAIN = 0.67 * 0.0023 / (1 - 0.2308)


def _plant(tmp_path, name, a1, d, gain_x):
    path = str(tmp_path / f'{name}.yaml')
    b1 = gain_x * PAPER_GAIN / 0.67 * (1 + a1)
    with open(path, 'w') as fh:
        yaml.safe_dump({'model': {'type': 'hammerstein', 'k0_w_per_hz2': 0.67, 'a1': a1,
                                  'b1': b1, 'd': d, 'sample_period_s': 10.0}}, fh)
    return path, b1 / (1 + a1)


@pytest.mark.graph
@pytest.mark.parametrize('name,a1,d,gain_x,dist,experiment,baselines', [
    ('slow-d3', -0.6, 3, 1.6, 'none', 'open_loop', True),
    # --no-baselines: the same chain without the PID search beside the LADRC's (half the
    # tuning's CPU; the baselines' path is the other chain's)
    ('fast-d8', -0.15, 8, 0.8, 'input', 'closed_loop', False),
])
def test_commission_chain_through_the_graph(tmp_path, name, a1, d, gain_x, dist, experiment,
                                            baselines):
    plant, gain = _plant(tmp_path, name, a1, d, gain_x)
    if dist == 'input':
        gain *= 1.5
    out = tmp_path / 'out'
    res, summary = run_cli(['commission', '--plant-model', plant, '--disturbance', dist,
                            '--noise-c', '0.3', '--seed', '2', '--experiment', experiment,
                            '--out', str(out), '--json']
                           + ([] if baselines else ['--no-baselines']),
                           ros_env(fresh_domain_id()), timeout_s=600)
    assert res.returncode == 0, res.stderr[-2000:]
    want = {'ladrc', 'pid_searched', 'pi_simc', 'pi_smith_imc'} if baselines else {'ladrc'}
    assert set(summary['baselines']) == want
    for v in summary['baselines'].values():
        assert v['objective'] > 0 and v['iae_setpoint'] > 0 and v['iae_load'] > 0
    for key in ('model', 'experiment_s', 'experiment_max_temperature_c', 'params_file',
                'verification', 'predicted', 'bag', 'wall_s'):
        assert key in summary
    m = summary['model']
    for key in ('k0_w_per_hz2', 'a1', 'b1', 'd', 'product_k0_b1', 'sample_period_s'):
        assert key in m
    for part in ('verification', 'verification_clean', 'predicted'):
        for key in ('settling_time_s', 'overshoot_pct', 'iae', 'final_temperature_c',
                    'undershoot_pct'):
            assert key in summary[part]
    assert m['d'] == d
    assert abs(m['static_gain_k_per_w'] - gain) / gain < 0.05
    assert summary['experiment_s'] <= 1500.0
    assert summary['experiment_max_temperature_c'] < 90.0
    v = summary['verification']
    floor = (d + 1) * 10.0
    assert v['settling_time_s'] is not None and v['settling_time_s'] <= 6 * floor
    assert v['overshoot_pct'] <= 10.0
    assert abs(v['final_temperature_c'] - 80.0) < 1.6
    # the same file in-process on a clean measurement, same keys, same targets
    vc = summary['verification_clean']
    assert set(v) <= set(vc) and vc['on'].startswith('true plant') and vc['noise_c'] == 0.0
    vi = summary['verification_inprocess']
    assert set(v) <= set(vi) and vi['noise_c'] == 0.3
    assert vc['settling_time_s'] is not None and vc['settling_time_s'] <= 6 * floor
    assert vc['overshoot_pct'] <= 10.0 and vc['modes'] == ['run']
    # the parameter file is the ROS 2 layout and embeds the identified model (the one of
    # model.yaml beside it), without a named tuning
    from skintrace_plant.presets import get_preset
    with open(summary['params_file']) as fh:
        doc = yaml.safe_load(fh)
    p = doc['/**/ladrc_controller']['ros__parameters']
    assert p['delay_samples'] == d and 'tuning' not in p
    assert get_preset(p['plant_preset']).to_dict() == get_preset(summary['model_file']).to_dict()
    assert (doc['/**/frequency_commander']['ros__parameters']['plant_preset']
            == p['plant_preset'])
    # the commissioned structure: the LADRC behind the model reference with its check
    assert p['reference_tau1_s'] > 0 and p['reference_check_samples'] == 2
    assert p['reference_peak_ratio'] == 2.0
    assert os.path.isdir(summary['bag'])
    # every exciter command is in the bag from the first sample on: the recorder subscribes
    # to the temperature (which the plant waits for) only once it has matched the exciter
    with open(os.path.join(summary['bag'], 'metadata.yaml')) as fh:
        meta = yaml.safe_load(fh)['rosbag2_bagfile_information']
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in meta['topics_with_message_count']}
    assert counts['/heating/frequency'] >= summary['experiment_samples'] - 1, counts


def test_commissioned_parameter_file_builds_the_model_reference(tmp_path):
    """Pure: the file the command writes (params_doc) built back the way the nodes build
    their controller (simulate's --controller-params loader) is the searched controller,
    model reference included, and it runs the same samples as the searched config."""
    import argparse
    from dataclasses import replace
    from skintrace_bringup.commission_io import params_doc
    from skintrace_bringup.cli.simulate import controller_from_params
    from skintrace_control import commission_tuning as ct
    from skintrace_plant.presets import PAPER
    from skintrace_plant.simulator import PlantConfig
    m = PAPER.model
    pmax = 0.67 * 300.0 ** 2
    cfg = ct.ladrc_from_vector([0.717, 0.937, 1.386, -1.2, -0.784, 0.436], m, 0.0, pmax)
    model_file = tmp_path / 'model.yaml'
    with open(model_file, 'w') as fh:
        yaml.safe_dump({'model': PAPER.to_dict()}, fh)
    path = tmp_path / 'params.yaml'
    with open(path, 'w') as fh:
        yaml.safe_dump(params_doc(cfg, str(model_file), 80.0, 300.0, 10.0), fh)
    ctl, _ = controller_from_params(str(path), PlantConfig(),
                                    argparse.Namespace(inverse='model', slew_hz_per_s=None))
    got = ctl.config
    for key in ('reference_tau1_s', 'reference_tau2_s', 'reference_partial_fraction',
                'reference_check_samples', 'reference_peak_ratio', 'omega_c', 'omega_o', 'b0',
                'delay_samples', 'dead_time_handling'):
        assert getattr(got, key) == pytest.approx(getattr(cfg, key)), key
    y1, _ = ct.simulate_model(ctl, m, 80.0, 60, 0.0, pmax)
    y2, _ = ct.simulate_model(ct.controller_from_config(replace(cfg, model=got.model)), m,
                              80.0, 60, 0.0, pmax)
    assert list(y1) == list(y2)


def test_commission_pipe_that_does_not_respond(tmp_path):
    plant, _ = _plant(tmp_path, 'dead', -0.3, 4, 1e-6)
    out = tmp_path / 'out'
    res, _ = run_cli(['commission', '--plant-model', plant, '--out', str(out), '--json'],
                     ros_env(fresh_domain_id()), timeout_s=300)
    assert res.returncode == 2
    err = res.stderr.strip().splitlines()[-1]
    assert 'does not respond' in err
    assert not (out / 'params.yaml').exists() and not (out / 'model.yaml').exists()
    assert (out / 'experiment_bag').is_dir()        # the bag is kept


def test_identification_refuses_an_experiment_bag_with_missing_commands(tmp_path):
    """A recorder that fell behind leaves samples without the exciter's command; the bag
    layer would hold the last one over them (an input never applied): one clear line."""
    import numpy as np
    from skintrace_bringup.bag.samples import write_bag
    from skintrace_bringup.cli import CliError
    from skintrace_bringup.commission_io import identification_samples
    t = np.arange(60) * 10.0
    f = np.where(t >= 20.0, 75.0, 0.0)
    y = 20.0 + np.cumsum(f) * 1e-3
    good, bad = str(tmp_path / 'good'), str(tmp_path / 'bad')
    write_bag(good, t, y, f, power_w=0.67 * f ** 2)
    write_bag(bad, t, y, f, power_w=0.67 * f ** 2, skip_commands=range(50, 58))
    assert identification_samples(good)['y'].size == 60
    with pytest.raises(CliError, match='lacks 8 of the exciter'):
        identification_samples(bad)


def test_commission_rejects_a_limit_below_the_setpoint(tmp_path):
    res, _ = run_cli(['commission', '--setpoint-c', '80', '--max-temperature-c', '70',
                      '--out', str(tmp_path / 'o')], ros_env(fresh_domain_id()), timeout_s=300)
    assert res.returncode == 2
    assert 'must be above' in res.stderr.strip().splitlines()[-1]


def test_apply_live_retunes_a_running_controller_and_refuses_another_structure(monkeypatch):
    """--apply-live against a real ladrc_controller node (in-process, its own domain): the
    commissioned gains and setpoint prefilter are set on a controller of the same structure
    (read back from the node's controller), and refused, nothing changed, on another."""
    import threading
    rclpy = pytest.importorskip('rclpy', reason='rclpy (ROS 2) is not installed: the '
                                                '--apply-live test is NOT RUN')
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from skintrace_bringup.cli import CliError
    from skintrace_bringup.cli.commission import apply_live
    from skintrace_control.controller_node import HeatingController
    domain = fresh_domain_id()
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain))
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = HeatingController(context=ctx, parameter_overrides=[
        Parameter('controller_type', value='ladrc'), Parameter('tuning', value='fast')])
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    spin = threading.Thread(target=ex.spin, daemon=True)
    spin.start()
    try:
        cfg0 = node.controller.config
        assert cfg0.dead_time_handling == 'smith'
        params = {'controller_type': 'ladrc', 'dead_time_handling': 'smith',
                  'delay_samples': int(cfg0.delay_samples), 'omega_c': 0.031, 'omega_o': 0.42,
                  'b0': 2.5e-4, 'setpoint_lead': 0.35, 'setpoint_filter_s': 55.0}
        other = dict(params, dead_time_handling='delayed_input', omega_c=0.5)
        with pytest.raises(CliError, match='dead_time_handling'):
            apply_live('/ladrc_controller', other)
        assert node.controller.config == cfg0                # nothing changed
        applied = apply_live('/ladrc_controller', params)
        assert set(applied) == {'omega_c', 'omega_o', 'b0', 'setpoint_lead',
                                'setpoint_filter_s'}
        cfg = node.controller.config
        for key in applied:
            assert getattr(cfg, key) == pytest.approx(params[key]), key
        assert cfg.model == cfg0.model and cfg.delay_samples == cfg0.delay_samples
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        spin.join(5.0)
