"""The independent limiter in the field loop: ``up --launch field.launch.yaml`` with the
simulated field device (the drive under the limiter's enable lease), both bridges, the
controller, the commander and ``temperature_limiter`` in io modbus mode (its own
connection to the device). One run at R = 10:

- the loop with the limiter in it settles and holds 80 C (the paper scenario's targets
  over the first 400 s);
- the limiter process is killed (SIGKILL): nothing writes its heartbeat, the drive's
  lease runs out and the power it measures falls to 0 within a few samples while the
  controller and the commander still command; the respawned limiter beats again and
  the heating comes back;
- its own input goes open circuit (``--fault limiter_open@650``): it trips with cause
  sensor_open, writes 0 and the drive stays at 0 W to the end, whatever is commanded.

The oracles: the converter bridge's reports of the drive's measured power
(``/heating/applied``), the commands (``/heating/frequency``) and the limiter's own
``/limiter/state``.
"""

import os
import signal

import pytest

rclpy = pytest.importorskip('rclpy')

from rosgraph import FieldUp as Up, Listener, node_pid  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.graph, pytest.mark.slow]

R = 10.0
H_S = 10.0
KILL_AFTER_S = 400.0
OPEN_AT_S = 650.0
DURATION_S = 900.0


def test_limiter_death_and_its_open_sensor_take_the_power_to_zero(tmp_path):
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import Temperature
    from skintrace_msgs.msg import AppliedHeating, FrequencyCommand, LimiterState
    up = Up(tmp_path, DURATION_S, r=R, device_args=f'--fault limiter_open@{OPEN_AT_S:g}')
    node = Listener('field_limiter_test', up.domain)
    temps, applied, freqs, states = {}, {}, {}, []
    try:
        node.subscribe(Temperature, '/pipe/temperature', lambda m: temps.__setitem__(
            m.header.stamp.sec, m.temperature), qos_profile_sensor_data)
        node.subscribe(AppliedHeating, '/heating/applied', lambda m: applied.__setitem__(
            m.header.stamp.sec, m.power_w) if m.sample_period_s > 0 else None)
        node.subscribe(FrequencyCommand, '/heating/frequency', lambda m: freqs.__setitem__(
            m.header.stamp.sec, m.frequency_hz))
        node.subscribe(LimiterState, '/limiter/state', states.append)
        node.spin_until(lambda: temps and max(temps) >= KILL_AFTER_S, 150.0,
                        f'sim time {KILL_AFTER_S:g} s')
        # the loop with the limiter in it: settled at 80 C, never above 82 C
        assert any(s.mode == 'armed' for s in states), 'the limiter never armed'
        held = [temps[t] for t in temps if 300 <= t <= KILL_AFTER_S]
        assert held and max(abs(x - 80.0) for x in held) <= 0.5, held
        assert max(temps.values()) <= 82.0
        pid = node_pid('temperature_limiter', f'ROS_DOMAIN_ID={up.domain}')
        assert pid is not None, 'temperature_limiter process not found'
        t_kill = max(temps)
        os.kill(pid, signal.SIGKILL)
        # the lease runs out: 0 W measured within a few samples, commands still coming
        node.spin_until(lambda: any(applied[t] == 0.0 for t in applied if t > t_kill),
                        60.0, 'the drive to coast after the kill')
        t_zero = min(t for t in applied if t > t_kill and applied[t] == 0.0)
        assert t_zero <= t_kill + 5 * H_S, (t_kill, t_zero)
        node.spin_until(lambda: any(f > 0.0 for t, f in freqs.items() if t >= t_zero), 30.0,
                        'a command above 0 Hz while the drive coasts')
        # the respawned limiter beats again: the heating comes back before the open circuit
        node.spin_until(lambda: any(applied[t] > 1000.0 for t in applied
                                    if t_zero < t < OPEN_AT_S), 60.0,
                        'the heating back under the respawned limiter')
        # its own sensor opens: a trip with cause sensor_open, 0 W to the end
        node.spin_until(lambda: any(s.mode == 'tripped' and s.cause == 'sensor_open'
                                    for s in states), 60.0, 'the trip on the open sensor')
        node.spin_until(lambda: temps and max(temps) >= DURATION_S - 2 * H_S, 60.0,
                        'the end of the run')
    finally:
        node.close()
    s, text = up.finish()
    assert s['restarts'].get('temperature_limiter', 0) >= 1, s['restarts']
    after = sorted(t for t in applied if t >= OPEN_AT_S + 3 * H_S)
    assert len(after) >= 10, after
    assert all(applied[t] == 0.0 for t in after), [(t, applied[t]) for t in after]
    # the controller and the commander still command heat (the pipe cools)
    assert any(freqs.get(t, 0.0) > 0.0 for t in after), text[-2000:]
    final_c = temps[max(temps)]
    assert final_c < 79.0, final_c
    print(f'kill at {t_kill} s -> 0 W from {t_zero} s; first report after the open circuit '
          f'{after[0]} s; final {final_c:.2f} C; restarts {s["restarts"]}')
