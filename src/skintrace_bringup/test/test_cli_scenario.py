"""`skintrace simulate --scenario`: the shutdown contract, in process."""

import json
import math

import pytest

from skintrace_bringup.cli import main

CONTRACT = ('coldest_min_c', 'protection_c', 'margin_k', 'energy_balance_error_pct',
            'no_touch_time_s')


def run_json(capsys, *args, rc=0):
    code = main(['simulate', *args, '--json'])
    out = capsys.readouterr()
    assert code == rc, out.err
    return json.loads(out.out.strip().splitlines()[-1])


def test_shutdown_scenario_contract(capsys):
    out = run_json(capsys, '--plant', 'pipeline', '--scenario', 'shutdown.yaml')
    for key in CONTRACT + ('energy_kwh', 'settling_time_s', 'mode_changes', 'trips'):
        assert key in out, key
    assert out['coldest_min_c'] >= out['protection_c'] + out['margin_k']
    assert (out['protection_c'], out['margin_k']) == (25.0, 5.0)
    assert out['energy_balance_error_pct'] < 0.1
    assert out['no_touch_time_s'] == pytest.approx(out['no_touch_time_model_s'], rel=0.10)
    # 80 C to 25 C over 4 C seawater at zero flow: tau ln(76/21), tau = 22272 s
    assert out['no_touch_time_s'] == pytest.approx(22272.0 * math.log(76.0 / 21.0), rel=0.03)
    assert out['energy_kwh'] < 0.8 * out['energy_maintain_kwh']
    assert [m['operating_mode'] for m in out['operating_modes']] == [
        'maintain', 'shutdown_hold', 'preheat', 'maintain']
    assert out['trips'] == 0
    # the model run with the heating off from the zero-flow state is the closed form's
    assert out['no_touch_time_s'] == pytest.approx(out['no_touch_time_model_s'], rel=1e-6)
    # the figures docs/models.md states for this command (the shutdown table)
    assert out['energy_kwh'] == pytest.approx(305.2, abs=0.05)
    assert out['energy_maintain_kwh'] == pytest.approx(463.7, abs=0.05)
    assert out['coldest_min_c'] == pytest.approx(30.96, abs=0.005)
    assert round(out['no_touch_time_s']) == 28044
    assert out['zero_flow_at_s'] == 4200.0 and out['preheat_ready_s'] == 52190.0


def test_operating_mode_maintain_holds_the_setpoint_throughout(capsys):
    out = run_json(capsys, '--plant', 'pipeline', '--scenario', 'shutdown',
                   '--operating-mode', 'maintain')
    assert [m['operating_mode'] for m in out['operating_modes']] == ['maintain']
    assert out['coldest_min_c'] > 79.0
    assert 'energy_maintain_kwh' not in out
    # docs/models.md's maintain column
    assert out['energy_kwh'] == pytest.approx(463.7, abs=0.05)
    assert round(out['no_touch_time_s']) == 28647 and out['preheat_ready_s'] is None


def test_zero_flow_is_accepted_by_the_pipeline_plant_only(capsys):
    out = run_json(capsys, '--plant', 'pipeline', '--velocity-m-s', '0', '--setpoint-c', '40',
                   '--duration-s', '20000')
    assert out['velocity_m_s'] == 0.0 and abs(out['final_temperature_c'] - 40.0) < 0.5
    assert out['energy_balance_error_pct'] < 0.1
    code = main(['simulate', '--plant', 'paper', '--velocity-m-s', '0'])
    err = capsys.readouterr().err
    assert code == 2 and 'must be > 0' in err and 'Traceback' not in err


def test_bad_scenario_is_one_line(capsys):
    code = main(['simulate', '--scenario', 'no_such_scenario'])
    err = capsys.readouterr().err
    assert code == 2 and 'no scenario' in err and 'shutdown' in err
    code = main(['simulate', '--operating-mode', 'maintain'])
    assert code == 2 and '--scenario' in capsys.readouterr().err


def test_report_scenario_figure(tmp_path):
    from skintrace_bringup.cli.scenario_report import run_named, write_figure
    sc, tr, summary = run_named('shutdown')
    path = write_figure(tr, summary, str(tmp_path / 'scenario_shutdown.png'))
    with open(path, 'rb') as fh:
        assert fh.read(8) == b'\x89PNG\r\n\x1a\n'
    assert tr.line_temperatures_c.shape == (len(tr), 100)
    assert summary['coldest_min_c'] >= 30.0 and summary['energy_kwh'] > 0
