"""`up` says how the run went: a latched trip makes it exit 1 with "ok": false, and the
summary has the trips, the highest temperature and the alarms raised."""

import pytest
import yaml

pytest.importorskip('rclpy', reason='rclpy (ROS 2) is not installed: up outcome tests NOT RUN')

from rosgraph import TOP, fresh_domain_id, ros_env, run_cli  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.graph]


def up_from(tmp_path, temperature_c):
    """``up --json`` for 100 s of the paper scenario with the pipe resumed at
    ``temperature_c`` [degC]: (the completed process, its summary)."""
    doc = yaml.safe_load(open(f'{TOP}/config/paper.yaml', encoding='utf-8'))
    doc['/**/pipe_plant']['ros__parameters'].update(
        {'resume_step': 0, 'resume_temperature_c': temperature_c, 'resume_power_w': 0.0})
    cfg = tmp_path / 'hot.yaml'
    cfg.write_text(yaml.safe_dump(doc))
    return run_cli(['up', '--arg', f'config:={cfg}', '--duration-s', '100', '--json',
                    '--log-dir', str(tmp_path / 'logs')], ros_env(fresh_domain_id()))


def test_a_run_that_trips_is_not_ok(tmp_path):
    # the pipe starts at 115 C (resumed there), above trip_c = 110 C: the first sample trips
    res, summary = up_from(tmp_path, 115.0)
    assert res.returncode == 1, res.stdout[-2000:] + res.stderr[-2000:]
    assert summary['ok'] is False and summary['trips'] == 1
    assert summary['max_temperature_c'] == pytest.approx(115.0)
    assert summary['alarms']['high_temperature'] >= 1
    assert summary['problems'] == ['1 over-temperature trip(s) latched']
    assert summary['restarts'] == {} and set(summary['exit_codes'].values()) == {0}
    assert 'not ok: 1 over-temperature trip(s) latched' in res.stderr


def test_a_clean_run_is_ok_with_the_same_keys(tmp_path):
    res, summary = run_cli(['up', '--duration-s', '200', '--json', '--log-dir',
                            str(tmp_path / 'logs')], ros_env(fresh_domain_id()))
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    assert summary['ok'] is True and summary['trips'] == 0 and summary['problems'] == []
    assert summary['lost_samples'] == 0 and summary['max_temperature_c'] < 110.0


def test_real_time_at_1x_keeps_the_limiter_armed_and_the_sensor_fresh(tmp_path):
    """At the real pace (h = 10 s of wall time) the limiter's watchdog (5 s) must hear its
    sensor between samples and the controller's wall-clock stale check must wait for the
    next sample: four samples, no limiter trip, no sensor failure, ok."""
    res, summary = run_cli(['up', '--mode', 'realtime', '--real-time-factor', '1',
                            '--duration-s', '40', '--json', '--log-dir', str(tmp_path / 'logs')],
                           ros_env(fresh_domain_id()))
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    assert summary['limiter_trips'] == 0 and summary['alarms']['sensor_failure'] == 0
    assert summary['ok'] is True and summary['steps'] == 4


def test_a_limiter_trip_makes_the_run_not_ok(tmp_path):
    """The pipe resumed at 125 C, above the limiter's 120 C (and the controller's 110 C
    trip): the limiter trips on its first reading; the run is not ok and says so."""
    res, summary = up_from(tmp_path, 125.0)
    assert res.returncode == 1, res.stdout[-2000:] + res.stderr[-2000:]
    assert summary['ok'] is False and summary['limiter_trips'] == 1
    assert '1 trip(s) of the independent temperature limiter (over_limit)' in summary['problems']
