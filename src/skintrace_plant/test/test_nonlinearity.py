"""Static nonlinearity P = F(f) and its inverse, for every implementation.

docs/paper.md (C1 and section 2): k0 = 0.67 W/Hz^2, inverse 1.2217 sqrt(P); the printed inverse
1.49 sqrt(P) belongs to k0 = 0.45; 80 C on G(z) needs 26.76 kW -> 199.8 Hz.
"""

import math

import numpy as np
import pytest

from skintrace_plant.electromagnetics import PhysicalPower  # noqa: E402
from skintrace_plant.nonlinearity import (  # noqa: E402
    PAPER_K0_W_PER_HZ2, PAPER_PRINTED_INVERSE_GAIN, QuadraticPower)

MODELS = {
    'quadratic': lambda: QuadraticPower(0.67, 300.0),
    'physical': lambda: PhysicalPower(100.0, 300.0),
}


@pytest.fixture(params=sorted(MODELS))
def nl(request):
    return MODELS[request.param]()


def test_paper_values():
    q = QuadraticPower()
    assert q.k0_w_per_hz2 == PAPER_K0_W_PER_HZ2 == 0.67
    assert q.power_w(200.0) == pytest.approx(26800.0, rel=1e-14)
    assert q.inverse_gain == pytest.approx(1.2217, abs=5e-5)              # docs/paper.md, C1
    assert q.max_power_w == pytest.approx(0.67 * 300.0 ** 2, rel=1e-14)
    assert q.power_w(0.0) == 0.0 and q.frequency_hz(0.0) == 0.0


def test_printed_inverse_belongs_to_k0_045():
    q = QuadraticPower.from_inverse_gain(PAPER_PRINTED_INVERSE_GAIN)
    assert q.k0_w_per_hz2 == pytest.approx(0.45, abs=0.001)              # docs/paper.md, C1
    assert q.frequency_hz(10000.0) == pytest.approx(1.49 * 100.0, rel=1e-12)


def test_eighty_degrees_needs_199_8_hz():
    p = 80.0 / (0.0023 / (1 - 0.2308))
    assert p == pytest.approx(26.76e3, abs=10.0)   # docs/paper.md: 26.76 kW (26754.8 exactly)
    assert QuadraticPower().frequency_hz(p) == pytest.approx(199.8, abs=0.05)


@pytest.mark.parametrize('f_hz', [1.0, 77.7, 200.0, 300.0])
def test_round_trip_f_p_f(nl, f_hz):
    assert nl.frequency_hz(nl.power_w(f_hz)) == pytest.approx(f_hz, rel=1e-8, abs=1e-8)


def test_round_trip_p_f_p(nl):
    p = np.linspace(max(getattr(nl, 'min_power_w', 0.0), 1.0), nl.max_power_w, 9)
    np.testing.assert_allclose(nl.power_w(nl.frequency_hz(p)), p, rtol=1e-9)


def test_arrays_keep_shape_scalars_stay_float(nl):
    f = np.array([[10.0, 20.0], [30.0, 40.0]])
    assert nl.power_w(f).shape == (2, 2)
    assert isinstance(nl.power_w(10.0), float)
    assert isinstance(nl.frequency_hz(nl.max_power_w / 2), float)


def test_monotone_increasing(nl):
    f = np.linspace(0.0, nl.f_max_hz, 200)
    assert np.all(np.diff(nl.power_w(f)) > 0)


@pytest.mark.parametrize('bad', [-1.0, 300.5, float('nan'), float('inf')])
def test_frequency_domain_errors(nl, bad):
    with pytest.raises(ValueError, match='frequency_hz'):
        nl.power_w(bad)


@pytest.mark.parametrize('scale', [-0.01, 1.01])
def test_power_domain_errors(nl, scale):
    with pytest.raises(ValueError, match='power_w'):
        nl.frequency_hz(scale * nl.max_power_w)


def test_max_power_is_accepted_with_rounding(nl):
    assert nl.frequency_hz(nl.max_power_w) == pytest.approx(nl.f_max_hz, rel=1e-9)


@pytest.mark.parametrize('f, expect, clipped', [(-5.0, 0.0, True), (150.0, 150.0, False),
                                                 (400.0, 300.0, True)])
def test_clip_frequency(nl, f, expect, clipped):
    assert nl.clip_frequency_hz(f) == (expect, clipped)


def test_clip_nan_raises(nl):
    with pytest.raises(ValueError, match='NaN'):
        nl.clip_frequency_hz(float('nan'))


def test_describe(nl):
    d = nl.describe()
    assert d['type'] == nl.name and d['f_max_hz'] == 300.0


def test_physical_inverse_rule_below_dc_power():
    nl = PhysicalPower(100.0, 300.0)
    assert nl.power_w(0.0) == nl.min_power_w > 0          # DC power, not 0
    for p in (0.0, 0.999 * nl.min_power_w, nl.min_power_w):
        assert nl.frequency_hz(p) == 0.0


def test_physical_grows_much_slower_than_f_squared():
    nl = PhysicalPower(100.0, 300.0)
    # f x4 (60 -> 240 Hz): quadratic x16; physical about x2 above the DC part
    ratio = nl.power_w(240.0) / nl.power_w(60.0)
    assert 1.5 < ratio < 2.2
    assert QuadraticPower().power_w(240.0) / QuadraticPower().power_w(60.0) == pytest.approx(16.0)


@pytest.mark.parametrize('kwargs, name', [
    (dict(k0_w_per_hz2=0.0), 'k0_w_per_hz2'),
    (dict(k0_w_per_hz2=float('nan')), 'k0_w_per_hz2'),
    (dict(f_max_hz=-1.0), 'f_max_hz'),
])
def test_quadratic_constructor_errors(kwargs, name):
    with pytest.raises(ValueError, match=name):
        QuadraticPower(**kwargs)


def test_inverse_gain_constructor_error():
    with pytest.raises(ValueError, match='gain_hz_per_sqrt_w'):
        QuadraticPower.from_inverse_gain(0.0)


def test_physical_current_scales_power_quadratically():
    a, b = PhysicalPower(100.0, 300.0), PhysicalPower(50.0, 300.0)
    assert a.power_w(123.0) == pytest.approx(4 * b.power_w(123.0), rel=1e-12)
    assert math.isclose(a.min_power_w, 4 * b.min_power_w, rel_tol=1e-12)
