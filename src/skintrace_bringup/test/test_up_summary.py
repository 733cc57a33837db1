"""`up`'s per-circuit summary from the monitor's records (pure, no ROS): a
number the user reads is measured or absent. Without any ControllerState there
is no setpoint, so the setpoint-relative metrics are null with a reason (they
used to be scored against an assumed 80 C); PlantState.command_timeout is
counted."""

import math
import os
import sys

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..', '..'))
for _pkg in ('skintrace_control', 'skintrace_bringup'):
    sys.path.insert(0, os.path.join(TOP, 'src', _pkg))

from skintrace_bringup.cli.up import summarise  # noqa: E402

H_NS = 10 * 10 ** 9


def records(n, timeouts=()):
    # (stamp_ns, true_c, measured_c, frequency_hz, applied_power_w, command_timeout)
    return {k: (k * H_NS, 20.0 + k, 20.0 + k, 100.0, 6700.0, k in timeouts) for k in range(n)}


def test_no_controller_state_means_no_setpoint_metrics():
    out = summarise({'states': records(10), 'ctrl': {}, 'powers': 0, 'last_freq': None}, 10.0)
    for key in ('settling_time_s', 'overshoot_pct', 'final_error_c', 'iae', 'itae', 'setpoint_c'):
        assert out[key] is None, key
    assert 'ControllerState' in out['setpoint_unknown']
    assert out['final_temperature_c'] == 29.0 and out['steps'] == 10


def test_setpoint_from_controller_state_and_command_timeouts_counted():
    ctrl = {k * H_NS: (30.0, 'run') for k in range(10)}
    out = summarise({'states': records(10, timeouts={3, 4}), 'ctrl': ctrl, 'powers': 10,
                     'last_freq': None}, 10.0)
    assert out['setpoint_c'] == 30.0 and 'setpoint_unknown' not in out
    assert math.isfinite(out['iae']) and out['final_error_c'] == 30.0 - 29.0
    assert out['command_timeouts'] == 2
