"""Operating modes and the no-touch time, pure; and the shutdown scenario in process."""

import math

import numpy as np
import pytest

from skintrace_control.operating_modes import (OperatingModeConfig, OperatingModes,
                                               no_touch_time_s)

CFG = OperatingModeConfig(protection_c=25.0, margin_k=5.0, hold_offset_k=1.0,
                          preheat_rate_k_per_h=15.0, ambient_c=4.0,
                          cooldown_time_constant_s=22272.0)


def test_no_touch_time_by_hand():
    # 80 C to 25 C over 4 C seawater: tau ln(76 / 21)
    assert no_touch_time_s(80.0, 25.0, 4.0, 22272.0) == pytest.approx(22272.0 * math.log(76 / 21))
    assert no_touch_time_s(24.0, 25.0, 4.0, 22272.0) == 0.0
    assert no_touch_time_s(30.0, 3.0, 4.0, 22272.0) is None


def test_maintain_is_the_setpoint_and_the_supervision_alarms():
    m = OperatingModes(CFG)
    tg = m.update(0.0, [70.0, 72.0], 80.0)
    assert (tg.setpoint_c, tg.control_c, tg.low_alarm_c, tg.high_alarm_c) == (80.0, 70.0, None,
                                                                              None)
    assert m.update(10.0, [70.0], 85.0).setpoint_c == 85.0     # a setpoint change steps


def test_shutdown_hold_targets_protection_plus_margin_and_moves_the_low_alarm():
    m = OperatingModes(CFG)
    m.update(0.0, [80.0], 80.0)
    m.set_mode('shutdown_hold')
    tg = m.update(10.0, [79.0, 78.5], 80.0)
    assert tg.setpoint_c == 31.0 and tg.control_c == 78.5     # steps down; acts on the coldest
    assert tg.low_alarm_c == 30.0 and tg.high_alarm_c == 95.0
    assert tg.no_touch_time_s == pytest.approx(22272.0 * math.log(74.5 / 21))


def test_preheat_ramps_at_the_rate_then_reports_ready():
    m = OperatingModes(CFG, mode='shutdown_hold')
    m.update(0.0, [31.0], 80.0)
    m.set_mode('preheat')
    refs = [m.update(10.0 * k, [31.0 + 15.0 / 360.0 * (k - 1)], 80.0) for k in range(1, 1300)]
    sp = np.array([r.setpoint_c for r in refs])
    assert sp[0] == pytest.approx(31.0 + 15.0 / 360.0, rel=1e-9)
    assert np.max(np.diff(sp)) <= 15.0 / 360.0 + 1e-9       # <= 15 K/h at h = 10 s
    assert sp[-1] == 80.0
    ready = [r.ready for r in refs]
    first = ready.index(True)
    assert refs[first].control_c >= 78.0 and all(ready[first:])
    assert not any(ready[:first])


def test_bad_mode_is_refused_and_changes_nothing():
    m = OperatingModes(CFG)
    with pytest.raises(ValueError, match='operating_mode must be one of'):
        m.set_mode('defrost')
    assert m.mode == 'maintain'
    with pytest.raises(ValueError, match='protection_c'):
        OperatingModeConfig(protection_c=3.0, ambient_c=4.0)
    for bad in (math.nan, math.inf, True, '5', None, 10 ** 400):
        with pytest.raises(ValueError, match='margin_k must be a finite number'):
            OperatingModeConfig(margin_k=bad)


def _scenario(mode_override=None):
    from skintrace_control.closed_loop import build
    from skintrace_control.operating_scenario import load_scenario
    from skintrace_control.scenario_run import plant_config_for, run_scenario
    from skintrace_control.supervision import SupervisionConfig
    from skintrace_plant.presets import get_preset
    from skintrace_plant.simulator import PlantConfig
    sc = load_scenario('shutdown')
    pre = get_preset('pipeline')
    pc = plant_config_for(sc, PlantConfig())
    ctl, cmd = build('ladrc', 'robust', pc, preset=pre)
    return run_scenario(sc, ctl, cmd, pc, pre, supervision=SupervisionConfig(sample_period_s=10.0),
                        mode_override=mode_override)


def test_shutdown_scenario_holds_the_margin_with_less_energy():
    tr, s = _scenario()
    assert s['coldest_min_c'] >= s['protection_c'] + s['margin_k']
    # the hold heats: without it the line would have passed the margin (no-touch < hold)
    assert s['no_touch_time_s'] < 43200.0 - s['zero_flow_at_s']
    # predicted no-touch time against the model run with the heating really off
    assert s['no_touch_time_s'] == pytest.approx(s['no_touch_time_model_s'], rel=0.10)
    assert s['energy_balance_error_pct'] < 0.1
    assert s['preheat_ready_s'] is not None and s['preheat_ready_s'] < 57600.0
    assert tr.trips == 0
    t = tr.time_s
    # the hold with the least energy: once at 31 C the heating is the loss of the line
    # at 31 C over 4 C seawater, K pi D L (31 - 4) = 1.74 pi 0.062 1000 27 W = 9.15 kW
    held = (t > 30000.0) & (t < 43200.0)
    assert np.all(np.abs(tr.true_c[held] - 31.0) < 0.1)
    assert np.mean(tr.applied_power_w[held]) == pytest.approx(
        1.74 * math.pi * 0.062 * 1000.0 * 27.0, rel=0.02)
    # the switching transients stay in the band: preheat follows its ramp, maintain and
    # the restart hold 80 C
    ramp = (t >= 43200.0) & (t < s['preheat_ready_s'])
    assert np.max(np.abs(tr.true_c[ramp] - tr.setpoint_c[ramp])) < 1.0
    assert np.all(np.abs(tr.true_c[t >= s['preheat_ready_s']] - 80.0) < 1.0)
    # the alarms follow the mode: neither a low alarm relative to 80 C nor a high one
    # relative to the hold setpoint stands through the planned hold
    assert [e.kind for e in tr.events if 'alarm' in e.kind] == []
    held, _ = _scenario('maintain')
    e_modes = tr.metrics()['energy_kwh']
    e_held = held.metrics()['energy_kwh']
    assert e_modes < 0.8 * e_held



def test_several_sensors_act_on_the_coldest_and_bound_the_hottest():
    m = OperatingModes(CFG, mode='shutdown_hold')
    tg = m.update(0.0, [60.0, 31.5], 80.0)
    assert tg.control_c == 31.5 and tg.setpoint_c == 31.0
    # heating the coldest to 80 would take the other past 90 C: the setpoint is lowered
    m.set_mode('preheat')
    for k in range(1, 2000):
        tg = m.update(10.0 * k, [89.0, 50.0], 80.0)
    assert tg.setpoint_c == pytest.approx(50.0 + (90.0 - 89.0))
    assert not tg.ready


def _span(sensors):
    from dataclasses import replace
    from skintrace_control.closed_loop import build
    from skintrace_control.operating_scenario import load_scenario
    from skintrace_control.scenario_run import plant_config_for, run_scenario
    from skintrace_control.supervision import SupervisionConfig
    from skintrace_plant.presets import get_preset
    from skintrace_plant.simulator import PlantConfig
    sc = replace(load_scenario('shutdown_span'), sensors=tuple(sensors))
    pre = get_preset(sc.plant)
    pc = plant_config_for(sc, PlantConfig())
    ctl, cmd = build('ladrc', 'robust', pc, preset=pre)
    return run_scenario(sc, ctl, cmd, pc, pre, supervision=SupervisionConfig(sample_period_s=10.0))


def test_a_cold_stretch_needs_a_sensor_in_it():
    tr, s = _span(['outlet', 650.0])
    after = tr.time_s >= 3600.0
    line_min = tr.line_temperatures_c.min(axis=1)
    assert line_min[after].min() >= 30.0 - 0.1          # the true coldest point is held
    assert s['coldest_min_c'] >= 30.0
    assert tr.trips == 0 and tr.true_c.max() < 90.5     # the rest of the line bounded
    assert s['preheat_ready_s'] is None                 # 80 C in the stretch: 156 C elsewhere
    assert s['no_touch_time_s'] == pytest.approx(s['no_touch_time_model_s'], rel=0.10)
    # without a sensor in the stretch the outlet is held and the stretch falls through
    tr2, s2 = _span(['outlet'])
    assert tr2.line_temperatures_c.min(axis=1)[after].min() < 25.0


def test_the_node_hook_takes_a_scenario_and_switches_at_its_times():
    from skintrace_control.operating_modes import ModeHook

    class Loop:
        class supervisor:
            @staticmethod
            def set_alarm_limits(low, high):
                Loop.limits = (low, high)
        setpoint_c = None
    hook = ModeHook.for_preset('pipeline', {'operating_mode': 'maintain', 'scenario': 'shutdown',
                                            'protection_c': 20.0})
    assert hook.modes.config.protection_c == 25.0            # the scenario's value wins
    assert [m for _, m in hook.schedule] == ['maintain', 'shutdown_hold', 'preheat', 'maintain']
    assert hook.before_sample(0.0, [80.0], 80.0, Loop) == 80.0 and hook.mode == 'maintain'
    hook.before_sample(3600.0, [80.0], 80.0, Loop)
    assert hook.mode == 'shutdown_hold' and Loop.setpoint_c == 31.0
    assert Loop.limits == (30.0, 95.0)
    with pytest.raises(ValueError, match='no scenario'):
        ModeHook.for_preset('pipeline', {'scenario': 'nope'})
