"""`skintrace commission` through the graph on two generated plants (issue 11).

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


@pytest.mark.parametrize('name,a1,d,gain_x,dist,experiment', [
    ('slow-d3', -0.6, 3, 1.6, 'none', 'open_loop'),
    ('fast-d8', -0.15, 8, 0.8, 'input', 'closed_loop'),
])
def test_commission_chain_through_the_graph(tmp_path, name, a1, d, gain_x, dist, experiment):
    plant, gain = _plant(tmp_path, name, a1, d, gain_x)
    if dist == 'input':
        gain *= 1.5
    out = tmp_path / 'out'
    res, summary = run_cli(['commission', '--plant-model', plant, '--disturbance', dist,
                            '--noise-c', '0.3', '--seed', '2', '--experiment', experiment,
                            '--out', str(out), '--json'], ros_env(fresh_domain_id()),
                           timeout_s=600)
    assert res.returncode == 0, res.stderr[-2000:]
    for key in ('model', 'experiment_s', 'experiment_max_temperature_c', 'params_file',
                'verification', 'predicted', 'bag', 'wall_s'):
        assert key in summary
    m = summary['model']
    for key in ('k0_w_per_hz2', 'a1', 'b1', 'd', 'product_k0_b1', 'sample_period_s'):
        assert key in m
    for part in ('verification', 'predicted'):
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
    # the parameter file is the ROS 2 layout and names the identified model
    with open(summary['params_file']) as fh:
        doc = yaml.safe_load(fh)
    p = doc['/**/ladrc_controller']['ros__parameters']
    assert p['delay_samples'] == d and os.path.exists(p['plant_preset'])
    assert os.path.isdir(summary['bag'])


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


def test_commission_rejects_a_limit_below_the_setpoint(tmp_path):
    res, _ = run_cli(['commission', '--setpoint-c', '80', '--max-temperature-c', '70',
                      '--out', str(tmp_path / 'o')], ros_env(fresh_domain_id()), timeout_s=300)
    assert res.returncode == 2
    assert 'must be above' in res.stderr.strip().splitlines()[-1]
