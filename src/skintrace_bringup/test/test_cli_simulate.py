"""`skintrace simulate --fault`: the JSON's mode_changes, trips and
max_temperature_c are the in-process loop's (closed_loop.simulate with the same
faults, computed here), bad fault specs exit 2 with one line, and one run goes
through ./skintrace as the user types it."""

import json
import math
import os
import subprocess
import sys

import pytest

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..', '..'))
for _pkg in ('skintrace_plant', 'skintrace_control', 'skintrace_bringup'):
    sys.path.insert(0, os.path.join(TOP, 'src', _pkg))

from skintrace_bringup.cli import main  # noqa: E402
from skintrace_control.closed_loop import build, simulate  # noqa: E402
from skintrace_plant.simulator import PlantConfig  # noqa: E402

FAULTS = ['sensor_nan@600:100', 'link_cut@1000:100', 'over_temperature@1600:20']


def run_json(capsys, *args, rc=0):
    code = main(['simulate', *args, '--json'])
    out = capsys.readouterr()
    assert code == rc, out.err
    return json.loads(out.out.strip().splitlines()[-1])


def test_fault_json_is_the_in_process_loop(capsys):
    args = [a for f in FAULTS for a in ('--fault', f)]
    out = run_json(capsys, *args)
    ref = simulate(PlantConfig(), *build('ladrc', 'robust', PlantConfig()), 80.0, 2000.0,
                   faults=FAULTS, supervision='node')
    assert out['mode_changes'] == ref.mode_changes
    assert [(c['t_s'], c['mode']) for c in out['mode_changes']] == [
        (0.0, 'run'), (600.0, 'safe_hold'), (700.0, 'run'), (1030.0, 'safe_hold'),
        (1100.0, 'run'), (1600.0, 'tripped')]
    assert all(c['reason'] for c in out['mode_changes'])
    assert 'stale' in out['mode_changes'][3]['reason']
    assert '115' in out['mode_changes'][5]['reason']
    assert out['trips'] == 1 == ref.trips
    assert out['max_temperature_c'] == pytest.approx(float(ref.true_c.max()), abs=0)
    assert out['faults'][1] == {'kind': 'link_cut', 'start_s': 1000.0, 'duration_s': 100.0}
    assert out['supervision'] == 'node'


def test_without_faults_the_keys_are_there_and_nothing_happens(capsys):
    out = run_json(capsys, '--duration-s', '500')
    assert out['trips'] == 0 and out['faults'] == []
    assert [c['mode'] for c in out['mode_changes']] == ['run']
    assert math.isfinite(out['max_temperature_c'])


def test_sensor_stuck_is_caught_by_the_flatline_check(capsys):
    """A reading frozen at t = 300 s: the controller winds up against it (without the
    check the true pipe ran to 129.6 C); the flatline check (supervision.py) calls the
    sensor failed once the heating over the first half of the flat run has changed by
    stuck_power_change_w (1 kW): safe_hold, the pipe below the high alarm."""
    out = run_json(capsys, '--fault', 'sensor_stuck@300')
    changes = out['mode_changes']
    assert [c['mode'] for c in changes] == ['run', 'safe_hold']
    assert 'stuck' in changes[1]['reason'] and changes[1]['t_s'] > 300.0
    assert out['max_temperature_c'] < 95.0 and out['trips'] == 0


@pytest.mark.parametrize('spec', ['boil@10', 'link_cut', 'link_cut@-5', 'sensor_nan@10:0'])
def test_bad_fault_exits_2_with_one_line(capsys, spec):
    code = main(['simulate', '--fault', spec])
    err = capsys.readouterr().err
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and '--fault' in err and 'Traceback' not in err


def test_cli_as_typed():
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    proc = subprocess.run([os.path.join(TOP, 'skintrace'), 'simulate', '--fault',
                           'link_cut@500:200', '--duration-s', '1000', '--json'], cwd=TOP,
                          env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert [c['mode'] for c in out['mode_changes']] == ['run', 'safe_hold', 'run']
    assert out['mode_changes'][1]['t_s'] == 530.0 and out['trips'] == 0
