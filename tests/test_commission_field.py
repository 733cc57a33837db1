"""`skintrace commission --field PROFILE`: commissioning through the field bridges.

Fast (no ROS graph): the field experiment's samples read from a field bag (no
/pipe/state: the delivered power from /heating/applied), and the command's argument
checks. Graph: the whole chain against the simulated field device at R = 20, then the
written parameter file run by `up --launch field.launch.yaml`.
"""

import json
import os

import numpy as np
import pytest
import yaml

from skintrace_bringup.cli import CliError

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), '..'))


# --- the field samples -----------------------------------------------------------------
def _field_bag(tmp_path, n=50, skip=(), missing_reports=(), tail=2):
    """A bag as the field experiment records it: temperature, the exciter's commands
    (``skip``: samples it did not answer), the converter's reports (``missing_reports``:
    intervals without one), ``tail`` samples after the exciter's last command (the
    sample clock runs on until the graph stops), no /pipe/state."""
    from skintrace_bringup.bag.samples import write_bag
    t = np.arange(n + tail) * 10.0
    f = np.where(np.arange(n) < 2, 0.0, 100.0 + 20.0 * (np.arange(n) % 4))
    f_applied = np.append(f, np.zeros(tail))
    # the drive's actual frequency: the command where it was given, else the one held
    for k in sorted(skip):
        f_applied[k] = f_applied[k - 1]
    p = 0.67 * f_applied ** 2 * 1.01     # the meter, 1 % above the square law
    p[list(missing_reports)] = np.nan
    p[-1] = np.nan                        # the last interval's report never comes
    y = 20.0 + 0.01 * np.cumsum(np.nan_to_num(p)) / 100.0
    return write_bag(str(tmp_path / 'bag'), t, y, f, skip_commands=skip,
                     applied=(f_applied, p)), y, f_applied, p


def test_field_samples_come_from_the_converter_reports(tmp_path):
    from skintrace_bringup.commission_io import POWER_FROM_APPLIED, identification_samples
    bag, y, f_applied, p = _field_bag(tmp_path, skip=(23,))
    d = identification_samples(bag)
    assert d['power_source'] == POWER_FROM_APPLIED == 'heating/applied'
    # ends at the sample after the last command (50 commands: samples 0..50)
    assert d['y'].size == 51 and d['t'][-1] == 500.0
    np.testing.assert_allclose(d['y'], y[:51])
    # the power and frequency are the drive's reports, not the exciter's commands: the
    # sample the exciter missed (23) carries the frequency the drive held
    np.testing.assert_allclose(d['p'][:50], p[:50])
    np.testing.assert_allclose(d['f'][:50], f_applied[:50])
    assert d['f'][23] == f_applied[22]


def test_field_samples_end_at_the_last_reported_interval(tmp_path):
    from skintrace_bringup.commission_io import identification_samples
    # the graph stopped before the report of the exciter's last interval (and the one
    # before it) arrived: the experiment ends at the sample after the last reported
    # interval (47)
    bag, *_ = _field_bag(tmp_path, missing_reports=(48, 49), tail=0)
    d = identification_samples(bag)
    assert d['y'].size == 49 and np.all(np.isfinite(d['p'][:48]))


def test_a_field_bag_with_a_report_gap_is_refused_by_the_identification(tmp_path):
    from skintrace_bringup.commission_io import identification_samples
    from skintrace_bringup.commissioning import identify_from_bag
    bag, *_ = _field_bag(tmp_path, missing_reports=(30,))
    d = identification_samples(bag)
    with pytest.raises(CliError, match='lacks the delivered power'):
        identify_from_bag(d, 300.0)


def test_a_plant_bag_keeps_its_plant_state_as_the_source(tmp_path):
    from skintrace_bringup.bag.samples import write_bag
    from skintrace_bringup.commission_io import POWER_FROM_STATE, identification_samples
    t = np.arange(45) * 10.0
    f = np.full(45, 100.0)
    bag = write_bag(str(tmp_path / 'bag'), t, 20.0 + 0.1 * np.arange(45), f,
                    power_w=0.67 * f ** 2, applied=(f, np.full(45, 1.0)))
    d = identification_samples(bag)
    assert d['power_source'] == POWER_FROM_STATE
    np.testing.assert_allclose(d['p'], 0.67 * f ** 2)


# --- the argument checks -------------------------------------------------------------------
def _cli(argv, capsys):
    from skintrace_bringup.cli import main
    code = main(['commission'] + argv)
    return code, capsys.readouterr().err.strip()


@pytest.mark.parametrize('argv, message', [
    (['--field', 'generic', '--host', '10.0.0.20', '--real-time-factor', '20'],
     'a real pipe runs at 1x'),
    (['--field', 'generic', '--host', '10.0.0.20', '--plant-model', 'physical',
      '--noise-c', '0.1'], '--plant-model, --noise-c: the plant options'),
    (['--host', '10.0.0.20'], '--host applies to --field only'),
    (['--real-time-factor', '20'], '--real-time-factor applies to --field only'),
    (['--field', 'generic', '--real-time-factor', '0'], '--real-time-factor must lie in'),
    (['--field', 'generic', '--port', '70000'], '--port must lie in 1..65535'),
    (['--field', 'no_such_profile'], '--field no_such_profile'),
    (['--field', 'generic', '--field-config', '/nonexistent/field.yaml'],
     '--field-config /nonexistent/field.yaml'),
])
def test_field_arguments_are_checked_before_anything_runs(tmp_path, capsys, argv, message):
    out = tmp_path / 'out'
    code, err = _cli(argv + ['--out', str(out)], capsys)
    assert code == 2 and message in err, err
    assert len(err.splitlines()) == 1 and 'Traceback' not in err, err
    assert not out.exists() or not os.listdir(out)


def test_a_bad_profile_file_is_one_line_and_exit_2(tmp_path, capsys):
    bad = tmp_path / 'drive.yaml'
    bad.write_text('name: x\nregisters:\n  frequency_reference: {address: 0, table: coil}\n')
    code, err = _cli(['--field', str(bad), '--out', str(tmp_path / 'out')], capsys)
    assert code == 2 and str(bad) in err and len(err.splitlines()) == 1, err


def test_the_field_parameter_file_carries_what_the_bridges_need(tmp_path):
    """The written file's layout (pure): the controller as commissioned, the commander over
    the field configuration's section, both bridges with the circuit's h, f_max and
    profile, the device's pipe model; on a real pipe no pipe model and no use_sim_time."""
    from skintrace_bringup.cli.commission import add_arguments, settings_from_args
    from skintrace_bringup.commission_field import params_doc_field
    from skintrace_bringup.commissioning import start
    import argparse
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    pdoc = {'/**/ladrc_controller': {'ros__parameters': {'use_sim_time': True, 'b0': 1.0}},
            '/**/frequency_commander': {'ros__parameters': {'use_sim_time': True,
                                                            'inverse': 'model'}}}
    for extra, device in (([], True), (['--host', '10.0.0.20'], False)):
        out = tmp_path / ('sim' if device else 'real')
        run = start(settings_from_args(parser.parse_args(
            ['--field', 'abb_drives', '--out', str(out)] + extra)))
        doc = params_doc_field(run, pdoc, plant=run.plant)
        assert ('/**/pipe_plant' in doc) == device
        ctl = doc['/**/ladrc_controller']['ros__parameters']
        cmd = doc['/**/frequency_commander']['ros__parameters']
        conv = doc['/**/converter_bridge']['ros__parameters']
        temp = doc['/**/temperature_bridge']['ros__parameters']
        assert ctl['b0'] == 1.0 and cmd['inverse'] == 'model'
        assert cmd['watchdog_periods'] == 3.0          # config/field.yaml's
        assert conv['profile'] == temp['profile'] == 'abb_drives'
        assert conv['sample_period_s'] == temp['sample_period_s'] == 10.0
        assert conv['f_max_hz'] == 300.0 and temp['inputs'] == 3
        timed = [n for n, sec in doc.items() if 'use_sim_time' in sec['ros__parameters']]
        assert bool(timed) == device and '/**/temperature_bridge' not in timed
        if device:
            assert 'mode' not in doc['/**/pipe_plant']['ros__parameters']
            assert run.settings.real_time_factor == 20.0 and run.port > 0
        else:
            assert run.settings.real_time_factor == 1.0 and run.port == 502


# --- the graph -----------------------------------------------------------------------------
@pytest.mark.ros
@pytest.mark.graph
@pytest.mark.slow
def test_commission_field_writes_a_file_the_field_launch_holds_80c_with(tmp_path):
    pytest.importorskip('rclpy')
    from rosgraph import free_port, fresh_domain_id, ros_env, run_cli
    from skintrace_plant.presets import PAPER
    out = tmp_path / 'out'
    env = ros_env(fresh_domain_id())
    # 40 samples (the identification's least): the experiment is the command's longest
    # graph run at R = 20 (0.5 s of wall time per sample)
    res, s = run_cli(['commission', '--field', 'generic', '--real-time-factor', '20',
                      '--out', str(out), '--no-baselines', '--max-samples', '40', '--json'],
                     env, timeout_s=400)
    assert res.returncode == 0, res.stderr[-3000:]
    print('commission --field:', json.dumps({k: s[k] for k in (
        'wall_s', 'wall_experiment_s', 'wall_tune_s', 'wall_verify_s', 'experiment_samples')}),
        json.dumps(s['model']), json.dumps(s['verification']))
    assert s['power_source'] == 'heating/applied'
    assert s['verification_flow_step'].startswith('skipped')
    assert s['field']['profile'] == 'generic' and s['field']['device'] == 'simulated'
    assert s['experiment_max_temperature_c'] < 90.0
    # the identified model against the device's pipe (the paper preset): d within one
    # sample (the bridge samples the device at another phase than its own steps: a
    # fractional delay) and the static gain within 5 %: the inputs' noise (0.05 K each,
    # the median of 3) and the 0.1 K register resolution are < 0.3 % of the experiment's
    # rise of tens of K, the meter noise 0.2 %, the drive's ramp (50 Hz/s over 10 s
    # samples) a few % of the first interval after a level change only
    m = s['model']
    true_gain = PAPER.k0_w_per_hz2 * PAPER.model.gain_k_per_w
    assert abs(m['d'] - PAPER.model.d) <= 1, m
    assert abs(m['static_gain_k_per_hz2'] - true_gain) / true_gain < 0.05, (m, true_gain)
    assert abs(m['k0_w_per_hz2'] - PAPER.k0_w_per_hz2) / PAPER.k0_w_per_hz2 < 0.02, m
    v = s['verification']
    assert v['load'] is None and abs(v['final_temperature_c'] - 80.0) <= 1.0, v
    params = out / 'params.yaml'
    assert s['params_file'] == str(params)
    doc = yaml.safe_load(params.read_text())
    assert {'/**/ladrc_controller', '/**/frequency_commander', '/**/converter_bridge',
            '/**/temperature_bridge', '/**/pipe_plant'} <= set(doc)
    # the written file, alone, runs the field circuit and holds 80 C (600 s: the
    # verification above settled within 250 s; at R = 10, as the field fault runs: at 20
    # under the suite's load the bridges' start-up spanned samples, and the controller
    # took the silence for a stale sensor)
    res, u = run_cli(['up', '--launch', 'field.launch.yaml', '--arg', f'config:={params}',
                      '--arg', f'port:={free_port()}', '--real-time-factor', '10',
                      '--duration-s', '600', '--json', '--log-dir', str(tmp_path / 'logs'),
                      '--timeout-s', '200'], env, timeout_s=300)
    assert res.returncode == 0 and u and u['ok'], (res.stdout[-2000:], res.stderr[-2000:])
    print('up:', json.dumps({k: u.get(k) for k in (
        'final_measured_c', 'max_measured_c', 'settling_time_s', 'overshoot_pct', 'steps')}))
    assert u['temperature_source'].startswith('measured')
    assert abs(u['final_measured_c'] - 80.0) <= 0.5, u
    assert u['max_measured_c'] <= 90.0, u
    with open(out / 'report.json') as fh:
        assert json.load(fh)['power_source'] == 'heating/applied'
