"""skintrace_infra.diagnostics: the status of each node from its state (pure, no
rclpy): level precedence, the trip's measured value and cause, key-values with
units, names "<node>: circuit <circuit>". The levels are checked against the
numeric constants of diagnostic_msgs/DiagnosticStatus when that package imports."""

import math

import pytest

from skintrace_infra import diagnostics as d


def ctl(**kw):
    base = dict(mode='run', measurement_c=80.0, setpoint_c=80.0)
    base.update(kw)
    return d.controller_status('ladrc_controller', 'main', **base)


def test_levels_match_diagnostic_msgs():
    msgs = pytest.importorskip('diagnostic_msgs.msg', reason='diagnostic_msgs not installed')
    S = msgs.DiagnosticStatus
    assert (d.OK, d.WARN, d.ERROR, d.STALE) == tuple(ord(x) for x in (S.OK, S.WARN, S.ERROR, S.STALE))


def test_controller_ok_has_the_key_values_with_units():
    s = ctl(power_w=120.5, applied_power_w=120.5, converter_power_w=120.5,
            converter_feedback=True, stamp_s=1230.0)
    assert s.level == d.OK
    assert s.name == 'ladrc_controller: circuit main' and s.hardware_id == 'main'
    keys = [k for k, _ in s.values]
    for k in ('temperature_c', 'setpoint_c', 'mode', 'alarm', 'trip_cause', 'power_w',
              'converter_power_w', 'link_ready'):
        assert k in keys
    assert s.value('temperature_c') == '80' and s.value('alarm') == 'none'
    assert s.value('converter_feedback') == 'true' and s.value('stamp_s') == '1230.000'


def test_trip_is_error_with_measured_value_and_cause():
    s = ctl(mode='tripped', measurement_c=111.25, trip=True, alarm_high=True,
            trip_cause='over-temperature: measured 110.5 degC >= trip_c 110 degC',
            trip_temperature_c=110.5)
    assert s.level == d.ERROR
    assert '110.5' in s.message and 'TRIP' in s.message
    assert s.value('trip_temperature_c') == '110.5'
    assert s.value('trip_cause').startswith('over-temperature')
    assert s.value('alarm') == 'trip,high_temperature'


def test_precedence_trip_over_sensor_over_link_over_alarms():
    assert ctl(trip=True, sensor_failure=True, alarm_low=True).level == d.ERROR
    assert 'TRIP' in ctl(trip=True, sensor_failure=True).message
    assert ctl(sensor_failure=True, mode='safe_hold', alarm_low=True).level == d.ERROR
    assert ctl(sensor_failure=True, mode='safe_hold', stale_data=True).level == d.STALE
    w = ctl(mode='wait_link', link_ready=False)
    assert w.level == d.WARN and 'converter' in w.message and w.value('link_ready') == 'false'
    assert ctl(mode='init', measurement_c=math.nan).level == d.STALE
    assert ctl(alarm_high=True, measurement_c=96.0).level == d.WARN
    low = ctl(alarm_low=True, measurement_c=70.0)
    assert low.level == d.WARN and 'low temperature' in low.message


def test_cleared_trip_carries_no_cause():
    s = ctl(trip=False, trip_cause='stale text', trip_temperature_c=111.0)
    assert s.value('trip_cause') == '' and s.value('trip_temperature_c') == 'nan'


def test_bad_numbers_do_not_raise():
    s = ctl(measurement_c=float('nan'), setpoint_c=None, power_w='x')
    assert s.value('temperature_c') == 'nan' and s.value('power_w') == 'nan'


def test_commander_levels():
    def cs(**kw):
        base = dict(started=True, watchdog=False, frequency_hz=200.0, requested_power_w=26800.0,
                    expected_power_w=26800.0)
        base.update(kw)
        return d.commander_status('frequency_commander', 'c1', **base)
    assert cs().level == d.OK
    wd = cs(watchdog=True, frequency_hz=0.0)
    assert wd.level == d.ERROR and wd.value('alarm') == 'watchdog'
    assert cs(started=False).level == d.STALE
    assert cs(limited=True).level == d.WARN
    assert cs(mode='tripped').level == d.ERROR
    assert cs().name == 'frequency_commander: circuit c1'


def test_converter_levels():
    def vs(**kw):
        base = dict(started=True, watchdog=False, waiting_command=False, frequency_hz=150.0,
                    power_w=15075.0, temperature_c=79.9)
        base.update(kw)
        return d.converter_status('pipe_plant', 'main', **base)
    assert vs().level == d.OK
    assert vs(watchdog=True).level == d.ERROR
    assert vs(started=False).level == d.STALE
    assert vs(waiting_command=True).level == d.WARN
    assert vs(waiting_command=True).value('alarm') == 'command_timeout'
    assert vs(limited=True).level == d.WARN


def test_circuit_of_namespace():
    assert d.circuit_of('/') == 'main'
    assert d.circuit_of('/circuit_2') == 'circuit_2'
    assert d.circuit_of('') == 'main'
