"""Temperature inputs and the vote: status bits, NaN with the cause, median and 2oo3."""

import math

import pytest

from skintrace_field.profile import load_profile
from skintrace_field.voting import InputReading, read_inputs, vote


def r(v):
    return InputReading(v)


def test_status_bits_and_values():
    p = load_profile('generic')
    blocks = {'temperature': [805], 'temperature_2': [801], 'temperature_3': [0x7FFF],
              'temperature_status': [0b0001 << 8]}      # input 3: open circuit
    got = read_inputs(p, blocks)
    assert got[0].value_c == 80.5 and got[1].value_c == 80.1
    assert math.isnan(got[2].value_c) and got[2].cause == 'input 3: open circuit'
    blocks['temperature_status'] = [0b0110]            # input 1: short circuit, out of range
    assert read_inputs(p, blocks)[0].cause == 'input 1: out of range, short circuit'


def test_failed_read_gives_nan_with_cause():
    p = load_profile('generic')
    got = read_inputs(p, {'_error': 'timeout after 0.2 s'})
    assert all(math.isnan(g.value_c) and 'timeout' in g.cause for g in got)


def test_median_three_and_two():
    assert vote([r(80.0), r(81.0), r(90.0)]).value_c == 81.0
    v = vote([r(80.0), r(81.0)])
    assert v.value_c == 80.5 and not v.disagreement


def test_disagreement_alarm():
    v = vote([r(80.0), r(85.0)], band_k=2.0)
    assert v.disagreement and 'disagree by 5.00 K' in v.alarms[0]


def test_one_of_three_failed_carries_on():
    v = vote([r(80.0), InputReading(math.nan, 'input 2: open circuit'), r(80.4)])
    assert v.value_c == pytest.approx(80.2) and v.used == (0, 2)
    assert 'input 2: open circuit' in v.alarms


def test_2oo3_leaves_out_the_outlier_and_needs_two():
    v = vote([r(80.0), r(80.5), r(95.0)], '2oo3', 2.0)
    assert v.value_c == 80.25 and v.used == (0, 1) and v.disagreement
    v = vote([r(80.0), InputReading(math.nan, 'x'), InputReading(math.nan, 'y')], '2oo3')
    assert math.isnan(v.value_c) and any('only 1 valid' in a for a in v.alarms)
    v = vote([r(60.0), r(80.0), r(100.0)], '2oo3', 2.0)
    assert math.isnan(v.value_c) and any('no two inputs agree' in a for a in v.alarms)


def test_single_input():
    assert vote([r(42.0)]).value_c == 42.0
    assert math.isnan(vote([InputReading(math.nan, 'input 1: open circuit')]).value_c)
    with pytest.raises(ValueError, match='voting must be one of'):
        vote([r(1.0)], 'mean')
