"""FrequencyCommander: the inverse (1.2217 sqrt(P) and the paper's printed 1.49 sqrt(P)),
clip, slew (soft start), NaN and negative requests, watchdog zero."""

import math

import pytest

from skintrace_plant.nonlinearity import QuadraticPower
from skintrace_control.commander import FrequencyCommander

NL = QuadraticPower(0.67, 300.0)


def make(slew=None, inverse='model'):
    return FrequencyCommander(NL, slew, 10.0, inverse=inverse)


def test_model_inverse_gain_is_1_2217():
    # docs/paper.md, C1: the inverse of P = 0.67 f^2 is f = (1 / sqrt(0.67)) sqrt(P) = 1.2217 sqrt(P)
    assert 1 / math.sqrt(0.67) == pytest.approx(1.2217, abs=1e-4)
    c = make()
    for p in (100.0, 10000.0, 26754.0):
        out = c.command(p)
        assert out.frequency_hz == pytest.approx(1.2217 * math.sqrt(p), rel=1e-4)
        assert out.expected_power_w == pytest.approx(p, rel=1e-12)
        assert not out.limited and out.reason == ''
    assert c.command(26754.0).frequency_hz == pytest.approx(199.8, abs=0.05)   # "200 Hz holds 80 C"


def test_paper_printed_inverse_delivers_about_1_49_times_the_request():
    c = make(inverse='paper_printed')
    out = c.command(10000.0)
    assert out.frequency_hz == pytest.approx(1.49 * 100.0, rel=1e-12)
    # expected power is the true model's 0.67 f^2, not the request
    assert out.expected_power_w == pytest.approx(0.67 * 149.0 ** 2, rel=1e-12)
    assert out.expected_power_w / 10000.0 == pytest.approx(1.49 ** 2 * 0.67, rel=1e-12)


@pytest.mark.parametrize('inverse', ['model', 'paper_printed'])
def test_clip_at_f_max(inverse):
    c = make(inverse=inverse)
    out = c.command(1e6)
    assert out.frequency_hz == 300.0
    assert out.expected_power_w == pytest.approx(0.67 * 300.0 ** 2)
    assert out.limited and 'above_max' in out.reason
    assert out.requested_power_w == 1e6


def test_negative_request_gives_zero():
    c = make()
    out = c.command(-500.0)
    assert out.frequency_hz == 0.0 and out.expected_power_w == 0.0
    assert out.limited and out.reason == 'negative_request'


@pytest.mark.parametrize('bad', [float('nan'), None, 'x'])
def test_nan_request_switches_off_at_once(bad):
    c = make(slew=1.0)
    c.reset(200.0)
    out = c.command(bad)
    assert out.frequency_hz == 0.0 and out.expected_power_w == 0.0   # bypasses the slew limit
    assert out.limited and out.reason == 'nan_request'
    assert math.isnan(out.requested_power_w)


def test_slew_limits_soft_start_and_both_directions():
    c = make(slew=2.0)                       # 2 Hz/s * 10 s = 20 Hz per sample
    fs = [c.command(26754.0).frequency_hz for _ in range(12)]
    assert fs[:3] == pytest.approx([20.0, 40.0, 60.0])
    assert fs[-1] == pytest.approx(199.83, abs=0.01)
    assert all(b - a <= 20.0 + 1e-12 for a, b in zip(fs, fs[1:]))
    out = c.command(0.0)
    assert out.frequency_hz == pytest.approx(fs[-1] - 20.0) and out.reason == 'slew'


def test_zero_bypasses_slew():
    c = make(slew=0.1)
    c.reset(250.0)
    out = c.zero()
    assert out.frequency_hz == 0.0 and out.limited and out.reason == 'zero'
    assert c.command(1e6).frequency_hz == pytest.approx(1.0)   # and starts again softly


def test_invalid_construction_and_reset():
    with pytest.raises(ValueError, match='inverse'):
        FrequencyCommander(NL, None, 10.0, inverse='exact')
    with pytest.raises(ValueError, match='slew'):
        FrequencyCommander(NL, -1.0, 10.0)
    with pytest.raises(ValueError, match='frequency_hz'):
        make().reset(400.0)
