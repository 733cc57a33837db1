"""The model reference (planned trajectory, model-inverse feedforward, the check of the
plan against the first response) and the LADRC/PID built around it (pure, milliseconds)."""

from dataclasses import replace
import math

import numpy as np
import pytest

from skintrace_plant.thermal import DiscreteFOPDT
from skintrace_control import commission_tuning as ct
from skintrace_control.ladrc import Ladrc, LadrcConfig, fast_tuning
from skintrace_control.model_reference import ModelReference
from skintrace_control.pid import PidConfig

H = 10.0


def _plant(y0, a, b, d, powers):
    """Hand recursion y(k+1) = a y(k) + b u(k - d) from rest at y0 (u = 0 before k = 0)."""
    y = [y0]
    for k in range(len(powers) - 1):
        y.append(a * y[-1] + b * (powers[k - d] if k - d >= 0 else 0.0))
    return np.array(y)


def test_plan_by_hand_on_a_tiny_model():
    """a = 0.5, b = 2 K/W, d = 1, both lags exp(-1): the reference rho(k) by hand, the
    feedforward u(k) = (rho(k+1) - a rho(k)) / b (the exact inverse), the planned rise
    rho(k - d), and the model driven by that power lands on the plan."""
    m = DiscreteFOPDT(-0.5, 2.0, 1, H)
    ref = ModelReference(m, H, H)
    ref.reset(20.0, 0.0)
    p = math.exp(-1.0)
    x1 = rho = 0.0
    rhos = [0.0]
    for _ in range(12):
        x1 = p * x1 + (1 - p) * 10.0
        rho = p * rho + (1 - p) * x1
        rhos.append(rho)
    assert rhos[1] == pytest.approx((1 - p) ** 2 * 10.0)
    ys, us = [], []
    for k in range(12):
        y_plan, u = ref.step(20.0, 30.0, None)
        ys.append(y_plan)
        us.append(u)
        assert u == pytest.approx((rhos[k + 1] - 0.5 * rhos[k]) / 2.0, rel=1e-12)
    assert ys == pytest.approx([0.0] + rhos[:11], abs=1e-12)      # rho(k - 1)
    y = _plant(0.0, 0.5, 2.0, 1, us)
    np.testing.assert_allclose(y, ys, atol=1e-12)


def test_plan_keeps_to_what_the_converter_can_add():
    """A slow pipe (a = 0.9) and a fast plan: the inverse asks for more than the converter
    has; the feedforward is clipped and the planned trajectory is the model's response to
    the clipped power (not the unreachable reference)."""
    m = DiscreteFOPDT(-0.9, 0.001, 2, H)
    ref = ModelReference(m, 1.0, 1.0, power_min_w=0.0, power_max_w=30000.0)
    ref.reset(0.0, 5000.0)       # 5 kW already applied: 25 kW left to add
    us, ys = [], []
    for _ in range(40):
        y_plan, u = ref.step(0.0, 50.0)
        us.append(u)
        ys.append(y_plan)
    assert max(us) == pytest.approx(25000.0)
    assert min(us) >= -5000.0
    np.testing.assert_allclose(_plant(0.0, 0.9, 0.001, 2, us), ys, atol=1e-9)
    assert ys[-1] == pytest.approx(50.0, abs=0.05)


@pytest.mark.parametrize('gain,shift', [(1.0, 0), (1.25, 1), (0.8, -1), (1.25, -1)])
def test_the_check_finds_gain_and_delay_of_the_perturbed_plant(gain, shift):
    """Noise-free, the fit of the check is exact: on a plant with b1 x gain and d + shift it
    concludes exactly that; the plan then follows what that plant does with the power."""
    m = DiscreteFOPDT(-0.6, 0.004, 4, H)
    ref = ModelReference(m, 15.0, 12.0, partial_fraction=0.8, check_samples=2)
    ref.reset(10.0, 0.0)
    powers = []
    y = 10.0
    ys = []
    for k in range(30):
        ys.append(y)
        plan, u = ref.step(y, 60.0, powers[-1] if powers else None)
        powers.append(u)
        dd = 4 + shift
        y = 10.0 + (0.6 * (y - 10.0) + gain * 0.004 * (powers[k - dd] if k - dd >= 0 else 0.0))
    assert ref.checks == 1
    assert ref.gain == pytest.approx(gain, rel=1e-9)
    assert ref.delay_shift == shift
    # after the check the plan is that plant's response: y - 10 follows ym exactly
    ref2 = ModelReference(m, 15.0, 12.0, partial_fraction=0.8, check_samples=2)
    ref2.reset(10.0, 0.0)
    plans = [ref2.step(yy, 60.0, powers[k - 1] if k else None)[0] for k, yy in enumerate(ys)]
    np.testing.assert_allclose(np.array(ys[12:]) - 10.0, plans[12:], atol=1e-9)
    assert ys[-1] == pytest.approx(60.0, abs=0.01)


def run_input_filter_pipe(ref, pole, b_k_per_w, d, target_c, n):
    """``n`` samples of a pipe of ``pole`` behind D(z) = 1 + 0.5 z^-1 at its input (gain
    ``b_k_per_w`` [K/W], delay ``d``) driven by ``ref`` toward ``target_c``: (powers
    [W], measurements [degC])."""
    powers, ys = [], []
    y = 0.0
    for k in range(n):
        ys.append(y)
        powers.append(ref.step(y, target_c, powers[-1] if powers else None)[1])
        u = [powers[j] if j >= 0 else 0.0 for j in (k - d, k - d - 1)]
        y = pole * y + b_k_per_w * (u[0] + 0.5 * u[1])
    return powers, ys


def test_the_check_finds_an_input_filter_as_two_taps():
    """A plant with D(z) = 1 + 0.5 z^-1 at its input, identified as a first-order model with
    the static gain lumped into b1 (b1 = 1.5 b): noise-free, the check's two-tap fit is exact
    (taps 1/1.5 and 0.5/1.5 of the model's b1 at the identified delay), and after it the
    plan is that plant's response to the power it got."""
    b = 0.004
    m = DiscreteFOPDT(-0.6, 1.5 * b, 4, H)
    ref = ModelReference(m, 15.0, 12.0, partial_fraction=0.8, check_samples=2)
    ref.reset(0.0, 0.0)
    powers, ys = run_input_filter_pipe(ref, 0.6, b, 4, 50.0, 40)
    fit = ref.last_fit
    assert fit['delay_shift'] == 0
    assert fit['taps'] == pytest.approx((1 / 1.5, 0.5 / 1.5), rel=1e-9)
    assert ref.gain == pytest.approx(1.0, rel=1e-9)
    assert fit['rms_k'] < 1e-9
    ref2 = ModelReference(m, 15.0, 12.0, partial_fraction=0.8, check_samples=2)
    ref2.reset(0.0, 0.0)
    plans = [ref2.step(yy, 50.0, powers[k - 1] if k else None)[0] for k, yy in enumerate(ys)]
    np.testing.assert_allclose(ys[12:], plans[12:], atol=1e-9)
    assert ys[-1] == pytest.approx(50.0, abs=0.01)


def test_the_shape_check_holds_the_static_gain_of_an_input_filter_plant():
    """A D(z) = 1 + 0.5 z^-1 pipe of pole 0.5 identified as a first-order model of the
    same static gain and a compromise pole 0.586 (d4-mid's): the two-tap fit over the
    identified pole reads the early response's gain, 1.1 x the static one; the shape
    check fits the pipe's pole and taps, so the plan model's static gain is the pipe's
    within 1e-6 and the feedforward alone brings the pipe within 0.1 K of the target."""
    a_t, d = 0.5, 4
    k_w = 80.0 / 11889.0                      # static gain [K/W]
    b_t = k_w * (1.0 - a_t) / 1.5
    a_id = 0.5856
    m = DiscreteFOPDT(-a_id, k_w * (1.0 - a_id), d, H)
    ref = ModelReference(m, 15.0, 5.0, partial_fraction=0.5, check_samples=2,
                         power_max_w=60300.0, peak_ratio=2.0)
    ref.reset(0.0, 0.0)
    powers, ys = run_input_filter_pipe(ref, a_t, b_t, d, 80.0, 60)
    assert ref.checks == 1
    assert ref.last_fit['gain'] > 1.05          # the short window's reading
    shape = ref.shape_fit
    plan_k_w = shape['b'] * ref.gain / (1.0 - shape['pole'])
    assert plan_k_w == pytest.approx(k_w, rel=1e-6)
    assert ys[-1] == pytest.approx(80.0, abs=0.1)
    assert ref.shape_fit['pole'] == pytest.approx(a_t, abs=1e-6)


def test_a_fresh_start_plans_from_the_models_holding_power():
    """A cold pipe (at its rest temperature) behind a converter whose floor is 7.67 kW: the
    reset is told that floor was applied. With ``ambient_c`` the fresh start plans from the
    model's holding power (0 W at the rest temperature): the same trajectory as a start at
    0 W, the feedforward lower by the floor; without it the floor is taken for the power
    that held the pipe (everything planned on top of it). A bumpless restart
    (``fresh=False``) keeps the reported power."""
    m = DiscreteFOPDT(-0.3, 0.002, 3, H)
    ref0 = ModelReference(m, 12.0, 8.0, power_min_w=0.0, power_max_w=60000.0)
    ref0.reset(4.0, 0.0)
    amb = ModelReference(m, 12.0, 8.0, power_min_w=7666.0, power_max_w=60000.0, ambient_c=4.0)
    amb.reset(4.0, 7666.0, fresh=True)
    naive = ModelReference(m, 12.0, 8.0, power_min_w=7666.0, power_max_w=60000.0)
    naive.reset(4.0, 7666.0)
    for k in range(30):
        y0, u0 = ref0.step(4.0, 80.0)
        ya, ua = amb.step(4.0, 80.0)
        yn, un = naive.step(4.0, 80.0)
        assert ya == pytest.approx(y0, abs=1e-9)
        if 7666.0 <= u0:             # the plan above the floor: the same total power
            assert 7666.0 + ua == pytest.approx(u0, rel=1e-12)
        assert yn == pytest.approx(y0, abs=1e-9) and un == pytest.approx(u0, rel=1e-12)
    assert 7666.0 + ua == pytest.approx(76.0 * 0.7 / 0.002, rel=1e-6)   # holds 80 C on the model
    again = ModelReference(m, 12.0, 8.0, power_min_w=7666.0, power_max_w=60000.0, ambient_c=4.0)
    again.reset(60.0, 30000.0, fresh=False)
    assert again.step(60.0, 60.0) == (0.0, 0.0)


def test_before_the_check_the_plan_aims_at_the_partial_step():
    m = DiscreteFOPDT(-0.2, 0.003, 3, H)
    ref = ModelReference(m, 5.0, 5.0, partial_fraction=0.6, check_samples=50)
    ref.reset(0.0, 0.0)
    for _ in range(40):
        plan, _ = ref.step(0.0, 100.0)
    assert plan == pytest.approx(60.0, rel=1e-6)
    assert ref.checks == 0


def _ladrc(model, **over):
    cfg = replace(fast_tuning(model, power_min_w=0.0, power_max_w=1e6),
                  reference_tau1_s=20.0, reference_tau2_s=15.0, **over)
    return Ladrc(cfg)


def test_ladrc_on_a_perfect_model_applies_the_plan_alone():
    """Model = plant: the deviation the law sees stays zero, so the applied power is the
    feedforward, the temperature is the plan, sample for sample (the feedback adds nothing)."""
    m = DiscreteFOPDT(-0.5, 0.002, 3, H)
    ctl = _ladrc(m)
    y, pw = ct.simulate_model(ctl, m, 40.0, 60, 0.0, 1e6)
    ref = ModelReference(m, 20.0, 15.0)
    ref.reset(0.0, 0.0)
    plan = [ref.step(0.0, 40.0)[1] for _ in range(60)]
    np.testing.assert_allclose(pw, plan, rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(y, _plant(0.0, 0.5, 0.002, 3, plan), atol=1e-9)
    assert y[-1] == pytest.approx(40.0, abs=1e-3)


def test_pid_behind_the_same_reference_applies_the_same_plan():
    """The searched PID's reference wrapper: on the perfect model the same power as the
    LADRC's (the plan), whatever the PID gains."""
    m = DiscreteFOPDT(-0.5, 0.002, 3, H)
    pid = PidConfig(kp=200.0, ti_s=40.0, sample_period_s=H, power_min_w=0.0, power_max_w=1e6)
    cfg = ct.ReferencedConfig(pid, m, 20.0, 15.0)
    _, p_pid = ct.simulate_model(ct.controller_from_config(cfg), m, 40.0, 60, 0.0, 1e6)
    _, p_lad = ct.simulate_model(_ladrc(m), m, 40.0, 60, 0.0, 1e6)
    np.testing.assert_allclose(p_pid, p_lad, rtol=1e-9, atol=1e-6)


def test_ladrc_with_reference_rejects_a_load_and_keeps_the_limits():
    m = DiscreteFOPDT(-0.5, 0.002, 3, H)
    ctl = _ladrc(m, reference_partial_fraction=0.8, reference_check_samples=2)
    y, pw = ct.simulate_model(ctl, m, 40.0, 200, 0.0, 40000.0, load_at=100, load_w=-5000.0)
    assert 0.0 <= pw.min() and pw.max() <= 40000.0
    assert abs(y[-1] - 40.0) < 0.05        # the load is integrated away by the LADRC


def test_reference_configuration_is_validated():
    m = DiscreteFOPDT(-0.5, 0.002, 3, H)
    base = fast_tuning(m)
    with pytest.raises(ValueError, match='two reference paths'):
        replace(base, reference_tau1_s=20.0, setpoint_lead=0.5, setpoint_filter_s=30.0)
    with pytest.raises(ValueError, match='needs model'):
        LadrcConfig(omega_c=0.1, omega_o=1.0, b0=1e-4, reference_tau1_s=20.0)
    with pytest.raises(ValueError, match='partial_fraction'):
        replace(base, reference_tau1_s=20.0, reference_partial_fraction=1.5)
    with pytest.raises(ValueError, match='check_samples'):
        replace(base, reference_tau1_s=20.0, reference_check_samples=-1)
    # off by default: the controller of today
    assert base.reference_tau1_s == 0.0 and Ladrc(base)._ref is None


def test_retune_keeps_the_plan_and_refuses_the_prefilter():
    m = DiscreteFOPDT(-0.5, 0.002, 3, H)
    ctl = _ladrc(m)
    ctl.reset(0.0, 0.0)
    for _ in range(5):
        ctl.update(0.0, 40.0)
    with pytest.raises(ValueError, match='two reference paths'):
        ctl.retune(setpoint_lead=0.5, setpoint_filter_s=30.0)
    ctl.retune(omega_c=ctl.config.omega_c * 0.8)
    assert ctl.config.reference_tau1_s == 20.0


def test_least_squares_matches_numpy_lstsq_on_check_windows():
    """The check's pure-Python least squares against numpy.linalg.lstsq (SVD; the oracle,
    and what the check used before): windows of a step response with noise, 2 and 3
    columns (ones, p_d, p_d+1), agree to 1e-9 relative; collinear columns (a window
    whose two responses are equal) fall back to lstsq's minimum-norm answer."""
    from skintrace_control.model_reference import least_squares
    rng = np.random.default_rng(3)
    for n in (4, 10, 25):
        u = np.concatenate([np.full(3, 1000.0), np.full(n - 3, 400.0)])
        p0 = _plant(0.0, 0.7, 0.002, 1, u)
        p1 = _plant(0.0, 0.7, 0.002, 2, u)
        y = 0.1 + 1.1 * p0 + 0.3 * p1 + rng.normal(0.0, 0.2, n)
        for cols in ((np.ones(n), p0), (np.ones(n), p0, p1)):
            want, *_ = np.linalg.lstsq(np.column_stack(cols), y, rcond=None)
            got = least_squares([list(c) for c in cols], list(y))
            assert np.allclose(got, want, rtol=1e-9, atol=1e-9 * np.max(np.abs(want)))
    p = list(_plant(0.0, 0.7, 0.002, 1, np.full(10, 1000.0)))
    y = [2.0 * v for v in p]
    want, *_ = np.linalg.lstsq(np.column_stack([p, p]), y, rcond=None)
    got = least_squares([p, p], y)
    assert np.allclose(got, want) and np.allclose(got, [1.0, 1.0])
