"""Electromagnetics: the paper's Eqs. 3-16 and the textbook physics of the line.

Reference values and where they come from:

- docs/paper.md (section 2),
  numbers recomputed from the paper's data (Tab. 1, Sec. 2).
- Rac/Rdc of a round wire: the classic skin-effect table (ratio R/R0 versus
  x = r sqrt(omega mu sigma) = sqrt(2) r / delta), F. E. Terman, *Radio
  Engineers' Handbook*, McGraw-Hill 1943, Sec. 2 (skin effect table), after
  the National Bureau of Standards tables (Rosa and Grover, Bull. Bur. Stand.
  8, 1912). The table prints three decimals, so the tolerance is 1.5e-3
  (rounding plus one unit in the last place).
"""

import math

import numpy as np
import pytest
from scipy import special

from skintrace_plant import electromagnetics as em  # noqa: E402
from skintrace_plant.nonlinearity import PowerNonlinearity  # noqa: E402
from skintrace_plant.presets import get_preset, preset_names  # noqa: E402
from skintrace_plant.thermal import PipeThermal  # noqa: E402

STEEL = dict(conductivity_s_per_m=6.29e6, relative_permeability=760.0)
R_IN = 0.0265
R_OUT = 0.031


# --- Eq. 3 -------------------------------------------------------------------
@pytest.mark.parametrize('f_hz, sigma, mur, delta_mm, tol_mm', [
    (200.0, 6.29e6, 760.0, 0.515, 0.0005),   # docs/paper.md: steel at 200 Hz, 0.515 mm
    (50.0, 6.29e6, 760.0, 1.03, 0.005),      # docs/paper.md: steel at 50 Hz, 1.03 mm
    (200.0, 58e6, 1.0, 4.67, 0.005),         # docs/paper.md: copper at 200 Hz, 4.67 mm
])
def test_skin_depth_matches_the_paper_values(f_hz, sigma, mur, delta_mm, tol_mm):
    assert em.skin_depth_m(f_hz, sigma, mur) * 1e3 == pytest.approx(delta_mm, abs=tol_mm)


def test_skin_depth_scales_as_inverse_sqrt_frequency_and_is_infinite_at_dc():
    d = em.skin_depth_m(np.array([0.0, 50.0, 200.0]), **STEEL)
    assert math.isinf(d[0])
    assert d[1] / d[2] == pytest.approx(2.0, rel=1e-12)


def test_copper_skin_depth_exceeds_cable_radius():
    # the paper's argument for neglecting the cable's own skin effect
    assert em.skin_depth_m(200.0, 58e6, 1.0) > em.CABLE_RADIUS_M


# --- Eq. 10 ------------------------------------------------------------------
def test_kr_and_paper_m_n_at_200_hz():
    delta = em.skin_depth_m(200.0, **STEEL)
    kr = R_IN / delta
    assert kr == pytest.approx(51.5, abs=0.05)             # docs/paper.md: k r_d = 51.5
    m, n = em.flux_coefficients(kr)                        # default: the paper's reading
    assert m == pytest.approx(0.0271, abs=5e-5)            # docs/paper.md: M = 0.0271
    assert n == pytest.approx(0.0204, abs=5e-5)            # docs/paper.md: N = 0.0204


def test_kelvin_argument_readings_differ_by_sqrt2():
    delta = em.skin_depth_m(200.0, **STEEL)
    assert em.kelvin_argument(R_IN, delta, 'exact') == pytest.approx(
        math.sqrt(2) * em.kelvin_argument(R_IN, delta, 'paper'), rel=1e-14)


@pytest.mark.parametrize('kr', [0.3, 2.0, 51.5, 250.0, 400.0])
def test_exact_m_n_equal_complex_bessel_flux_integral(kr):
    # exact flux integral of Eq. 5: M + jN = 2 I1(q) / (q I0(q)), q = (1 + j) k r
    q = (1 + 1j) * kr
    ref = 2 * special.iv(1, q) / (q * special.iv(0, q))
    m, n = em.flux_coefficients(kr, 'exact')
    assert m == pytest.approx(ref.real, rel=1e-9)
    assert n == pytest.approx(ref.imag, rel=1e-9)


@pytest.mark.parametrize('u', [350.0, 450.0])
def test_scaled_kelvin_branch_agrees_with_scipy_ber_bei(u):
    # above u = 300 the module uses exponentially scaled Bessel functions; at
    # these u scipy's ber/bei do not overflow yet, so the printed Eq. 10 can be
    # evaluated directly for comparison
    b, i, bp, ip = special.ber(u), special.bei(u), special.berp(u), special.beip(u)
    den = b * b + i * i
    m_ref = 2 / u * (bp * b + ip * i) / den
    n_ref = -2 / u * (bp * i + ip * b) / den
    m, n = em.flux_coefficients(u, 'paper')
    assert m == pytest.approx(m_ref, rel=1e-8)
    assert n == pytest.approx(n_ref, rel=1e-6, abs=1e-12)


def test_kelvin_functions_do_not_overflow_where_scipy_ber_does():
    assert not np.isfinite(special.ber(1500.0))
    m, n = em.flux_coefficients(1500.0, 'paper')
    assert np.isfinite(m) and np.isfinite(n)
    assert em.flux_coefficients(1500.0, 'exact')[0] * 1500.0 == pytest.approx(1.0, abs=2e-3)


@pytest.mark.parametrize('kr', [200.0, 1000.0, 5000.0])
def test_exact_m_n_tend_to_plus_minus_delta_over_r(kr):
    # r >> delta: 2 I1(q)/(q I0(q)) -> 2/q = (delta/r)(1 - j); error O(1/kr)
    m, n = em.flux_coefficients(kr, 'exact')
    assert m * kr == pytest.approx(1.0, abs=2.0 / kr)
    assert n * kr == pytest.approx(-1.0, abs=2.0 / kr)


def test_flux_coefficients_accept_arrays():
    m, n = em.flux_coefficients(np.array([10.0, 51.5, 400.0]))
    assert m.shape == n.shape == (3,)


# --- Eq. 5 and Eq. 9 -----------------------------------------------------------
def test_eq5_field_equals_h0_at_surface_and_matches_bessel_ratio():
    delta = em.skin_depth_m(200.0, **STEEL)
    h0 = 100.0 / (2 * math.pi * R_IN)
    r = np.linspace(0.0, R_IN, 7)
    h = em.eq5_magnetic_field_a_per_m(r, R_IN, delta, h0)            # exact reading
    assert h[-1] == pytest.approx(h0, rel=1e-12)
    q = (1 + 1j) / delta
    ref = h0 * special.iv(0, q * r) / special.iv(0, q * R_IN)
    np.testing.assert_allclose(h, ref, rtol=1e-9, atol=1e-12 * h0)
    assert np.all(np.diff(np.abs(h)) > 0)                            # grows towards the surface


def test_eq5_paper_reading_penetrates_deeper():
    delta = em.skin_depth_m(200.0, **STEEL)
    r = R_IN - delta
    exact = abs(em.eq5_magnetic_field_a_per_m(r, R_IN, delta, 1.0, 'exact'))
    paper = abs(em.eq5_magnetic_field_a_per_m(r, R_IN, delta, 1.0, 'paper'))
    # |I0| decays like exp(-depth / delta') with delta' = delta (exact) or sqrt(2) delta (paper)
    assert exact == pytest.approx(math.exp(-1.0), rel=0.03)
    assert paper == pytest.approx(math.exp(-1.0 / math.sqrt(2)), rel=0.03)


def test_total_flux_eq9():
    phi = em.total_flux_wb(600.0, R_IN, 760.0, 0.0271, 0.0204)
    mu = em.MU0_H_PER_M * 760.0
    assert phi == pytest.approx(mu * 600.0 * math.pi * R_IN ** 2 * (0.0271 + 0.0204j), rel=1e-14)


# --- Eqs. 13-14 and 16 ------------------------------------------------------------
def test_eq13_14_per_metre_reading():
    m, n = 0.0271, 0.0204
    r1, x1 = em.eq13_14_impedance_ohm(200.0, R_IN, 760.0, m, n)          # length 1 = as printed
    mu = em.MU0_H_PER_M * 760.0
    assert r1 == pytest.approx(2.22 * 200.0 * mu * R_IN * m, rel=1e-14)
    assert x1 == pytest.approx(2.22 * 200.0 * mu * R_IN * n, rel=1e-14)
    rl, xl = em.eq13_14_impedance_ohm(200.0, R_IN, 760.0, m, n, length_m=1000.0)
    assert (rl, xl) == (pytest.approx(1000 * r1), pytest.approx(1000 * x1))


def test_k0_eq16_is_about_18_not_0_67():
    # docs/paper.md, C2: Eq. 16 with the paper's numbers gives about 18 W/Hz^2
    delta = em.skin_depth_m(200.0, **STEEL)
    m, n = em.flux_coefficients(R_IN / delta)
    k0 = em.k0_eq16(6.29e6, 760.0, R_IN, m, n, 1000.0, 100.0)
    assert k0 == pytest.approx(18.0, abs=0.5)
    assert k0 / 0.67 > 20


def test_power_comparison_shows_where_models_part():
    c200 = em.power_comparison(200.0)
    assert c200['paper_k0_power_w'] == pytest.approx(0.67 * 200.0 ** 2, rel=1e-14)
    assert c200['eq16_power_w'] == pytest.approx(c200['k0_eq16'] * 200.0 ** 2, rel=1e-14)
    assert 23500 < c200['physical_power_w'] < 24500        # docs/paper.md: ~24 kW per km
    c50 = em.power_comparison(50.0)
    # paper: P grows like f^2 (x16 from 50 to 200 Hz); physical: much slower (~sqrt f plus DC)
    assert c200['paper_k0_power_w'] / c50['paper_k0_power_w'] == pytest.approx(16.0)
    assert c200['physical_power_w'] / c50['physical_power_w'] < 2.5


# --- textbook round conductor -------------------------------------------------
@pytest.mark.parametrize('x, ratio', [
    (1.0, 1.005), (1.5, 1.026), (2.0, 1.078), (2.5, 1.175), (3.0, 1.318),
    (3.5, 1.492), (4.0, 1.678), (4.5, 1.863), (5.0, 2.043), (7.0, 2.743), (10.0, 3.799),
])
def test_wire_ratio_matches_handbook_table(x, ratio):
    # Terman 1943 / NBS table, x = r sqrt(omega mu sigma) = sqrt(2) r / delta (module doc)
    assert em.wire_resistance_ratio(x) == pytest.approx(ratio, abs=1.5e-3)


def test_wire_ratio_small_x_and_arrays():
    assert em.wire_resistance_ratio(0.0) == 1.0
    out = em.wire_resistance_ratio(np.array([0.0, 0.5e-3, 2e-3, 0.5]))
    assert out.shape == (4,)
    assert np.all(np.abs(out[:3] - 1) < 1e-12)
    assert out[3] == pytest.approx(1.0003, abs=1e-4)     # Terman table: x = 0.5 -> 1.000(3)


@pytest.mark.parametrize('r_over_delta', [5.0, 10.0, 20.0, 100.0])
def test_wire_ratio_asymptote_r_over_2delta_plus_quarter(r_over_delta):
    exact = em.wire_resistance_ratio(math.sqrt(2) * r_over_delta)
    asym = em.asymptotic_resistance_ratio(r_over_delta)
    assert abs(exact - asym) / exact < 0.2 / r_over_delta ** 2


def test_wire_ac_ratio_from_frequency_uses_x_sqrt2_r_over_delta():
    delta = em.skin_depth_m(200.0, **STEEL)
    assert em.wire_ac_resistance_ratio(200.0, R_IN, **STEEL) == pytest.approx(
        em.wire_resistance_ratio(math.sqrt(2) * R_IN / delta), rel=1e-10)


def test_copper_cable_resistance_per_km():
    # docs/paper.md: copper core about 0.57 ohm/km at 200 Hz
    z = em.solid_conductor_impedance_ohm_per_m(200.0, 0.0031, 58e6) * 1000.0
    assert z.real == pytest.approx(0.57, abs=0.005)
    rdc = em.dc_resistance_ohm_per_m(0.0031, 58e6)
    assert em.solid_conductor_impedance_ohm_per_m(0.0, 0.0031, 58e6) == rdc
    assert em.solid_conductor_impedance_ohm_per_m(1e-3, 0.0031, 58e6).real == pytest.approx(rdc, rel=1e-9)
    # low-frequency internal inductance of a round wire: mu0 / (8 pi) per metre
    f = 1.0
    x_int = em.solid_conductor_impedance_ohm_per_m(f, 0.0031, 58e6).imag
    assert x_int == pytest.approx(2 * math.pi * f * em.MU0_H_PER_M / (8 * math.pi), rel=1e-4)


# --- the pipe wall ------------------------------------------------------------------
def test_thick_wall_pipe_resistance_per_km():
    # docs/paper.md: about 1.86 ohm per km at 200 Hz
    assert em.thick_wall_resistance_ohm(200.0, R_IN, 6.29e6, 760.0, 1000.0) == pytest.approx(1.86, abs=0.01)


def test_tube_impedance_limits():
    sigma, mur = 6.29e6, 760.0
    rdc = 1.0 / (math.pi * sigma * (R_OUT ** 2 - R_IN ** 2))
    assert em.tube_impedance_ohm_per_m(0.0, R_IN, R_OUT, sigma, mur) == rdc
    assert em.tube_impedance_ohm_per_m(1e-5, R_IN, R_OUT, sigma, mur).real == pytest.approx(rdc, rel=1e-6)
    # thick wall on a large radius (curvature negligible): Z -> (1 + j) rho / (2 pi r delta)
    ri, ro, f = 1.0, 1.01, 200.0        # wall ~19 skin depths
    z = em.tube_impedance_ohm_per_m(f, ri, ro, sigma, mur)
    r_thick = em.thick_wall_resistance_ohm(f, ri, sigma, mur)
    assert z.real == pytest.approx(r_thick, rel=1e-3)
    assert z.imag == pytest.approx(r_thick, rel=1e-3)
    # the paper's pipe: within the curvature correction delta / (2 r_in) ~ 1 %
    z = em.tube_impedance_ohm_per_m(f, R_IN, R_OUT, sigma, mur)
    assert z.real == pytest.approx(em.thick_wall_resistance_ohm(f, R_IN, sigma, mur), rel=0.015)


def test_pipe_resistance_grows_like_sqrt_f_in_thick_wall_regime():
    c = em.HeatTracingCircuit()
    ratio = c.pipe_impedance_ohm(240.0).real / c.pipe_impedance_ohm(60.0).real
    assert ratio == pytest.approx(2.0, rel=0.02)


# --- the Fig. 3 loop ---------------------------------------------------------------
def test_operating_point_consistency():
    c = em.HeatTracingCircuit()
    op = c.operating_point(200.0, current_a=100.0)
    z = c.impedance_ohm(200.0)
    assert op.supply_voltage_v == pytest.approx(100.0 * abs(z), rel=1e-14)
    assert op.power_w == pytest.approx(100.0 ** 2 * z.real, rel=1e-14)
    assert op.power_factor == pytest.approx(z.real / abs(z), rel=1e-14)
    assert op.pipe_power_w + op.cable_power_w == pytest.approx(op.power_w, rel=1e-12)
    assert 23500 < op.power_w < 24500                       # docs/paper.md: ~24 kW per km
    assert 0.5 < op.power_factor < 0.9
    back = c.operating_point(200.0, voltage_v=op.supply_voltage_v)
    assert back.current_a == pytest.approx(100.0, rel=1e-12)
    with pytest.raises(ValueError, match='exactly one'):
        c.operating_point(200.0)


def test_external_inductance_term():
    with_ext = em.HeatTracingCircuit()
    without = em.HeatTracingCircuit(include_external_inductance=False)
    l_ext = em.MU0_H_PER_M / (2 * math.pi) * math.log(R_IN / 0.0031)
    assert em.external_inductance_h_per_m(R_IN, 0.0031) == pytest.approx(l_ext, rel=1e-14)
    dx = with_ext.impedance_ohm(200.0).imag - without.impedance_ohm(200.0).imag
    assert dx == pytest.approx(2 * math.pi * 200.0 * l_ext * 1000.0, rel=1e-12)
    assert with_ext.resistance_ohm(200.0) == without.resistance_ohm(200.0)


def test_field_profile_like_fig2():
    c = em.HeatTracingCircuit()
    i = 100.0
    r = np.array([0.0, c.cable_radius_m, 0.01, R_IN, R_IN + 4.5e-3 / 2, R_OUT, R_OUT + 0.01])
    h, b = c.field_profile(r, 200.0, i)
    assert h[0] == 0.0
    assert h[1] == pytest.approx(i / (2 * math.pi * c.cable_radius_m), rel=1e-9)
    assert h[2] == pytest.approx(i / (2 * math.pi * 0.01), rel=1e-14)
    assert h[3] == pytest.approx(i / (2 * math.pi * R_IN), rel=1e-9)
    assert b[3] == pytest.approx(em.MU0_H_PER_M * 760.0 * h[3], rel=1e-14)   # ~0.57 T on the bore
    delta = em.skin_depth_m(200.0, **STEEL)
    assert h[4] / h[3] == pytest.approx(math.exp(-2.25e-3 / delta), rel=0.1)   # decays like e^(-depth/delta)
    assert h[5] == pytest.approx(0.0, abs=1e-9 * h[3])     # no field outside the pipe
    assert h[6] == 0.0
    # DC profile is the magnetostatic one; a very low frequency approaches it
    h_dc, _ = c.field_profile(r, 0.0, i)
    h_lo, _ = c.field_profile(r, 1e-4, i)
    np.testing.assert_allclose(h_lo, h_dc, rtol=1e-4, atol=1e-9)


# --- PhysicalPower ---------------------------------------------------------------------
def test_physical_power_dc_value_and_monotone():
    nl = em.PhysicalPower(100.0, 300.0)
    assert isinstance(nl, PowerNonlinearity)
    r_dc = (1.0 / (6.29e6 * math.pi * (R_OUT ** 2 - R_IN ** 2))
            + 1.0 / (58e6 * math.pi * 0.0031 ** 2)) * 1000.0
    assert nl.power_w(0.0) == pytest.approx(100.0 ** 2 * r_dc, rel=1e-12)
    assert nl.min_power_w == pytest.approx(nl.power_w(0.0), rel=1e-14)
    f = np.linspace(0, 300, 301)
    assert np.all(np.diff(nl.power_w(f)) > 0)


@pytest.mark.parametrize('f_hz', [0.5, 10.0, 123.4, 200.0, 299.9, 300.0])
def test_physical_power_inverse_round_trip(f_hz):
    nl = em.PhysicalPower(100.0, 300.0)
    assert nl.frequency_hz(nl.power_w(f_hz)) == pytest.approx(f_hz, rel=1e-8, abs=1e-8)


def test_physical_power_inverse_below_dc_power_returns_zero():
    nl = em.PhysicalPower(100.0, 300.0)
    assert nl.frequency_hz(0.0) == 0.0
    assert nl.frequency_hz(0.5 * nl.min_power_w) == 0.0
    out = nl.frequency_hz(np.array([0.0, nl.power_w(100.0), nl.max_power_w]))
    np.testing.assert_allclose(out, [0.0, 100.0, 300.0], rtol=1e-8)


@pytest.mark.parametrize('call, name', [
    (lambda nl: nl.power_w(-1.0), 'frequency_hz'),
    (lambda nl: nl.power_w(301.0), 'frequency_hz'),
    (lambda nl: nl.power_w(float('nan')), 'frequency_hz'),
    (lambda nl: nl.frequency_hz(-1.0), 'power_w'),
    (lambda nl: nl.frequency_hz(1e6), 'power_w'),
])
def test_physical_power_domain_errors(call, name):
    with pytest.raises(ValueError, match=name):
        call(em.PhysicalPower(100.0, 300.0))


def test_physical_power_reaches_80c_over_4c_below_300hz():
    # 76 K of rise needs 76 / k1 = 25.8 kW (k1 = 1/(K pi D L), docs/paper.md)
    need = 76.0 * PipeThermal().loss_coefficient_w_per_k
    assert need == pytest.approx(25.8e3, rel=0.002)
    nl = em.PhysicalPower(100.0, 300.0)
    assert nl.max_power_w > need
    f = nl.frequency_hz(need)
    assert 200.0 < f < 300.0
    assert nl.current_for_power_a(need, 300.0) < 100.0


# --- the physical preset -----------------------------------------------------------------
def test_physical_preset_registered():
    assert 'physical' in preset_names()
    p = get_preset('physical')
    assert isinstance(p, em.PhysicalPreset)
    assert p.ambient_c == 4.0
    nl = p.nonlinearity(300.0)
    assert isinstance(nl, em.PhysicalPower) and nl.current_a == 100.0
    assert p.discrete_model(0.5, 10.0) == PipeThermal().discrete(0.5, 10.0)
    assert p.discrete_model() == PipeThermal().discrete(0.5, 10.0)
    assert p.describe()['current_a'] == 100.0


# --- invalid inputs name the input -----------------------------------------------------
@pytest.mark.parametrize('call, name', [
    (lambda: em.skin_depth_m(200.0, -6.29e6, 760.0), 'conductivity_s_per_m'),
    (lambda: em.skin_depth_m(200.0, 6.29e6, 0.0), 'relative_permeability'),
    (lambda: em.skin_depth_m(float('nan'), 6.29e6, 760.0), 'frequency_hz'),
    (lambda: em.skin_depth_m(-1.0, 6.29e6, 760.0), 'frequency_hz'),
    (lambda: em.flux_coefficients(0.0), 'kr'),
    (lambda: em.flux_coefficients(51.5, 'sqrt2'), 'bessel_argument'),
    (lambda: em.solid_conductor_impedance_ohm_per_m(200.0, 0.0, 58e6), 'radius_m'),
    (lambda: em.solid_conductor_impedance_ohm_per_m(200.0, 0.0031, float('nan')),
     'conductivity_s_per_m'),
    (lambda: em.thick_wall_resistance_ohm(200.0, 0.0, 6.29e6, 760.0), 'inner_radius_m'),
    (lambda: em.tube_impedance_ohm_per_m(200.0, 0.03, 0.02, 6.29e6, 760.0), 'outer_radius_m'),
    (lambda: em.eq5_magnetic_field_a_per_m(0.03, 0.0265, 5e-4), 'r_m'),
    (lambda: em.k0_eq16(6.29e6, 760.0, 0.0265, 0.02, 0.02, 1000.0, -1.0), 'current_a'),
    (lambda: em.HeatTracingCircuit(cable_radius_m=0.03), 'cable_radius_m'),
    (lambda: em.HeatTracingCircuit(length_m=0.0), 'length_m'),
    (lambda: em.HeatTracingCircuit(pipe_model='thin'), 'pipe_model'),
    (lambda: em.PhysicalPower(current_a=-5.0), 'current_a'),
    (lambda: em.PhysicalPower(f_max_hz=0.0), 'f_max_hz'),
    (lambda: em.em_summary(200.0, radius_m=0.0), 'radius_m'),
])
def test_invalid_inputs_name_the_input(call, name):
    with pytest.raises(ValueError, match=name):
        call()
