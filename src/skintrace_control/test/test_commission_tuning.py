"""The commissioning experiment, objective and baselines (pure, milliseconds to seconds)."""

import numpy as np
import pytest

from skintrace_plant.presets import PAPER, HammersteinPreset
from skintrace_plant.simulator import PlantConfig, PlantSimulator
from skintrace_plant.thermal import DiscreteFOPDT
from skintrace_control import commission_tuning as ct
from skintrace_control.experiment import Experiment, ExperimentConfig
from skintrace_control.pid import Pid

PMAX = 0.67 * 300.0 ** 2


def test_undershoot_against_hand_values():
    # 0 -> 10: reaches 9.5 (>= 90 %), climbs to 10, falls back to 9.6: a dip of 4 %
    y = [0, 5, 9.5, 10.0, 9.6, 9.9, 10.0]
    assert ct.undershoot_pct(y, 10.0, 0.0) == pytest.approx(4.0)
    assert ct.undershoot_pct([0, 5, 8, 9, 10], 10.0, 0.0) == 0.0
    # a fall before 90 % is not a dip
    assert ct.undershoot_pct([0, 8, 7, 9.5, 10], 10.0, 0.0) == 0.0


def test_smith_pi_with_a_perfect_model_is_the_delay_free_loop_delayed():
    """Oracle: with the model equal to the plant, the Smith-predictor loop's output is
    the delay-free PI loop's output delayed by d samples (unsaturated)."""
    m = DiscreteFOPDT(-0.5, 0.001, 4, 10.0)
    cfg = ct.SmithPiConfig(kp=300.0, ti_s=15.0, model=m, power_min_w=-1e9, power_max_w=1e9)
    y_s, _ = ct.simulate_model(ct.SmithPredictorPi(cfg), m, 10.0, 60, -1e9, 1e9)
    m0 = DiscreteFOPDT(-0.5, 0.001, 0, 10.0)
    cfg0 = ct.SmithPiConfig(kp=300.0, ti_s=15.0, model=m0, power_min_w=-1e9, power_max_w=1e9)
    y_0, _ = ct.simulate_model(ct.SmithPredictorPi(cfg0), m0, 10.0, 60, -1e9, 1e9)
    np.testing.assert_allclose(y_s[4:], y_0[:-4], atol=1e-9)


def test_objective_is_public_and_evaluable_at_a_stored_tuning():
    # a stored tuning (a vector commissioning found for the paper plant)
    x = [-0.034, 1.058, 0.717]
    m = PAPER.model
    cfg = ct.ladrc_from_vector(x, m, 0.0, PMAX)
    j, det = ct.commissioning_objective(lambda: ct.controller_from_config(cfg), m, 80.0, 0.0,
                                        PMAX, details=True)
    assert np.isfinite(j) and j == pytest.approx(det['objective'])
    assert det['nominal']['overshoot_pct'] < 5.0
    # a worse controller scores worse: the SIMC PI on the same model
    pi = ct.simc_pi(m, 0.0, PMAX)
    j_pi = ct.commissioning_objective(lambda: Pid(pi), m, 80.0, 0.0, PMAX)
    assert j_pi > j


def test_objective_at_a_stored_two_degree_of_freedom_tuning_by_hand():
    """J at a stored 5-vector (feedback + setpoint prefilter, the paper plant) equals the
    module doc's sum rebuilt by hand from its own scenario metrics; the same feedback
    without the prefilter settles the nominal step twice as fast but overshoots the box
    by far (the reference path is what the box limits)."""
    m = PAPER.model
    x = [0.29, 0.91, 0.79, -0.49, 0.79]
    cfg = ct.ladrc_from_vector(x, m, 0.0, PMAX)
    assert cfg.setpoint_lead == pytest.approx(10 ** -0.49)
    assert cfg.setpoint_filter_s == pytest.approx(10 ** 0.79 * 10.0)
    j, det = ct.commissioning_objective(lambda: ct.controller_from_config(cfg), m, 80.0, 0.0,
                                        PMAX, details=True)
    fl = det['floor_s']
    assert fl == 70.0
    nom = det['nominal']
    k = m.gain_k_per_w
    hand = (nom['settling_time_s'] / fl
            + 0.5 * det['load_iae'] / (det['load_power_w'] * k * fl)
            + 0.5 * max(0.0, nom['overshoot_pct'] - 2.0)
            + 0.5 * max(0.0, nom['undershoot_pct'] - 1.0)
            + 5.0 * max(0.0, det['worst_overshoot_pct'] - 8.0)
            + 5.0 * max(0.0, det['worst_settling_time_s'] / fl - 5.0)
            + 0.5 * max(0.0, det['worst_undershoot_pct'] - 2.0))
    assert j == pytest.approx(hand, rel=1e-12)
    # the stored value (nominal 302 s = 4.32 floors, box: 7.46 % / 5.72 floors)
    assert j == pytest.approx(10.3953, abs=1e-3)
    assert det['load_power_w'] == pytest.approx(0.25 * 80.0 / k)
    one = ct.ladrc_from_vector(x[:3], m, 0.0, PMAX)
    j1, d1 = ct.commissioning_objective(lambda: ct.controller_from_config(one), m, 80.0, 0.0,
                                        PMAX, details=True)
    assert d1['nominal']['settling_time_s'] < 0.6 * nom['settling_time_s']
    assert d1['worst_overshoot_pct'] > 30.0 > 10.0 > det['worst_overshoot_pct']
    assert j1 > j


def test_objective_at_a_stored_model_reference_tuning():
    """J at a stored 6-vector (feedback + model reference, the vector the search found on
    the paper plant's identified model), evaluated on the paper model: the
    nominal step settles in 2.28 floors and every box plant keeps overshoot < 10 % and
    settling < 4 floors. Oracle: no causal controller settles the nominal step before
    2 floors while the x1.25 / d + 1 plant stays within 10 % (the hand argument of
    docs/commissioning.md: that plant gets the nominal inputs up to sample d, so it is at
    1.25 x the nominal response up to sample 2d + 2); the nominal settling (interpolated
    between samples) may lie at most one sample below."""
    m = PAPER.model
    x = [0.717, 0.937, 1.386, -1.589, -0.784, 0.436]
    cfg = ct.ladrc_from_vector(x, m, 0.0, PMAX)
    assert cfg.reference_tau1_s == pytest.approx(10 ** -1.589 * 10.0)
    assert cfg.reference_partial_fraction == 0.436
    assert cfg.reference_check_samples == ct.REFERENCE_CHECK_SAMPLES == 2
    j, det = ct.commissioning_objective(lambda: ct.controller_from_config(cfg), m, 80.0, 0.0,
                                        PMAX, details=True)
    fl = det['floor_s']
    assert j == pytest.approx(2.9659, abs=1e-3)
    assert det['nominal']['settling_time_s'] / fl == pytest.approx(2.281, abs=1e-3)
    assert det['nominal']['overshoot_pct'] < 0.5
    assert det['worst_overshoot_pct'] < 10.0 and det['worst_settling_time_s'] < 4 * fl
    assert det['nominal']['settling_time_s'] >= 2 * fl - m.sample_period_s
    # the same feedback behind the setpoint prefilter the search found before (J 10.4)
    pre = ct.ladrc_from_vector(x[:3] + [-0.49, 0.79], m, 0.0, PMAX)
    assert ct.commissioning_objective(lambda: ct.controller_from_config(pre), m, 80.0, 0.0,
                                      PMAX) > 3 * j


def test_experiment_keeps_the_limit_and_finds_the_step_model():
    for a1, gx, d, dist in ((-0.2308, 1.0, 6, 'none'), (-0.9, 2.5, 10, 'input'),
                            (-0.02, 0.4, 2, 'none')):
        g = PAPER.model.gain_k_per_w * gx
        pre = HammersteinPreset('t', 0.67, a1, g * (1 + a1), d)
        sim = PlantSimulator(PlantConfig(noise_std_c=0.5, disturbance=dist, seed=3), preset=pre)
        e = Experiment(ExperimentConfig())
        peak = -1e9
        for _ in range(150):
            f = e.update(sim.measurement())
            sim.step(f)
            peak = max(peak, sim.true_temperature_c())
        assert e.phase == 'done', e.reason
        assert peak < 90.0
        assert abs(e.step_model['d'] - d) <= 1


def test_experiment_aborts_without_response_and_at_the_limit():
    e = Experiment(ExperimentConfig())
    for _ in range(60):
        e.update(20.0)
    assert e.phase == 'aborted' and 'does not respond' in e.reason
    e = Experiment(ExperimentConfig())
    e.update(20.0)
    assert e.update(95.0) == 0.0
    assert e.phase == 'aborted' and 'limit' in e.reason
