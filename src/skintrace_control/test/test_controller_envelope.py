"""The controller's and the exciter's safety envelopes, on hand-worked values (pure)."""

import pytest

from skintrace_control.controller_params import CONTROLLER_ENVELOPE, LADRC_CONTROLLER
from skintrace_control.exciter_params import EXCITER
from skintrace_infra.params import Rule


def _broken(values, schema=LADRC_CONTROLLER):
    return [name for name, _ in schema.envelope_violations(values)]


def test_the_shipped_defaults_are_inside_the_envelope():
    # 80 C: alarms at 60 and 95 C, trip 110 C, valid -40..250 C
    assert _broken({}) == []
    assert _broken({'power_min_w': 0.0, 'power_max_w': 60300.0}) == []
    assert _broken({}, EXCITER) == []


@pytest.mark.parametrize('values, rule, words', [
    # 120 + 15 = 135 C >= 110 C
    ({'setpoint_c': 120.0}, 'alarm_band_below_trip', '= 135 C must lie below trip_c (110 C)'),
    # 100 + 15 = 115 C >= 105 C
    ({'setpoint_c': 100.0, 'trip_c': 105.0}, 'alarm_band_below_trip', '115 C'),
    # exactly at the trip: not below it
    ({'setpoint_c': 95.0}, 'alarm_band_below_trip', '110 C must lie below'),
    # absolute alarms: high 95 C < trip 90 C fails
    ({'high_alarm_above_setpoint_k': 0.0, 'trip_c': 90.0}, 'alarm_band_below_trip',
     'high_alarm_c = 95 C'),
    # 0 - 20 = -20 C <= valid_min 0 C
    ({'setpoint_c': 0.0, 'valid_min_c': 0.0}, 'alarm_band_above_valid_min', '-20 C'),
    # absolute alarms 60..95 C and a setpoint of 50 C: in permanent low alarm
    ({'setpoint_c': 50.0, 'low_alarm_below_setpoint_k': 0.0,
      'high_alarm_above_setpoint_k': 0.0}, 'setpoint_inside_alarm_band', 'setpoint_c (50 C)'),
    ({'trip_c': 120.0, 'valid_max_c': 115.0}, 'trip_within_valid_range', 'valid_max_c (115 C)'),
    # band 60..95 C is 35 K wide
    ({'alarm_hysteresis_c': 35.0}, 'hysteresis_inside_alarm_band', '35 K'),
    ({'power_min_w': 500.0, 'power_max_w': 500.0}, 'power_limits_ordered', 'power_max_w (500 W)'),
    # the operating modes: 80 + 10 + 1 = 91 C, + 15 K = 106 C >= trip 105 C
    ({'protection_c': 80.0, 'margin_k': 10.0, 'setpoint_c': 60.0, 'trip_c': 105.0},
     'shutdown_hold_below_trip', '= 91 C) plus the alarm band high_alarm_above_setpoint_k '
     '(15 K) = 106 C must lie below trip_c (105 C)'),
    # 25 + 5 = 30 C <= valid_min 30 C
    ({'valid_min_c': 30.0}, 'shutdown_hold_below_trip', '= 30 C) must lie above valid_min_c'),
    # 100 + 15 = 115 C >= 110 C (the maintain setpoint 80 C is fine)
    ({'restart_c': 100.0}, 'preheat_target_below_trip', '(100 C) plus the alarm band'),
    # exactly at the trip
    ({'restart_c': 95.0}, 'preheat_target_below_trip', '= 110 C must lie below trip_c'),
    # a restart at 28 C, below the hold's 30 C
    ({'restart_c': 28.0}, 'preheat_target_below_trip', 'must lie above protection_c + margin_k '
     '(30 C)'),
])
def test_each_rule_refuses_with_its_name_and_the_numbers(values, rule, words):
    found = dict(LADRC_CONTROLLER.envelope_violations(values))
    assert rule in found, found
    assert words in found[rule], found[rule]


def test_the_mode_rules_follow_the_limits_the_modes_apply():
    """Outside oracle: OperatingModes' own numbers. The preheat rule breaks exactly when
    the high alarm the preheat hands the supervision is at or above trip_c (110 C); the
    hold rule exactly when the hold's setpoint (hold_c) plus the 15 K band is."""
    from skintrace_control.operating_modes import OperatingModeConfig, OperatingModes
    for restart_c in (85.0, 94.9, 95.0, 100.0):
        modes = OperatingModes(OperatingModeConfig(restart_c=restart_c),
                               high_alarm_above_setpoint_k=15.0)
        modes.set_mode('preheat')
        high_c = modes.update(0.0, [restart_c], 80.0).high_alarm_c
        broken = 'preheat_target_below_trip' in _broken({'restart_c': restart_c})
        assert broken == (high_c >= 110.0), (restart_c, high_c)
    for protection_c in (60.0, 88.9, 89.0, 95.0):
        cfg = OperatingModeConfig(protection_c=protection_c)
        broken = 'shutdown_hold_below_trip' in _broken({'protection_c': protection_c})
        assert broken == (cfg.hold_c + 15.0 >= 110.0), protection_c
    assert [p for p in (60.0, 88.9, 89.0, 95.0)
            if 'shutdown_hold_below_trip' in _broken({'protection_c': p})] == [89.0, 95.0]


def test_a_rule_whose_value_is_not_known_offline_is_not_judged():
    # power_min_w has a derived default (None offline): the power rule waits for it
    assert _broken({'power_max_w': 1.0}) == []


def test_the_exciter_limit_must_lie_above_its_setpoint():
    found = dict(EXCITER.envelope_violations({'setpoint_c': 90.0, 'max_temperature_c': 90.0}))
    assert 'limit_above_setpoint' in found


def test_a_rule_added_by_name_is_judged_beside_the_others():
    rule = Rule('limiter_above_trip_test', 'a limiter limit above trip_c',
                lambda v: None if v['trip_c'] < 105.0 else 'trip_c must stay below 105 C',
                ('trip_c',))
    CONTROLLER_ENVELOPE.add(rule)
    try:
        assert 'limiter_above_trip_test' in _broken({})
        with pytest.raises(ValueError, match='exists already'):
            CONTROLLER_ENVELOPE.add(rule)
    finally:
        CONTROLLER_ENVELOPE.remove('limiter_above_trip_test')
    assert _broken({}) == []
