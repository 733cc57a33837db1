"""The static power curve commissioning fits to measured power: the square law where
it holds, the offset power law on the physical preset's I^2 R_ac(f)."""

import numpy as np
import pytest

from skintrace_bringup.cli import CliError
from skintrace_bringup.commissioning import fit_static_curve
from skintrace_plant.presets import get_preset


def test_square_law_is_recognised():
    f = np.repeat([0.0, 80.0, 120.0, 160.0, 200.0], 5)
    k0, curve, note = fit_static_curve(f, 0.67 * f ** 2, 300.0)
    assert curve is None and k0 == pytest.approx(0.67) and 'square law' in note


def test_physical_curve_gets_the_parametric_family():
    nl = get_preset('physical').nonlinearity(300.0)
    f = np.repeat([0.0, 50.0, 75.0, 100.0, 130.0, 160.0], 4)
    p = nl.power_w(f)
    k0, curve, note = fit_static_curve(f, p, 300.0)
    assert curve['type'] == 'offset_power_law' and 'parametric family' in note
    fit = curve['p0_w'] + curve['c_w'] * f ** curve['alpha']
    # within 1 % of the truth over the frequencies the experiment used (oracle: PhysicalPower)
    assert np.max(np.abs(fit - p) / p) < 0.01
    assert curve['p0_w'] == pytest.approx(nl.power_w(0.0), rel=0.02)


def test_constant_data_is_one_clear_error():
    with pytest.raises(CliError, match='constant'):
        fit_static_curve(np.full(20, 100.0), np.full(20, 6700.0), 300.0)
