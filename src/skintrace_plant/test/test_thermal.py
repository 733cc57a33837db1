"""Heat balance (Eqs. 17-21) and its discrete FOPDT model.

docs/paper.md: the identified
G(z) = 0.0023 z^-6 / (z - 0.2308) (Eq. 29, h = 10 s, 0.5 m/s) and what follows
from the thermal data (K = 1.74 W/(m^2 K), D = 62 mm, L = 1000 m,
G = 0.94 kg/s).
"""

import math

import numpy as np
import pytest

from skintrace_plant.thermal import (  # noqa: E402
    DiscreteFOPDT, PipeThermal, discretize_fopdt, simulate_heat_balance)

PAPER_A1, PAPER_B1, PAPER_D = -0.2308, 0.0023, 6


def test_loss_coefficient_and_gain_from_pipe_data():
    t = PipeThermal()
    assert t.loss_coefficient_w_per_k == pytest.approx(338.9, abs=0.05)   # docs/paper.md: 338.9 W/K
    assert t.gain_k_per_w == pytest.approx(0.00295, abs=5e-6)            # docs/paper.md: 0.00295 K/W


def test_mass_flow_and_time_constant_at_half_metre_per_second():
    t = PipeThermal()
    assert t.mass_flow_kg_per_s(0.5) == pytest.approx(0.94, rel=0.01)    # paper: G = 0.94 kg/s
    assert t.time_constant_s(0.5) == pytest.approx(6.82, rel=0.01)       # docs/paper.md: tau = 6.82 s


def test_eq29_recovered_from_physical_data_within_2_percent():
    m = PipeThermal().discrete(0.5, 10.0)
    assert m.d == PAPER_D
    assert m.a1 == pytest.approx(PAPER_A1, rel=0.02)
    assert m.b1 == pytest.approx(PAPER_B1, rel=0.02)
    assert m.gain_k_per_w == pytest.approx(PAPER_B1 / (1 + PAPER_A1), rel=0.02)


@pytest.mark.parametrize('v_lo, v_hi', [(0.3, 0.5), (0.5, 0.8)])
def test_higher_flow_slower_smaller_b1_same_gain(v_lo, v_hi):
    t = PipeThermal()
    lo, hi = t.discrete(v_lo, 10.0), t.discrete(v_hi, 10.0)
    assert hi.a1 < lo.a1                    # pole moves towards 1: slower
    assert hi.b1 < lo.b1                    # "flow up: b1 down" (Fig. 9)
    assert hi.time_constant_s > lo.time_constant_s
    assert hi.gain_k_per_w == pytest.approx(lo.gain_k_per_w, rel=1e-12)


@pytest.mark.parametrize('k, tau, h', [(0.003, 6.8, 10.0), (2.0, 100.0, 1.0), (0.5, 3.0, 7.0)])
def test_discretize_fopdt_is_zoh(k, tau, h):
    m = discretize_fopdt(k, tau, 0.0, h)
    assert m.a1 == pytest.approx(-math.exp(-h / tau), rel=1e-12)
    assert m.b1 == pytest.approx(k * (1 - math.exp(-h / tau)), rel=1e-12)
    assert m.gain_k_per_w == pytest.approx(k, rel=1e-12)
    assert m.time_constant_s == pytest.approx(tau, rel=1e-12)


@pytest.mark.parametrize('k, tau, h', [(0.003, 6.8, 10.0), (2.0, 100.0, 1.0), (0.5, 3.0, 7.0),
                                     (1.1e-4, 3.3e4, 10.0), (4.0, 0.2, 60.0)])
def test_discretize_fopdt_matches_scipy_cont2discrete(k, tau, h):
    # outside oracle: scipy's ZOH of the state-space form (matrix exponential);
    # the module uses the closed form so that it need not import scipy.signal
    from scipy import signal
    num, den, _ = signal.cont2discrete(([k], [tau, 1.0]), h, method='zoh')
    m = discretize_fopdt(k, tau, 0.0, h)
    assert m.a1 == pytest.approx(float(den[1]), rel=1e-13, abs=1e-300)
    assert m.b1 == pytest.approx(float(np.ravel(num)[-1]), rel=1e-11)


def test_discretize_dead_time_in_samples():
    assert discretize_fopdt(1.0, 5.0, 60.0, 10.0).d == 6
    assert discretize_fopdt(1.0, 5.0, 60.0, 20.0).d == 3
    with pytest.raises(ValueError, match='dead_time_s'):
        discretize_fopdt(1.0, 5.0, 60.0, 7.0)


@pytest.mark.parametrize('kwargs, name', [
    (dict(a1=0.5, b1=0.1, d=1, sample_period_s=1.0), 'a1'),
    (dict(a1=-1.0, b1=0.1, d=1, sample_period_s=1.0), 'a1'),
    (dict(a1=-0.2, b1=0.0, d=1, sample_period_s=1.0), 'b1'),
    (dict(a1=-0.2, b1=0.1, d=1.5, sample_period_s=1.0), 'd'),
    (dict(a1=-0.2, b1=0.1, d=1, sample_period_s=0.0), 'sample_period_s'),
])
def test_discrete_fopdt_validation(kwargs, name):
    with pytest.raises(ValueError, match=name):
        DiscreteFOPDT(**kwargs)


@pytest.mark.parametrize('kwargs, name', [
    (dict(heat_transfer_w_per_m2_k=-1.0), 'heat_transfer_w_per_m2_k'),
    (dict(outer_diameter_m=0.0), 'outer_diameter_m'),
    (dict(length_m=float('nan')), 'length_m'),
    (dict(dead_time_s=-1.0), 'dead_time_s'),
    (dict(inner_radius_m=0.04), 'inner_radius_m'),
])
def test_pipe_thermal_validation(kwargs, name):
    with pytest.raises(ValueError, match=name):
        PipeThermal(**kwargs)


def test_velocity_must_be_positive():
    with pytest.raises(ValueError, match='velocity_m_s'):
        PipeThermal().time_constant_s(0.0)


def test_heat_loss_and_steady_state_eq18():
    t = PipeThermal()
    # 80 C over 4 C: K pi D dT = 1.74 pi 0.062 76 = 25.76 W/m, 25.8 kW for the line
    assert t.heat_loss_w_per_m(76.0) == pytest.approx(1.74 * math.pi * 0.062 * 76.0, rel=1e-14)
    assert t.heat_loss_w(76.0) == pytest.approx(25.76e3, abs=5.0)
    assert t.power_for_rise_w(76.0) == t.heat_loss_w(76.0)
    assert t.steady_state_rise_k(t.power_for_rise_w(76.0)) == pytest.approx(76.0, rel=1e-14)
    assert t.rise_rate_k_per_s(76.0, t.power_for_rise_w(76.0), 0.5) == pytest.approx(0.0, abs=1e-12)
    # from rest, the initial slope is P / (G C)
    assert t.rise_rate_k_per_s(0.0, 1000.0, 0.5) == pytest.approx(
        1000.0 / (t.mass_flow_kg_per_s(0.5) * t.oil_heat_capacity_j_per_kg_k), rel=1e-14)


@pytest.mark.parametrize('h, v', [(10.0, 0.5), (5.0, 0.3), (20.0, 0.8)])
def test_continuous_heat_balance_equals_discrete_model(h, v):
    t = PipeThermal()
    n = 40
    rng = np.random.default_rng(3)
    p = rng.uniform(0.0, 3e4, n)
    time = np.arange(n) * h
    y = simulate_heat_balance(t, time, p, v)
    m = t.discrete(v, h)
    ref = np.zeros(n)
    for k in range(n - 1):
        ref[k + 1] = -m.a1 * ref[k] + m.b1 * (p[k - m.d] if k >= m.d else 0.0)
    np.testing.assert_allclose(y, ref, rtol=1e-10, atol=1e-10)


def test_continuous_heat_balance_obeys_eq19_rate():
    t = PipeThermal(dead_time_s=0.0)
    time = np.linspace(0.0, 100.0, 20001)   # ~15 time constants
    p = np.full_like(time, 20e3)
    y = simulate_heat_balance(t, time, p, 0.5, initial_rise_k=10.0)
    dydt = np.gradient(y, time)
    rate = np.array([t.rise_rate_k_per_s(yy, 20e3, 0.5) for yy in y[1:-1:500]])
    np.testing.assert_allclose(dydt[1:-1:500], rate, rtol=1e-4, atol=1e-6)
    assert y[-1] == pytest.approx(t.steady_state_rise_k(20e3), rel=1e-6)


def test_heat_balance_input_errors():
    t = PipeThermal()
    with pytest.raises(ValueError, match='time_s'):
        simulate_heat_balance(t, [0.0, 0.0, 1.0], [1.0, 1.0, 1.0], 0.5)
    with pytest.raises(ValueError, match='same'):
        simulate_heat_balance(t, [0.0, 1.0], [1.0], 0.5)
    with pytest.raises(ValueError, match='velocity_m_s'):
        simulate_heat_balance(t, [0.0, 1.0], [1.0, 1.0], -0.5)
