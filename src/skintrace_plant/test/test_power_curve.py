"""The identified static curve P = p0 + c f^alpha and its place in a model file."""

import numpy as np
import pytest

from skintrace_plant.nonlinearity import OffsetPowerLaw
from skintrace_plant.presets import HammersteinPreset, load_model_file


def test_offset_power_law_values_and_inverse():
    nl = OffsetPowerLaw(1000.0, 2.0, 1.5, 300.0)
    assert nl.power_w(0.0) == pytest.approx(1000.0)
    assert nl.power_w(100.0) == pytest.approx(1000.0 + 2.0 * 1000.0)   # 100^1.5 = 1000
    f = np.linspace(0.0, 300.0, 31)
    np.testing.assert_allclose(nl.frequency_hz(nl.power_w(f)), f, atol=1e-9)
    assert nl.frequency_hz(500.0) == 0.0          # below P(0): the least power, 0 Hz
    with pytest.raises(ValueError):
        OffsetPowerLaw(-1.0, 2.0, 1.5)


def test_model_file_round_trip_with_a_power_curve(tmp_path):
    import yaml
    curve = {'type': 'offset_power_law', 'p0_w': 7600.0, 'c_w': 660.0, 'alpha': 0.61}
    pre = HammersteinPreset('x', 1.9, -0.23, 0.0023, 6, power_curve=curve)
    path = tmp_path / 'm.yaml'
    path.write_text(yaml.safe_dump({'model': pre.to_dict()}))
    back = load_model_file(str(path))
    nl = back.nonlinearity(300.0)
    assert isinstance(nl, OffsetPowerLaw)
    assert nl.power_w(200.0) == pytest.approx(7600.0 + 660.0 * 200.0 ** 0.61)
    with pytest.raises(ValueError):
        HammersteinPreset('x', 1.9, -0.23, 0.0023, 6, power_curve={'type': 'spline'})
