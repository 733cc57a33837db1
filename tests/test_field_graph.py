"""The closed loop over Modbus TCP on loopback: ``up --launch field.launch.yaml`` with
the simulated field device, the two bridges, the controller and the commander, at a
real-time factor; mbpoll (an independent Modbus master) reading the device during
the run; faults over the wire (a dropped connection, late answers, exception
responses; a latched drive fault, an open-circuit sensor and a killed, respawned
bridge are tests/test_field_faults.py's).

Targets: the paper scenario's (settling <= 250 s, overshoot <= 5 %, within 0.5 K of
80 C at the end), computed from the measured temperature; never above setpoint + 2 K
through a fault.
"""

import os
import shutil
import subprocess

import pytest

rclpy = pytest.importorskip('rclpy')

from rosgraph import FieldUp as Up, wait_for  # noqa: E402

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), '..'))
SKINTRACE = os.path.join(TOP, 'skintrace')
pytestmark = [pytest.mark.ros, pytest.mark.graph, pytest.mark.slow]

#: The factor of the loop's run (a 10 s sample every 0.5 s of wall time): at 40 the loop kept
#: up on an idle machine, but fell samples behind on a heavily loaded one (load 12 on
#: two cores), where the controller's requests then came late
R = 20.0


def assert_holds(s, setpoint=80.0, settle_s=250.0, band_k=0.5):
    assert s['temperature_source'].startswith('measured')
    assert s['setpoint_c'] == setpoint
    assert s['settling_time_s'] is not None and s['settling_time_s'] <= settle_s, s
    assert s['overshoot_pct'] <= 5.0, s
    assert abs(s['final_measured_c'] - setpoint) <= band_k, s
    assert s['max_measured_c'] <= setpoint + 2.0, s


def test_field_loop_holds_80c_and_mbpoll_sees_the_reference(tmp_path):
    """The paper scenario over Modbus TCP at R = 20 (1200 s of it); mbpoll reads the
    reference the bridge wrote and the running bit while it runs; the result matches the
    in-process closed loop of the same configuration within the field's noise (sensor
    noise, 0.1 K register resolution, the sampling phase against the device's)."""
    exe = shutil.which('mbpoll')
    if exe is None and os.environ.get('SKINTRACE_REQUIRE_ROS') == '1':
        pytest.fail('mbpoll not installed (Debian package mbpoll): make test installs it')
    up = Up(tmp_path, 1200)
    seen = {}
    if exe is not None:
        # generic profile: reference at holding 0 (0.1 Hz), status word at input 4
        def poll():
            ref = subprocess.run([exe, '-m', 'tcp', '-p', str(up.port), '-0', '-r', '0', '-c',
                                  '1', '-t', '4', '-1', '-o', '1', '127.0.0.1'],
                                 capture_output=True, text=True, timeout=10)
            sw = subprocess.run([exe, '-m', 'tcp', '-p', str(up.port), '-0', '-r', '4', '-c',
                                 '1', '-t', '3', '-1', '-o', '1', '127.0.0.1'],
                                capture_output=True, text=True, timeout=10)
            for res, key in ((ref, 'ref'), (sw, 'sw')):
                for line in res.stdout.splitlines():
                    if line.startswith('['):
                        seen[key] = int(line.split(':')[1].split()[0])
            return seen.get('ref', 0) > 0 and (seen.get('sw', 0) >> 1) & 1
        wait_for(poll, 90.0, what='mbpoll to see a reference and the running bit')
    s, text = up.finish()
    assert s['ok'], text
    assert_holds(s)
    assert s['steps'] >= 115
    f = s['field']
    assert f['requests'] >= 2 * 115 and f['errors'] == 0 and f['reconnects'] == 0
    assert f['round_trip_p99_ms'] is not None and f['round_trip_p99_ms'] > 0
    if exe is not None:
        assert 0 < seen['ref'] <= 3000   # 0.1 Hz units, at most f_max 300 Hz
    from skintrace_bringup.scenario import load_scenario
    sim = load_scenario(os.path.join(TOP, 'config', 'paper.yaml')).simulate(1200.0)
    from skintrace_control.metrics import step_metrics
    ref = step_metrics(sim.time_s, sim.true_c, 80.0)
    assert abs(s['settling_time_s'] - ref['settling_time_s']) <= 60.0, (s, ref)
    assert abs(s['final_measured_c'] - ref['final_temperature_c']) <= 0.3


def test_dropped_connection_late_answers_and_exceptions(tmp_path):
    """The device drops every connection for 3 sample periods (the drive's comm-loss
    stop acts: intervals not applied; the bridges reconnect), then answers late (twice
    the bridges' timeout) and with exception 6 (device busy) for 3 periods each: the
    circuit recovers, never above setpoint + 2 K, and the errors are counted."""
    # at R = 20 a late answer (500 ms of wall time) is a whole sample period, and under
    # the suite's load (three workers on two cores) it and the scheduling delay together
    # can exceed one; at 10 the faults leave the chain half a period, as a real drive's
    # late answers leave it most of a 10 s sample
    up = Up(tmp_path, 1200, r=10.0, device_args='--fault drop@400:30 --fault late@650:30:500 '
                                                '--fault exception@900:30:6')
    s, text = up.finish()
    assert s['ok'], text
    f = s['field']
    assert f['reconnects'] >= 2, f          # both bridges lost their link
    assert f['errors'] >= 4, f
    assert f['not_applied_intervals'] >= 1, f   # the comm-loss stop
    assert s['max_measured_c'] <= 82.0
    assert abs(s['final_measured_c'] - 80.0) <= 0.5, s
