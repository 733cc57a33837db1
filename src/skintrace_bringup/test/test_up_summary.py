"""`up`'s per-circuit summary from the monitor's records (pure, no ROS): a
number the user reads is measured or absent. Without any ControllerState there
is no setpoint, so the setpoint-relative metrics are null with a reason (they
used to be scored against an assumed 80 C); PlantState.command_timeout is
counted."""

import math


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


def test_trips_alarms_peak_and_lost_samples_are_counted():
    # (setpoint, mode, low, high, sensor failure, trip): a high alarm from sample 3, the
    # trip latched at 5; at 7 the alarm cleared and the trip was reset; both again at 8;
    # sample 6 never reached the monitor
    flags = {3: (0, 1, 0, 0), 4: (0, 1, 0, 0), 5: (0, 1, 0, 1), 6: (0, 1, 0, 1),
             8: (0, 1, 0, 1), 9: (0, 1, 0, 1)}
    ctrl = {k * H_NS: (80.0, 'tripped' if flags.get(k, (0,) * 4)[3] else 'run',
                       *[bool(x) for x in flags.get(k, (0, 0, 0, 0))]) for k in range(10)}
    states = records(10)
    del states[6]
    out = summarise({'states': states, 'ctrl': ctrl, 'powers': 10, 'last_freq': None}, 10.0)
    assert out['trips'] == 2                      # the latches at 5 and 8 (7 was reset)
    assert out['alarms'] == {'low_temperature': 0, 'high_temperature': 2, 'sensor_failure': 0}
    assert out['max_temperature_c'] == 29.0       # 20 + 9
    assert out['lost_samples'] == 1 and out['last_sample_answered'] is True


def test_old_two_field_records_still_read():
    ctrl = {k * H_NS: (30.0, 'run') for k in range(4)}
    out = summarise({'states': records(4), 'ctrl': ctrl, 'powers': 4, 'last_freq': None}, 10.0)
    assert out['trips'] == 0 and out['lost_samples'] == 0


def test_a_run_without_plant_counts_the_answered_samples():
    ctrl = {k * H_NS: (80.0, 'run', False, False, False, False) for k in range(7)}
    out = summarise({'states': {}, 'ctrl': ctrl, 'powers': 7, 'last_freq': None}, 10.0)
    assert out['steps'] == 7 and out['trips'] == 0


def test_bag_parts_lists_the_respawned_recorders_parts(tmp_path):
    from skintrace_bringup.cli.up import bag_parts
    for d in ('bag', 'bag.1', 'bag.2', 'other'):
        (tmp_path / d).mkdir()
    assert bag_parts([{'bag': str(tmp_path / 'bag')}, {'bag': None}]) == [
        str(tmp_path / 'bag'), str(tmp_path / 'bag.1'), str(tmp_path / 'bag.2')]
