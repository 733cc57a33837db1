"""Plant presets: the paper's printed model, flow scaling, model files, physical.

docs/paper.md: Eqs. 28-29 (k0 = 0.67,
a1 = -0.2308, b1 = 0.0023, d = 6 at h = 10 s, 0.5 m/s); 80 C on G(z) needs
26.76 kW, i.e. 199.8 Hz.
"""


import pytest
import yaml

from skintrace_plant.electromagnetics import PhysicalPower, PhysicalPreset  # noqa: E402
from skintrace_plant import presets  # noqa: E402
from skintrace_plant.nonlinearity import QuadraticPower  # noqa: E402
from skintrace_plant.presets import (  # noqa: E402
    PAPER, HammersteinPreset, get_preset, load_model_file, preset_names, register_preset,
    steady_state_power_w)
from skintrace_plant.thermal import PipeThermal  # noqa: E402


def test_paper_preset_is_eq28_29_bit_for_bit():
    p = get_preset('paper')
    assert p is PAPER
    m = p.discrete_model()
    assert (m.a1, m.b1, m.d, m.sample_period_s) == (-0.2308, 0.0023, 6, 10.0)
    assert p.discrete_model(0.5, 10.0) is m
    nl = p.nonlinearity(300.0)
    assert isinstance(nl, QuadraticPower) and nl.k0_w_per_hz2 == 0.67
    assert p.ambient_c == 0.0                     # docs/paper.md, C7: rise read as temperature


def test_paper_holds_80c_at_199_8_hz():
    p = steady_state_power_w(PAPER, 80.0)
    assert p == pytest.approx(26.76e3, abs=10.0)  # docs/paper.md: 26.76 kW (26754.8 exactly)
    assert PAPER.nonlinearity().frequency_hz(p) == pytest.approx(199.8, abs=0.05)


@pytest.mark.parametrize('v', [0.3, 0.8, 1.0])
def test_paper_flow_scaling_keeps_gain_scales_tau(v):
    nominal = PAPER.discrete_model()
    m = PAPER.discrete_model(v)
    assert m.gain_k_per_w == pytest.approx(nominal.gain_k_per_w, rel=1e-12)
    assert m.time_constant_s == pytest.approx(nominal.time_constant_s * v / 0.5, rel=1e-12)
    assert m.d == 6


def test_paper_other_sample_period():
    m = PAPER.discrete_model(0.5, 20.0)
    assert m.d == 3
    assert m.time_constant_s == pytest.approx(PAPER.discrete_model().time_constant_s, rel=1e-12)
    with pytest.raises(ValueError, match='dead_time_s'):
        PAPER.discrete_model(0.5, 7.0)


def test_preset_names_and_unknown():
    assert {'paper', 'physical'} <= set(preset_names())
    with pytest.raises(ValueError, match='unknown plant preset'):
        get_preset('nope')
    with pytest.raises(ValueError, match='does not exist'):
        get_preset('/no/such/model.yaml')


def test_register_preset():
    custom = HammersteinPreset('custom_test', 0.5, -0.3, 0.002, 5)
    register_preset('custom_test', lambda: custom)
    try:
        assert get_preset('custom_test') is custom
        assert 'custom_test' in preset_names()
    finally:
        presets._REGISTRY.pop('custom_test', None)   # leave the registry as found


def test_model_file_round_trip(tmp_path):
    src = HammersteinPreset('identified', 0.6704, -0.2289, 0.0029, 6, source='Tab. 2, noise 0.4')
    path = tmp_path / 'model.yaml'
    path.write_text(yaml.safe_dump({'model': src.to_dict()}))
    back = get_preset(str(path))
    assert back.to_dict() == src.to_dict()
    assert load_model_file(str(path)).discrete_model() == src.discrete_model()


def test_model_file_missing_field(tmp_path):
    path = tmp_path / 'bad.yaml'
    path.write_text(yaml.safe_dump({'model': {'a1': -0.2, 'b1': 0.002, 'd': 6}}))
    with pytest.raises(ValueError, match='k0_w_per_hz2'):
        load_model_file(str(path))


@pytest.mark.parametrize('kwargs, name', [
    (dict(k0_w_per_hz2=-1.0), 'k0_w_per_hz2'),
    (dict(a1=0.0), 'a1'),
    (dict(a1=0.2), 'a1'),
    (dict(b1=0.0), 'b1'),
    (dict(nominal_velocity_m_s=0.0), 'nominal_velocity_m_s'),
    (dict(ambient_c=float('nan')), 'ambient_c'),
])
def test_hammerstein_preset_validation(kwargs, name):
    base = dict(name='x', k0_w_per_hz2=0.67, a1=-0.2308, b1=0.0023, d=6)
    base.update(kwargs)
    with pytest.raises(ValueError, match=name):
        HammersteinPreset(**base)


def test_physical_preset():
    p = get_preset('physical')
    assert isinstance(p, PhysicalPreset) and p.name == 'physical'
    assert p.ambient_c == 4.0
    assert p.current_a == 100.0
    nl = p.nonlinearity(300.0)
    assert isinstance(nl, PhysicalPower)
    assert p.nonlinearity(300.0) is nl                      # built once per f_max
    for v in (0.3, 0.5, 0.8):
        assert p.discrete_model(v, 10.0) == PipeThermal().discrete(v, 10.0)
    # 80 C over 4 C seawater is reachable below f_max (module doc of PhysicalPreset)
    need = steady_state_power_w(p, 76.0)
    assert nl.min_power_w < need < nl.max_power_w
    assert nl.frequency_hz(need) == pytest.approx(237.0, abs=0.5)


def test_physical_preset_other_current_and_validation():
    p = PhysicalPreset(current_a=80.0)
    assert p.nonlinearity().current_a == 80.0
    assert steady_state_power_w(p, 76.0) > p.nonlinearity(300.0).max_power_w   # 80 A too little
    with pytest.raises(ValueError, match='current_a'):
        PhysicalPreset(current_a=0.0)


def test_a_model_inline_loads_as_the_file_does(tmp_path):
    """model_inline writes one flow mapping; get_preset takes it back with the same
    coefficients and curve as the model file it came from; a broken one is refused."""
    from skintrace_plant.presets import HammersteinPreset, get_preset, model_inline
    pre = HammersteinPreset('commissioned', 0.67, -0.7513, 0.001102, 13, ambient_c=-0.32,
                            power_curve={'type': 'offset_power_law', 'p0_w': 7600.0,
                                         'c_w': 0.5, 'alpha': 2.1})
    text = model_inline(pre)
    assert '\n' not in text and text.startswith('{')
    back = get_preset(text)
    assert back.to_dict() == pre.to_dict()
    assert back.nonlinearity(300.0).power_w(150.0) == pre.nonlinearity(300.0).power_w(150.0)
    for bad in ('{a1: [', '{type: other}', '{a1: -0.5}'):
        with pytest.raises(ValueError):
            get_preset(bad)
