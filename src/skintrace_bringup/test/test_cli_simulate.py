"""`skintrace simulate --fault`: the JSON's mode_changes, trips and
max_temperature_c are the in-process loop's (closed_loop.simulate with the same
faults, computed here), bad fault specs exit 2 with one line, and one run goes
through ./skintrace as the user types it."""

import json
import math
import os
import subprocess

import pytest

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..', '..'))

from skintrace_bringup.cli import main  # noqa: E402
from skintrace_control.closed_loop import build, simulate  # noqa: E402
from skintrace_plant.simulator import PlantConfig  # noqa: E402
from skintrace_protection.limiter import LimiterConfig  # noqa: E402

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


@pytest.mark.parametrize('fault, by', [('sensor_stuck@100:300', 300.0),
                                       ('sensor_stuck@600:300', 800.0)])
def test_R10_a_stuck_sensor_with_noise_gives_a_safe_mode_during_the_rise_and_at_steady_state(
        capsys, fault, by):
    """--noise-c 0.2: the supervision expects that noise; a reading frozen during the rise
    (t = 100 s) or at steady state (t = 600 s) is a stuck sensor, safe mode, then run
    again once the fault ends."""
    out = run_json(capsys, '--noise-c', '0.2', '--fault', fault, '--duration-s', '1200')
    changes = out['mode_changes']
    start = float(fault.split('@')[1].split(':')[0])
    assert [c['mode'] for c in changes] == ['run', 'safe_hold', 'run']
    assert 'stuck' in changes[1]['reason'] and start < changes[1]['t_s'] <= by
    assert out['trips'] == 0 and out['max_temperature_c'] < 95.0


def test_controller_runaway_json_shows_the_limiter_trip_and_0_w(capsys):
    out = run_json(capsys, '--fault', 'controller_runaway@300', '--csv', os.devnull)
    ref = simulate(PlantConfig(), *build('ladrc', 'robust', PlantConfig()), 80.0, 2000.0,
                   faults=['controller_runaway@300'], supervision='node',
                   limiter=LimiterConfig())
    k = int((ref.true_c >= 120.0).argmax())         # the first sample at or above the limit
    assert out['limiter_trips'] == [{'t_s': k * 10.0, 'cause': 'over_limit'}]
    assert out['limiter_limit_c'] == 120.0 and out['final_applied_power_w'] == 0.0
    assert (ref.applied_power_w[k:] == 0.0).all() and ref.applied_power_w[k - 1] > 0.0
    assert {'t_s': k * 10.0, 'mode': 'limiter_tripped',
            'reason': f'limiter trip: over_limit ({ref.true_c[k]:.6g})'} in out['mode_changes']


def test_limiter_config_file_and_its_errors(capsys, tmp_path):
    out = run_json(capsys, '--limiter-config', os.path.join(TOP, 'config', 'limiter.yaml'),
                   '--duration-s', '300')
    assert out['limiter_limit_c'] == 120.0 and out['limiter_trips'] == []
    low = tmp_path / 'low.yaml'
    low.write_text('temperature_limiter:\n  ros__parameters:\n    limit_c: 100.0\n')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('temperature_limiter:\n  ros__parameters:\n    limit_cc: 130.0\n')
    for path, words in ((low, 'must lie above'), (bad, 'unknown'),
                        (tmp_path / 'none.yaml', 'cannot read')):
        code = main(['simulate', '--limiter-config', str(path), '--duration-s', '100'])
        err = capsys.readouterr().err
        assert code == 2 and words in err and len(err.strip().splitlines()) == 1, err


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


def test_input_is_the_paper_disturbance(capsys):
    """`--disturbance input` (commission's name for D(z) at the plant input) runs the
    same plant as `paper`: the same trajectory to the last bit, against the in-process
    loop with PlantConfig(disturbance='input'); both names are in the help."""
    a = run_json(capsys, '--disturbance', 'input', '--duration-s', '600')
    b = run_json(capsys, '--disturbance', 'paper', '--duration-s', '600')
    pc = PlantConfig(disturbance='input')
    ref = simulate(pc, *build('ladrc', 'robust', pc), 80.0, 600.0, supervision='node')
    assert a['iae'] == b['iae'] == float(ref.metrics()['iae'])
    assert a['disturbance'] == 'input' and b['disturbance'] == 'paper'
    import argparse
    from skintrace_bringup.cli import simulate as cli_simulate
    parser = argparse.ArgumentParser()
    cli_simulate.add_arguments(parser)
    text = ' '.join(parser.format_help().split())
    assert "'paper' or 'input' (the same" in text


def test_resolution_flag_quantises_the_measurement(tmp_path, capsys):
    """--resolution-c 0.1: every measured sample in the CSV is a multiple of 0.1 K."""
    csv = tmp_path / 'q.csv'
    out = run_json(capsys, '--resolution-c', '0.1', '--noise-c', '0.2', '--duration-s', '400',
                   '--csv', str(csv))
    assert out['resolution_c'] == 0.1
    import csv as csvmod
    rows = list(csvmod.DictReader(csv.open()))
    col = next(k for k in rows[0] if k.startswith('measured'))
    vals = [float(r[col]) for r in rows]
    assert all(abs(v * 10 - round(v * 10)) < 1e-6 for v in vals)
    assert len(set(vals)) > 5


def test_a_parameter_file_without_a_named_tuning_builds_the_same_controller(tmp_path):
    """A Smith LADRC behind the model reference given field by field, with no `tuning`
    key: the design model comes from plant_preset (here inline), and the controller is
    the one `tuning: fast` plus the same fields builds (all but the name)."""
    import argparse
    import dataclasses
    import yaml
    from skintrace_bringup.cli.simulate import controller_from_params
    from skintrace_plant.presets import PAPER, model_inline
    block = {'controller_type': 'ladrc', 'plant_preset': model_inline(PAPER),
             'dead_time_handling': 'smith', 'delay_samples': 6, 'omega_c': 0.05,
             'omega_o': 0.2, 'b0': 0.001, 'reference_tau1_s': 12.0, 'reference_tau2_s': 8.0,
             'reference_partial_fraction': 0.6, 'reference_check_samples': 2}
    ns = argparse.Namespace(inverse='model', slew_hz_per_s=None)
    cfgs = []
    for extra in ({}, {'tuning': 'fast'}):
        path = tmp_path / f'p{len(cfgs)}.yaml'
        path.write_text(yaml.safe_dump({'/**/ladrc_controller': {
            'ros__parameters': dict(block, **extra)}}))
        ctl, _ = controller_from_params(str(path), PlantConfig(), ns)
        cfgs.append(dataclasses.asdict(ctl.config))
    diff = {k for k in cfgs[0] if cfgs[0][k] != cfgs[1][k]}
    assert diff == {'name'}
    assert cfgs[0]['model']['d'] == 6 and cfgs[0]['reference_tau1_s'] == 12.0
