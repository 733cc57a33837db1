"""LADRC: configuration, control law, bumpless start and retune, applied-power feedback,
steady state on the paper plant, the paper-literal preset, and agreement with pyadrc."""

import math

import numpy as np
import pytest

from skintrace_plant.simulator import PlantConfig
from skintrace_control.closed_loop import build, simulate
from skintrace_control.ladrc import (LADRC_PAPER, Ladrc, LadrcConfig, fast_tuning, nominal_model,
                                     robust_tuning)

M0 = nominal_model()
# Steady state of G(z) = 0.0023 z^-6 / (z - 0.2308) at 80 C (docs/paper.md, section 2):
# P = 80 (1 - 0.2308) / 0.0023 = 26.754 kW, f = sqrt(P / 0.67) = 199.83 Hz.
P_80_NOMINAL = 80.0 * (1 - 0.2308) / 0.0023
F_80_NOMINAL = math.sqrt(P_80_NOMINAL / 0.67)
# With D(z) = 1 + 0.5 z^-1 at the input the gain is 1.5 times larger.
F_80_INPUT_D = math.sqrt(P_80_NOMINAL / 1.5 / 0.67)


def test_reference_values():
    assert P_80_NOMINAL == pytest.approx(26754, abs=1)
    assert F_80_NOMINAL == pytest.approx(199.8, abs=0.05)


def test_paper_preset_is_the_paper_configuration():
    c = LADRC_PAPER
    assert (c.order, c.omega_c, c.omega_o, c.b0, c.sample_period_s, c.dead_time_handling) == \
        (2, 0.35, 0.7, 0.0023, 10.0, 'none')
    assert c.kp == pytest.approx(0.35 ** 2) and c.kd == pytest.approx(0.7)   # Eq. 41
    assert c.power_max_w == pytest.approx(0.67 * 300 ** 2)


@pytest.mark.parametrize('bad,match', [
    (dict(order=3), 'order'),
    (dict(omega_c=0.0), 'omega_c'),
    (dict(omega_o=float('nan')), 'omega_o'),
    (dict(b0=-1.0), 'b0'),
    (dict(dead_time_handling='magic'), 'dead_time_handling'),
    (dict(delay_samples=-1), 'delay_samples'),
    (dict(power_min_w=10.0, power_max_w=5.0), 'power_max_w'),
    (dict(power_min_w=-1.0), 'power_min_w'),
    (dict(dead_time_handling='smith'), 'model'),
    (dict(dead_time_handling='smith', model=M0, delay_samples=5), 'delay_samples'),
    (dict(predictor_filter_s=-1.0), 'predictor_filter_s'),
])
def test_invalid_configs_raise(bad, match):
    base = dict(order=1, omega_c=0.1, omega_o=0.3, b0=2.3e-4)
    base.update(bad)
    with pytest.raises(ValueError, match=match):
        LadrcConfig(**base)


@pytest.mark.parametrize('order', [1, 2])
def test_law_terms_add_up(order):
    cfg = LadrcConfig(order=order, omega_c=0.05, omega_o=0.2, b0=2.3e-4, power_max_w=1e9)
    ctl = Ladrc(cfg)
    ctl.reset(20.0, 1000.0)
    out = ctl.update(21.0, 60.0)
    total = out.proportional_term_w + out.derivative_term_w + out.disturbance_term_w
    assert out.unlimited_power_w == pytest.approx(total, rel=1e-12)
    z = out.observer_states
    assert out.proportional_term_w == pytest.approx(cfg.kp * (60.0 - z[0]) / cfg.b0, rel=1e-12)
    assert out.disturbance_term_w == pytest.approx(-z[-1] / cfg.b0, rel=1e-12)
    assert out.total_disturbance == z[-1]
    assert out.predicted_c == z[0]
    assert out.integral_term_w == 0.0


@pytest.mark.parametrize('factory', [robust_tuning, fast_tuning, lambda: LADRC_PAPER])
def test_bumpless_start_at_equilibrium(factory):
    # started at 80 C with 26 kW applied and the setpoint at 80 C, the first output
    # is the applied power: no bump, whatever the dead-time handling
    ctl = Ladrc(factory())
    ctl.reset(80.0, 26000.0)
    assert ctl.update(80.0, 80.0).power_w == pytest.approx(26000.0, rel=1e-12)


def test_first_update_without_reset_equals_reset_with_zero_power():
    a, b = Ladrc(robust_tuning()), Ladrc(robust_tuning())
    b.reset(12.5, 0.0)
    assert a.update(12.5, 80.0) == b.update(12.5, 80.0)


def test_limits_and_ramp():
    cfg = robust_tuning(power_max_w=20000.0, ramp_limit_w_per_s=100.0)
    ctl = Ladrc(cfg)
    ctl.reset(0.0, 0.0)
    out = ctl.update(0.0, 80.0)
    assert out.limited and out.power_w == pytest.approx(100.0 * 10.0)
    assert out.unlimited_power_w > out.power_w


def test_observer_uses_applied_power_not_the_request():
    """set_applied_power feeds the ESO: two controllers told different applied powers diverge
    exactly by the ESO's input effect h b0 (P_a - P_b) in the predicted z1 (order 1, 'none')."""
    cfg = LadrcConfig(order=1, omega_c=0.05, omega_o=0.2, b0=2.3e-4)
    a, b = Ladrc(cfg), Ladrc(cfg)
    for c in (a, b):
        c.reset(30.0, 0.0)
        c.update(30.0, 80.0)
    a.set_applied_power(10000.0)
    b.set_applied_power(0.0)
    za = a.update(30.0, 80.0).observer_states
    zb = b.update(30.0, 80.0).observer_states
    l1, l2 = a._eso.gains
    dp = 10.0 * 2.3e-4 * 10000.0          # prediction difference of z1
    assert za[0] - zb[0] == pytest.approx((1 - l1) * dp, rel=1e-9)
    assert za[1] - zb[1] == pytest.approx(-l2 * dp, rel=1e-9)


@pytest.mark.parametrize('handling', ['delayed_input', 'smith'])
def test_no_windup_while_saturated(handling):
    """An unreachable setpoint (200 C; 300 Hz holds 180 C) pins the output at the limit; the
    ESO is fed the applied power, so its disturbance estimate settles instead of integrating,
    the output leaves the limit at the first sample after the setpoint returns to 80 C and
    the temperature comes down without undershooting."""
    pc = PlantConfig()
    ctl, cmd = build('ladrc', 'robust', pc, dead_time_handling=handling)
    tr = simulate(pc, ctl, cmd, 200.0, 2500.0, setpoint_schedule=[(1000.0, 80.0)])
    k_switch = 100
    assert np.all(tr.frequency_hz[40:k_switch] == pytest.approx(300.0))
    f = tr.total_disturbance
    assert abs(f[k_switch - 1] - f[k_switch - 30]) < 1e-9 * abs(f[k_switch - 1])
    assert f[k_switch - 1] == pytest.approx(-ctl.config.b0 * 0.67 * 300 ** 2, rel=1e-9)
    assert tr.frequency_hz[k_switch] < 300.0
    assert np.min(tr.true_c[k_switch:]) > 80.0 * 0.98
    assert tr.true_c[-1] == pytest.approx(80.0, abs=0.05)


@pytest.mark.parametrize('tuning', ['robust', 'fast'])
def test_steady_state_frequency_nominal(tuning):
    pc = PlantConfig()
    ctl, cmd = build('ladrc', tuning, pc)
    tr = simulate(pc, ctl, cmd, 80.0, 2000.0)
    assert tr.true_c[-1] == pytest.approx(80.0, abs=1e-3)
    assert tr.frequency_hz[-1] == pytest.approx(F_80_NOMINAL, abs=0.01)
    assert tr.frequency_hz[-1] == pytest.approx(199.8, abs=0.05)


@pytest.mark.parametrize('v', [0.3, 0.5, 0.8])
def test_steady_state_frequency_with_input_disturbance(v):
    pc = PlantConfig(disturbance='input', flow_velocity_m_s=v)
    ctl, cmd = build('ladrc', 'robust', pc)
    tr = simulate(pc, ctl, cmd, 80.0, 2000.0)
    assert tr.true_c[-1] == pytest.approx(80.0, abs=1e-3)
    assert tr.frequency_hz[-1] == pytest.approx(F_80_INPUT_D, abs=0.01)


@pytest.mark.parametrize('handling', ['delayed_input', 'smith'])
def test_dead_time_handlings_reach_the_setpoint(handling):
    pc = PlantConfig()
    ctl, cmd = build('ladrc', 'robust', pc, dead_time_handling=handling)
    tr = simulate(pc, ctl, cmd, 80.0, 2000.0)
    assert tr.true_c[-1] == pytest.approx(80.0, abs=0.05)


def test_paper_literal_controller_does_not_settle():
    """docs/paper.md, C3: Eqs. 40-42 with the paper's numbers on the paper's plant
    run into the frequency limits (a 0/300 Hz limit cycle) and never settle at 80 C."""
    pc = PlantConfig(disturbance='input')
    ctl, cmd = build('ladrc-paper', plant_config=pc)
    tr = simulate(pc, ctl, cmd, 80.0, 2000.0)
    m = tr.metrics()
    assert m['settling_time_s'] is None
    assert np.max(tr.frequency_hz) == pytest.approx(300.0)
    late = tr.frequency_hz[-50:]
    assert set(np.round(late, 6)) == {0.0, 300.0}
    # the unlimited request grows without bound before the limits catch it
    u = np.abs(tr.unlimited_power_w[:12])
    assert u[10] > 10 * u[2]


# --- bumpless retune -----------------------------------------------------------

def _mid_transient(handling, k_stop=25):
    """A robust LADRC stopped after k_stop samples of the nominal step (and its simulator)."""
    from skintrace_plant.simulator import PlantSimulator
    pc = PlantConfig()
    ctl, cmd = build('ladrc', 'robust', pc, dead_time_handling=handling)
    sim = PlantSimulator(pc)
    ctl.reset(sim.measurement(), 0.0)
    for _ in range(k_stop):
        out = ctl.update(sim.measurement(), 80.0)
        c = cmd.command(out.power_w)
        ctl.set_applied_power(c.expected_power_w)
        sim.step(c.frequency_hz)
    return ctl, sim


def _eso_input(ctl):
    return ctl._next_eso_input()


CHANGES = [dict(omega_c=0.9), dict(b0=4e-3), dict(omega_o=0.05),
           dict(omega_c=0.3, omega_o=0.5, b0=1e-3)]


@pytest.mark.parametrize('changes', CHANGES)
@pytest.mark.parametrize('handling', ['delayed_input', 'none'])
def test_retune_switch_itself_moves_nothing(handling, changes):
    """Mid-transient, feed the retuned and the untouched controller each the measurement its
    own ESO predicts (no new information): their outputs are equal; so a retune changes the
    output only through the new gains acting on what the next measurement brings."""
    import copy
    base, _ = _mid_transient('delayed_input')
    if handling == 'none':
        base = Ladrc(replace_cfg(base.config, dead_time_handling='none'))
        base.reset(40.0, 15000.0)
        base.update(41.0, 80.0)
    a, b = copy.deepcopy(base), copy.deepcopy(base)
    b.retune(**changes)
    ya = a._eso.predict(_eso_input(a))[0]
    yb = b._eso.predict(_eso_input(b))[0]
    ua = a.update(ya, 80.0).unlimited_power_w
    ub = b.update(yb, 80.0).unlimited_power_w
    assert ub == pytest.approx(ua, rel=1e-9, abs=1e-6)


@pytest.mark.parametrize('changes', [dict(b0=4e-3), dict(b0=1.5e-3), dict(omega_c=0.3, omega_o=0.3, b0=2e-3)])
def test_retune_much_smaller_jump_than_a_naive_switch(changes):
    """With the next real measurement, a b0 change made bumplessly moves the output far less
    than switching the parameters under the old state does."""
    import copy
    from dataclasses import replace
    base, sim = _mid_transient('delayed_input')
    y = sim.measurement()
    ref, bump, naive = copy.deepcopy(base), copy.deepcopy(base), copy.deepcopy(base)
    bump.retune(**changes)
    new = replace(naive.config, **changes)
    naive._eso.set_parameters(new.omega_o, new.b0)
    naive._apply(new)
    u_ref = ref.update(y, 80.0).unlimited_power_w
    d_bump = abs(bump.update(y, 80.0).unlimited_power_w - u_ref)
    d_naive = abs(naive.update(y, 80.0).unlimited_power_w - u_ref)
    assert d_bump < 0.15 * d_naive


def replace_cfg(cfg, **kw):
    from dataclasses import replace
    return replace(cfg, **kw)


def test_retune_at_steady_state_changes_nothing():
    ctl = Ladrc(robust_tuning())
    ctl.reset(80.0, 26000.0)
    before = ctl.update(80.0, 80.0).power_w
    ctl.retune(omega_c=0.3, b0=1e-3, omega_o=0.9)
    after = ctl.update(80.0, 80.0).power_w
    assert after == pytest.approx(before, abs=1e-6)


def test_retune_rejects_bad_values_and_keeps_config():
    ctl = Ladrc(robust_tuning())
    old = ctl.config
    with pytest.raises(ValueError, match='omega_c'):
        ctl.retune(omega_c=-1.0)
    with pytest.raises(ValueError, match='order'):
        ctl.retune(order=2)
    assert ctl.config is old


# --- pyadrc 0.6.1 agreement ------------------------------------------------------

@pytest.mark.parametrize('order,wc,k_eso,b0', [(1, 0.05, 3.0, 2.3e-4), (1, 0.2, 1.5, 6.9e-4),
                                               (2, 0.35, 2.0, 0.0023), (2, 0.02, 5.0, 2.3e-5)])
def test_agrees_with_pyadrc_statespace(order, wc, k_eso, b0):
    """pyadrc.StateSpace implements the same current discrete ESO (xhat = (Ad - L C Ad) xhat
    + (Bd - L C Bd) u(k-1) + L y(k), L = Eq. 38 with zESO = exp(-k_eso w_cl h)) and the same
    law u = (Kp (r - z1) [- Kd z2] - f) / b0 with Kp = w_cl (order 1) or w_cl^2, Kd = 2 w_cl.
    So omega_c = w_cl, omega_o = k_eso w_cl; dead_time_handling 'none'; m_lim = power limits;
    both start from xhat = [y0, 0(, 0)] (our reset(y0, 0))."""
    pyadrc = pytest.importorskip('pyadrc')
    pmax = 0.67 * 300 ** 2
    ours = Ladrc(LadrcConfig(order=order, omega_c=wc, omega_o=k_eso * wc, b0=b0,
                             sample_period_s=10.0, power_max_w=pmax))
    y0 = 3.0
    init = (y0, 0.0) if order == 1 else (y0, 0.0, 0.0)
    theirs = pyadrc.StateSpace(order, 10.0, b0, wc, k_eso, eso_init=init, m_lim=(0.0, pmax))
    ours.reset(y0, 0.0)
    rng = np.random.default_rng(order)
    y, u_prev = y0, 0.0
    worst = 0.0
    for k in range(300):
        r = 80.0 if k < 150 else 40.0
        a = ours.update(y, r).power_w
        b = theirs(y, u_prev, r)
        worst = max(worst, abs(a - b))
        ours.set_applied_power(a)
        u_prev = a
        # any measurement sequence will do: a stable first-order response plus noise
        y = 0.2308 * y + 0.0023 * a * 0.3 + rng.normal(0.0, 0.5)
    assert worst <= 1e-9


def _paper_linear_loop_matrix(input_disturbance):
    """The linear closed loop (no limits) of the paper's controller on the paper's plant, built
    from the ESO matrices of Eqs. 36-38 and the law of Eqs. 41-42 directly (independent of the
    Ladrc class). State: [y, u(k-1) .. u(k-7), xhat (3)]."""
    from skintrace_control.observer import discrete_model, eso_gains
    b0, wc, wo, h = 0.0023, 0.35, 0.7, 10.0
    phi, gam, _ = discrete_model(2, b0, h)
    lc = np.array(eso_gains(2, wo, h))

    def step(x):
        y, past, z = x[0], x[1:8], x[8:11]
        xb = phi @ z + gam * past[0]
        zn = xb + lc * (y - xb[0])
        u = (wc ** 2 * (0.0 - zn[0]) - 2 * wc * zn[1] - zn[2]) / b0
        now = np.concatenate([[u], past[:6]])           # u(k) .. u(k-6)
        pe = now[6] + (0.5 * past[6] if input_disturbance else 0.0)
        return np.concatenate([[0.2308 * y + 0.0023 * pe], now, zn])

    n = 11
    return np.column_stack([step(np.eye(n)[i]) for i in range(n)])


@pytest.mark.parametrize('input_disturbance', [False, True])
def test_paper_literal_linear_loop_is_unstable(input_disturbance):
    """Spectral radius of the unlimited loop: 2.25 (a pole near -2.25: the sign-alternating
    growth seen in the simulation), with and without D(z)."""
    rho = np.max(np.abs(np.linalg.eigvals(_paper_linear_loop_matrix(input_disturbance))))
    assert rho == pytest.approx(2.255, abs=0.005)
    # and the same construction confirms that our Ladrc is the loop it describes:
    a = _paper_linear_loop_matrix(input_disturbance)
    x = np.zeros(11)
    x[0] = 1.0
    ctl = Ladrc(replace_cfg(LADRC_PAPER, power_max_w=1e12))
    ctl._eso.set_state((0.0, 0.0, -0.0023 * 1e6))      # operate around u = 1e6 W (no limit)
    ctl._u_applied = 1e6
    ctl._initialised = True
    ctl._last_setpoint = 0.0
    out = ctl.update(1.0, 0.0)
    xn = a @ x
    assert out.power_w - 1e6 == pytest.approx(xn[1], rel=1e-9)


def test_dead_time_strategies_are_named_types():
    """Each dead_time_handling name builds its own strategy type; members and names agree."""
    from skintrace_control.dead_time import (DEAD_TIME_HANDLING, DeadTimeHandling, DelayedInput,
                                             NoDeadTimeHandling, SmithPredictor)
    assert DEAD_TIME_HANDLING == ('none', 'delayed_input', 'smith')
    m = nominal_model()
    kinds = {'none': NoDeadTimeHandling, 'delayed_input': DelayedInput, 'smith': SmithPredictor}
    for name, cls in kinds.items():
        cfg = LadrcConfig(omega_c=0.1, omega_o=0.2, b0=1e-3, dead_time_handling=name,
                          delay_samples=int(m.d), model=m if name == 'smith' else None)
        strategy = Ladrc(cfg)._dead_time
        assert type(strategy) is cls and strategy.handling is DeadTimeHandling(name)
        # a member is accepted and stored as its plain name (JSON/YAML contract)
        cfg2 = LadrcConfig(omega_c=0.1, omega_o=0.2, b0=1e-3, dead_time_handling=DeadTimeHandling(name),
                           delay_samples=int(m.d), model=m if name == 'smith' else None)
        assert cfg2.dead_time_handling == name and type(cfg2.dead_time_handling) is str
    with pytest.raises(ValueError, match='dead_time_handling must be one of'):
        LadrcConfig(omega_c=0.1, omega_o=0.2, b0=1e-3, dead_time_handling='smtih')
