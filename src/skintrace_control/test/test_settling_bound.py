"""Lower bounds on the settling time (settling_bound), against hand computations (ms to 1 s)."""

import math

import numpy as np
import pytest

from skintrace_plant.simulator import PlantConfig, PlantSimulator
from skintrace_plant.presets import HammersteinPreset
from skintrace_plant.thermal import DiscreteFOPDT
from skintrace_control import settling_bound as sb


def test_impulse_response_is_the_plant_simulators():
    """Oracle: the one plant step function (PlantSimulator, D(z) at the input) driven by
    a single power pulse, in the power domain (k0 = 1, so P = f^2)."""
    pre = HammersteinPreset('t', 1.0, -0.6, 0.002, 3)
    sim = PlantSimulator(PlantConfig(disturbance='input'), preset=pre)
    y = []
    for k in range(15):
        y.append(sim.true_temperature_c() - sim.ambient_c)
        sim.step(20.0 if k == 0 else 0.0)     # 400 W at sample 0
    g = sb.impulse_response(pre.model, 15, input_filter=(1.0, 0.5))
    np.testing.assert_allclose(np.array(y) / 400.0, g, rtol=1e-12, atol=1e-15)


def test_time_optimal_settling_against_the_closed_form():
    """Hand: a = 0.9, K P_max = 1.2 rise: full power until 1 - 0.9^n >= 0.98 / 1.2,
    n = ceil(ln(1 - 0.98 / 1.2) / ln 0.9) = 17 (0.9^16 = 0.185 > 0.183 > 0.9^17 = 0.167),
    so j = d + 17 = 21 samples, 21/5 = 4.2 floors."""
    m = DiscreteFOPDT(-0.9, 0.001, 4, 10.0)          # K = 0.01 K/W
    rise = 100.0
    pmax = 1.2 * rise / m.gain_k_per_w
    n = math.ceil(math.log(1 - 0.98 / 1.2) / math.log(0.9))
    assert n == 17
    r = sb.time_optimal_settling(m, rise, 0.0, pmax)
    assert r['samples'] == 4 + 17
    assert r['floors'] == pytest.approx(21 / 5)
    assert r['settling_time_s'] == pytest.approx(210.0)
    # enough power for one sample: the floor (d + 1) h itself
    r = sb.time_optimal_settling(m, rise, 0.0, 20 * rise / m.gain_k_per_w)
    assert r['samples'] == 5 and r['floors'] == 1.0
    # a converter that cannot hold the band: no settling at all
    assert sb.time_optimal_settling(m, rise, 0.0, 0.97 * rise / m.gain_k_per_w) is None


def test_time_optimal_settling_with_the_input_filter_by_hand():
    """Hand: a1 = 0, b1 = 1, d = 2, D(z) = 1 + 0.5 z^-1, P in [0, 1], rise 1.2:
    y(3) = P0 <= 1 < 0.98 * 1.2 = 1.176 (out of the band), y(4) = P1 + 0.5 P0 reaches
    1.2 with P0 = 1, P1 = 0.7, then P = 0.85, 0.775, ... -> 0.8 (all in [0, 1]):
    settled at sample 4, 4/3 floors."""
    m = DiscreteFOPDT(0.0, 1.0, 2, 10.0)
    r = sb.time_optimal_settling(m, 1.2, 0.0, 1.0, input_filter=(1.0, 0.5))
    assert r['samples'] == 4
    assert r['floors'] == pytest.approx(4 / 3)
    # without the filter the plant holds at most 1 < 1.176: never settles
    assert sb.time_optimal_settling(m, 1.2, 0.0, 1.0) is None


def test_robust_bound_is_two_floors_when_the_converter_allows_one():
    """Hand: the plant with gain x1.25 and d + 1 sees the same inputs as the nominal plant
    up to sample d (their outputs are both 0 until then), so y_{1.25, d+1}(k + 1) =
    1.25 y_nom(k) for k <= 2d + 1. Settled at 2d + 1 (y_nom >= 0.98 rise) would mean
    an overshoot of >= 22.5 % on that plant (> 10 %): no causal controller settles the
    nominal plant before 2 (d + 1), although the converter would allow 1 floor. The bound
    is 2 floors exactly (learn the plant in d + 1 samples, then act in d + 1)."""
    m = DiscreteFOPDT(-0.3, 0.002, 2, 10.0)
    rise = 80.0
    pmax = 3.0 * rise / m.gain_k_per_w
    assert sb.time_optimal_settling(m, rise, 0.0, pmax)['floors'] == 1.0
    r = sb.robust_settling_bound(m, rise, 0.0, pmax)
    assert r['samples'] == 2 * (m.d + 1)
    assert r['floors'] == 2.0
    assert len(r['plants']) == 5
    # gain x1.25 at the same delay: told apart at d + 1, so u(0..d) are shared and
    # y_1.25(k) = 1.25 y_nom(k) for k <= 2d + 1: 2 floors again
    r = sb.robust_settling_bound(m, rise, 0.0, pmax, perturbations=((1.25, 0),))
    assert r['floors'] == 2.0
    # with nothing perturbed it is the time-optimal settling
    r = sb.robust_settling_bound(m, rise, 0.0, pmax, perturbations=())
    assert r['floors'] == 1.0


def test_robust_bound_leaves_out_plants_that_cannot_reach_the_setpoint():
    m = DiscreteFOPDT(-0.3, 0.002, 2, 10.0)
    rise = 80.0
    pmax = 1.1 * rise / m.gain_k_per_w           # gain x0.8 holds 0.88 rise at most
    r = sb.robust_settling_bound(m, rise, 0.0, pmax)
    assert [g for g, _ in r['plants']] == [1.0, 1.25, 1.25]
    assert r['floors'] >= sb.time_optimal_settling(m, rise, 0.0, pmax)['floors']


def test_bad_input_is_refused():
    m = DiscreteFOPDT(-0.3, 0.002, 2, 10.0)
    with pytest.raises(ValueError, match='rise_k'):
        sb.time_optimal_settling(m, 0.0, 0.0, 1e4)
    with pytest.raises(ValueError, match='power_max_w'):
        sb.robust_settling_bound(m, 10.0, 1e4, 1e4)
