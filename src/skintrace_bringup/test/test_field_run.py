"""up's field summary: metrics from the measured temperature (hand-made records) and
the field counters from the bridges' diagnostics."""

import math

import pytest

from skintrace_bringup.field_run import MEASURED, field_counters, field_summary

S = 10 ** 10   # 10 s in ns


def test_summary_from_measured_temperature():
    temps = {k * S: (20.0 if k < 2 else 80.0) for k in range(10)}
    temps[5 * S] = math.nan                      # a failed sample: left out, counted
    applied = {k * S: (150.0, 15000.0) for k in range(9)}   # the last report not yet in
    setpoints = {k * S: (80.0, 'run') for k in range(10)}
    s = field_summary(temps, applied, setpoints)
    assert s['temperature_source'] == MEASURED
    assert s['steps'] == 10 and s['invalid_samples'] == 1
    assert s['settling_time_s'] == pytest.approx(20.0)
    assert s['final_measured_c'] == 80.0 and s['setpoint_c'] == 80.0
    assert s['final_frequency_hz'] == 150.0        # held from the report before
    assert s['reported_intervals'] == 8


def test_summary_without_setpoint_and_too_few_samples():
    s = field_summary({0: 20.0, S: 21.0}, {}, {})
    assert s['settling_time_s'] is None and 'setpoint_unknown' in s
    assert field_summary({0: 20.0}, {}, {})['steps'] == 1


def test_field_counters_sum_the_bridges():
    diags = {
        'converter_bridge: circuit main': {'requests': '10', 'errors': '1', 'reconnects': '2',
                                           'round_trip_p99_ms': '3.5', 'link': 'up'},
        'temperature_bridge: circuit main': {'requests': '5', 'errors': '0', 'reconnects': '1',
                                             'round_trip_p99_ms': 'nan', 'link': 'up'},
        'ladrc_controller: circuit main': {'requests': '99'},
    }
    f = field_counters(diags)
    assert (f['requests'], f['errors'], f['reconnects']) == (15, 1, 3)
    assert f['round_trip_p99_ms'] == 3.5
    assert set(f['bridges']) == {'converter_bridge', 'temperature_bridge'}
