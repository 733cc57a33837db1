"""The independent limiter in the in-process loop: runaway, protection faults, equality."""

import numpy as np
import pytest

from skintrace_control.closed_loop import build, simulate
from skintrace_control.supervision import SupervisionConfig
from skintrace_plant.simulator import PlantConfig
from skintrace_protection.limiter import LimiterConfig

PC = PlantConfig()
H = PC.sample_period_s


def run(faults=(), limiter=LimiterConfig(), duration_s=1200.0):
    ctl, cmd = build('ladrc', 'robust', PC)
    return simulate(PC, ctl, cmd, 80.0, duration_s, faults=list(faults),
                    supervision=SupervisionConfig(sample_period_s=H), limiter=limiter)


def test_an_armed_limiter_changes_nothing():
    a, b = run(limiter=None), run()
    for col in ('true_c', 'applied_power_w', 'frequency_hz', 'measured_c'):
        assert np.array_equal(getattr(a, col), getattr(b, col)), col
    assert b.limiter['limiter_trips'] == [] and b.limiter['limiter_limit_c'] == 120.0


def test_runaway_trips_at_the_first_sample_over_the_limit_and_cuts_the_power():
    tr = run(['controller_runaway@300'])
    k300 = int(300 / H)
    # the runaway: f_max from 300 s until the cut
    over = np.flatnonzero(tr.true_c >= 120.0)
    k_cross = int(over[0])                      # the first sample at or above the limit
    assert np.all(tr.frequency_hz[k300:k_cross] == PC.f_max_hz)
    assert tr.limiter['limiter_trips'] == [{'t_s': k_cross * H, 'cause': 'over_limit'}]
    assert np.all(tr.applied_power_w[k_cross:] == 0.0)     # 0 W from that sample's interval on
    assert tr.applied_power_w[k_cross - 1] > 0.0
    assert any(c['mode'] == 'limiter_tripped' and 'over_limit' in c['reason']
               for c in tr.mode_changes)
    # what is still in flight (the plant's dead time) is the overshoot after the cut
    assert tr.true_c.max() > 120.0 and tr.true_c[-1] < 120.0
    # the figures docs/safety.md (L1) states: the trip at 370 s on 156.8 C, after seven
    # intervals of f_max, and the peak 180.3 C from what is in flight
    assert k_cross * H == 370.0 and k_cross - k300 == 7
    assert tr.true_c[k_cross] == pytest.approx(156.8, abs=0.05)
    assert tr.true_c.max() == pytest.approx(180.3, abs=0.05)


def test_the_controller_sees_the_limiters_state():
    tr = run(['controller_runaway@300'])
    # the controller's own state carries the limiter's (limiter/state in the graph)
    assert tr.limiter['controller_saw_limiter'] == {'mode': 'tripped', 'cause': 'over_limit'}
    armed = run()
    assert armed.limiter['controller_saw_limiter'] == {'mode': 'armed', 'cause': ''}
    # seeing it changes no command: with the limiter's state fed to the controller, an
    # armed limiter's run still equals one without a limiter (test_an_armed_limiter_changes_nothing)


def test_limiter_sensor_open_trips_on_that_sample():
    tr = run(['limiter_sensor_open@600'])
    assert tr.limiter['limiter_trips'] == [{'t_s': 600.0, 'cause': 'sensor_open'}]
    assert np.all(tr.applied_power_w[60:] == 0.0) and tr.applied_power_w[59] > 0.0


def test_ground_fault_trips_within_one_sample():
    tr = run(['ground_fault@600'])
    # the leakage of [600, 610) is read at 610: the interval from 610 is off
    assert tr.limiter['limiter_trips'] == [{'t_s': 610.0, 'cause': 'ground_fault'}]
    assert tr.limiter['limiter_alarms'] == [{'t_s': 610.0, 'alarm': 'ground_fault'}]
    assert np.all(tr.applied_power_w[61:] == 0.0) and tr.applied_power_w[60] > 0.0


def test_current_while_off_alarms_within_one_sample_without_a_trip():
    tr = run(['current_while_off@600'])
    assert tr.limiter['limiter_alarms'] == [{'t_s': 610.0, 'alarm': 'current_while_off'}]
    assert tr.limiter['limiter_trips'] == []


def test_the_limit_must_lie_above_the_controller_trip():
    with pytest.raises(ValueError, match='must lie above'):
        run(limiter=LimiterConfig(limit_c=110.0, hysteresis_k=5.0))
