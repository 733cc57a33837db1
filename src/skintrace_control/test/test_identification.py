"""Identification: excitation, Eq. 27 criterion, PSO, LSQ baseline, scale options,
model files and bad inputs (bag input: skintrace_bringup/test/test_bag_samples.py).

Reference values are the parameters of the simulated plant (the ``paper``
preset: k0 = 0.67, a1 = -0.2308, b1 = 0.0023, d = 6). Tolerances: the brief's
targets (a1 within 2 %, k0*b1 within 3 %, d exact) at noise 0.2 K, L = 100;
the estimates actually land within 0.5 % (bench/table2.py: std of a1 over
seeds ~0.2 %), so the targets are loose pins, and the PSO/LSQ agreement
checks (both minimise the same criterion) are tight.
"""

import json
import math

import numpy as np
import pytest


from skintrace_control.identification import (  # noqa: E402
    AuxiliaryModelCriterion, PAPER_PSO, STANDARD_PSO, errors_vs_truth, estimate_k0, identify,
    identify_synthetic, multilevel, prbs, pso_minimise, pso_settings, synthetic_data)
from skintrace_plant.presets import PAPER, HammersteinPreset, get_preset  # noqa: E402
from skintrace_plant.simulator import PlantConfig, PlantSimulator  # noqa: E402

TRUE = {'k0': 0.67, 'a1': -0.2308, 'b1': 0.0023, 'd': 6}
PRODUCT = TRUE['k0'] * TRUE['b1']


# --- excitation ---------------------------------------------------------------
def test_multilevel_levels_hold_and_seed():
    f = multilevel(60, 100.0, 250.0, levels=4, hold=3, seed=5)
    assert f.shape == (60,)
    assert set(np.round(f, 9)) <= set(np.round(np.linspace(100, 250, 4), 9))
    blocks = f.reshape(20, 3)
    assert np.all(blocks == blocks[:, :1])                 # held for 3 samples
    assert np.all(np.diff(blocks[:, 0]) != 0)              # every boundary is a step
    assert np.array_equal(f, multilevel(60, 100.0, 250.0, levels=4, hold=3, seed=5))
    assert not np.array_equal(f, multilevel(60, 100.0, 250.0, levels=4, hold=3, seed=6))


def test_prbs_two_levels_and_period():
    f = prbs(508, 120.0, 240.0, hold=2, seed=3, register=7)
    assert set(f) == {120.0, 240.0}
    bits = f[::2]
    assert np.array_equal(bits[:127], bits[127:])          # maximum length 2^7 - 1
    assert 60 <= np.count_nonzero(bits[:127] == 240.0) <= 67


@pytest.mark.parametrize('kw', [dict(f_low=0.0), dict(f_high=300.0), dict(hold=0),
                                dict(f_low=200.0, f_high=100.0)])
def test_excitation_rejects_levels_outside_the_domain(kw):
    args = dict(n=20, f_low=100.0, f_high=250.0, hold=2, f_max_hz=300.0)
    args.update(kw)
    with pytest.raises(ValueError):
        multilevel(**args)


# --- criterion ----------------------------------------------------------------
def _direct_criterion(u, y, a1, c, d, y_init, window):
    """Eq. 27 by the textbook recursion of the auxiliary model."""
    ya = np.empty(window + 1)
    ya[0] = y_init
    for k in range(1, window + 1):
        inp = c * u[k - 1 - d] if k - 1 - d >= 0 else (1 + a1) * y_init
        ya[k] = -a1 * ya[k - 1] + inp
    r = y[1:window + 1] - ya[1:]
    return float(r @ r)


@pytest.mark.parametrize('y_init', [0.0, 3.5])
def test_vectorised_criterion_equals_the_recursion(y_init):
    rng = np.random.default_rng(0)
    u = rng.uniform(5e3, 4e4, 80)
    y = rng.normal(50.0, 10.0, 81)
    crit = AuxiliaryModelCriterion(u, y, window=80, d_range=(0, 12), y_init=y_init)
    a1 = np.array([-0.2308, -0.6, -0.95, -0.01])
    c = np.array([0.0023, 0.001, 0.0001, 0.003])
    j = crit.evaluate(a1, c)
    assert j.shape == (4, 13)
    for i in range(4):
        for d in (0, 6, 12):
            ref = _direct_criterion(u, y, a1[i], c[i], d, y_init, 80)
            assert j[i, d] == pytest.approx(ref, rel=1e-9, abs=1e-6)
            assert crit.value(a1[i], c[i], d) == pytest.approx(ref, rel=1e-12, abs=1e-9)


def test_criterion_is_zero_at_the_truth_without_noise():
    data = synthetic_data(0.0, 0, 101)
    crit = AuxiliaryModelCriterion(TRUE['k0'] * data.frequency_hz ** 2, data.temperature_c,
                                   window=100)
    j, d = crit.profile([TRUE['a1']], [TRUE['b1']])
    assert d[0] == TRUE['d']
    assert j[0] < 1e-12 * crit.syy
    assert np.allclose(crit.simulate(TRUE['a1'], TRUE['b1'], 6), data.temperature_c[1:], atol=1e-9)


# --- PSO ----------------------------------------------------------------------
def test_pso_finds_a_quadratic_minimum_and_is_seeded():
    def f(x):
        return (x[:, 0] - 0.3) ** 2 + 10 * (x[:, 1] + 0.2) ** 2

    s = STANDARD_PSO.with_(iterations=300, precision=0.0)
    a = pso_minimise(f, [-1, -1], [1, 1], s, seed=4)
    b = pso_minimise(f, [-1, -1], [1, 1], s, seed=4)
    assert np.allclose(a.x, [0.3, -0.2], atol=1e-4)
    assert np.array_equal(a.x, b.x) and a.iterations == 300 and not a.converged
    assert np.all(np.diff(a.history) <= 0)                 # the best never gets worse


def test_pso_precision_stop():
    def f(x):
        return 1.0 + (x[:, 0] - 0.3) ** 2 + (x[:, 1] + 0.2) ** 2

    r = pso_minimise(f, [-1, -1], [1, 1], PAPER_PSO, seed=0)
    assert r.converged and r.iterations < PAPER_PSO.iterations
    assert r.evaluations == PAPER_PSO.particles * (r.iterations + 1)


def test_pso_settings_presets():
    assert (PAPER_PSO.particles, PAPER_PSO.iterations, PAPER_PSO.c1, PAPER_PSO.c2,
            PAPER_PSO.w_start, PAPER_PSO.w_end, PAPER_PSO.precision) == (
            20, 1000, 0.15, 0.15, 0.9, 0.4, 0.01)
    assert pso_settings('standard', particles=30).particles == 30
    with pytest.raises(ValueError):
        pso_settings('clever')
    with pytest.raises(ValueError):
        PAPER_PSO.with_(particles=1)


# --- identification on seeded data ------------------------------------------------
@pytest.mark.parametrize('seed', [0, 1, 2])
def test_paper_settings_meet_the_targets_at_noise_0_2(seed):
    res, data = identify_synthetic(0.2, seed, pso='paper')
    assert data.truth == pytest.approx({**TRUE, 'product_k0_b1': PRODUCT})
    err = errors_vs_truth(res, data.truth)
    assert res.d == TRUE['d']
    assert abs(err['a1']) <= 0.02
    assert abs(err['product_k0_b1']) <= 0.03
    assert res.scale == 'fixed-k0' and res.k0 == 0.67
    # the residual RMS estimates the noise level (100 samples: +-15 % at 2 sigma)
    assert 0.2 * 0.8 < res.rmse < 0.2 * 1.2
    assert res.converged and res.iterations < 1000


def test_pso_and_lsq_agree_on_the_same_criterion():
    pso, _ = identify_synthetic(0.3, 7, pso='paper')
    lsq, _ = identify_synthetic(0.3, 7, method='lsq')
    assert lsq.method == 'lsq' and lsq.d == pso.d == 6
    assert pso.a1 == pytest.approx(lsq.a1, rel=2e-3)
    assert pso.b1 == pytest.approx(lsq.b1, rel=2e-3)
    # the precision stop: within 1 % of the noise variance J/L of the optimum
    assert pso.criterion <= lsq.criterion * (1 + 0.01 / 100) + 1e-9


def test_scale_options():
    fixed, data = identify_synthetic(0.2, 3, scale='fixed-k0', k0=1.0)
    assert fixed.k0 == 1.0
    assert fixed.product_k0_b1 == pytest.approx(PRODUCT, rel=0.03)   # only the product is fixed
    assert fixed.b1 == pytest.approx(PRODUCT / 1.0, rel=0.03)
    meas, _ = identify_synthetic(0.2, 3, scale='measured-power')
    assert meas.scale == 'measured-power'
    assert meas.k0 == pytest.approx(0.67, rel=0.002)     # 0.2 % meter noise, 100 samples
    assert meas.b1 == pytest.approx(0.0023, rel=0.03)
    fitted, _ = identify_synthetic(0.2, 3, scale='measured-power', power_input='fitted')
    assert fitted.k0 == meas.k0 and 'fitted power' in fitted.k0_source
    assert fitted.b1 == pytest.approx(0.0023, rel=0.03)
    assert fitted.rmse < meas.rmse          # the meter noise no longer enters the model input
    k0, rms = estimate_k0(data.frequency_hz, data.true_power_w)
    assert k0 == pytest.approx(0.67, rel=1e-12) and rms < 1e-6
    norm, _ = identify_synthetic(0.2, 3, scale='normalised')
    assert norm.b1 == 1.0 and norm.k0 == pytest.approx(norm.product_k0_b1)
    assert norm.product_k0_b1 == pytest.approx(PRODUCT, rel=0.03)
    assert 'b1 := 1' in norm.k0_source


def test_delay_is_exact_on_another_plant(tmp_path):
    path = str(tmp_path / 'd3.yaml')
    model = HammersteinPreset('d3', 0.5, -0.6, 0.004, 3, source='test plant')
    with open(path, 'w', encoding='utf-8') as fh:
        import yaml
        yaml.safe_dump({'model': model.to_dict()}, fh)
    res, data = identify_synthetic(0.1, 1, data_kwargs={'preset': path}, k0=0.5, pso='standard')
    assert data.truth['d'] == 3 and res.d == 3
    assert res.a1 == pytest.approx(-0.6, rel=0.02)
    assert res.b1 == pytest.approx(0.004, rel=0.03)
    assert res.criterion_by_delay[3] == min(res.criterion_by_delay.values())


def test_model_file_round_trip_and_simulation(tmp_path):
    res, _ = identify_synthetic(0.2, 0)
    path = res.write_model(str(tmp_path / 'model.yaml'), name='ident0')
    pre = get_preset(path)
    assert isinstance(pre, HammersteinPreset) and pre.name == 'ident0'
    assert (pre.k0_w_per_hz2, pre.model.a1, pre.model.b1, pre.model.d) == (
        res.k0, res.a1, res.b1, res.d)
    assert pre.model.sample_period_s == 10.0
    sim = PlantSimulator(PlantConfig(preset=path))
    ref = PlantSimulator(PlantConfig(preset='paper'))
    for _ in range(20):
        sim.step(200.0)
        ref.step(200.0)
    assert sim.measurement() == pytest.approx(ref.measurement(), rel=0.01)
    with pytest.raises(ValueError, match='.yaml'):
        res.write_model(str(tmp_path / 'model.txt'))


# --- bad inputs -------------------------------------------------------------------
def test_bad_inputs_name_the_problem():
    data = synthetic_data(0.2, 0, 101)
    f, y = data.frequency_hz, data.temperature_c
    with pytest.raises(ValueError, match='too few samples'):
        identify(f[:49], y[:50])
    with pytest.raises(ValueError, match='constant excitation'):
        identify(np.full(100, 200.0), y)
    bad = y.copy()
    bad[17] = np.nan
    with pytest.raises(ValueError, match='temperature contains NaN.*sample 17'):
        identify(f, bad)
    badf = f.copy()
    badf[3] = np.inf
    with pytest.raises(ValueError, match='frequency contains NaN'):
        identify(badf, y)
    with pytest.raises(ValueError, match='measured-power'):
        identify(f, y, scale='measured-power')
    with pytest.raises(ValueError, match='scale must be one of'):
        identify(f, y, scale='guess')
    with pytest.raises(ValueError, match='too short for delays'):
        identify(f, y, window=20, d_range=(0, 15))


# --- CLI ------------------------------------------------------------------------
def _cli(argv, capsys):
    from skintrace_bringup.cli import main
    rc = main(['identify'] + argv)
    out, err = capsys.readouterr()
    return rc, out, err


def test_cli_synthetic_json_contract_and_model_file(tmp_path, capsys):
    out_path = str(tmp_path / 'm.yaml')
    rc, out, err = _cli(['--synthetic', '--noise-c', '0.2', '--seed', '1', '--json',
                         '--out', out_path], capsys)
    assert rc == 0, err
    data = json.loads(out)
    for key in ('k0', 'a1', 'b1', 'd', 'product_k0_b1', 'rmse', 'seconds', 'scale'):
        assert key in data
    assert data['d'] == 6 and data['scale'] == 'fixed-k0'
    assert math.isclose(data['product_k0_b1'], data['k0'] * data['b1'])
    assert get_preset(out_path).model.d == 6
    assert err == ''                                      # no progress bar without a terminal


def test_paper_preset_is_the_reference():
    # the reference values above are the simulated plant's, not copied numbers
    m = PAPER.discrete_model()
    assert (PAPER.k0_w_per_hz2, m.a1, m.b1, m.d) == (TRUE['k0'], TRUE['a1'], TRUE['b1'], TRUE['d'])
