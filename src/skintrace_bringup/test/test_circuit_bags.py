"""Identification that knows when it cannot know, and bags of several circuits
(``--circuit NAME`` in ``identify`` and ``bag plot``, ``circuit`` of the player).
Pure (bags written with rosbags; no ROS graph)."""

import json

import numpy as np
import pytest

from skintrace_bringup.bag import samples as bagdata
from skintrace_bringup.cli import main
from skintrace_control.identification import synthetic_data


def _excited(tmp_path, name='bag', **kw):
    data = synthetic_data(0.2, 4, 131)
    t = 500.0 + 10.0 * np.arange(data.temperature_c.size)
    return bagdata.write_bag(str(tmp_path / name), t, data.temperature_c, data.frequency_hz,
                             power_w=data.power_w, **kw)


def _settled(tmp_path):
    # a loop holding its setpoint: small corrections around one frequency (0.3 Hz), the
    # temperature at the level it holds (80 C over ambient 0 C) with 0.05 K of noise
    n = 131
    rng = np.random.default_rng(3)
    f = 137.0 + 0.3 * rng.standard_normal(n - 1)
    y = 80.0 + 0.05 * rng.standard_normal(n)
    p = 0.67 * f * f
    return bagdata.write_bag(str(tmp_path / 'settled'), 10.0 * np.arange(n), y, f, power_w=p)


def _last_json(text):
    return json.loads(text.strip().splitlines()[-1])


def test_identify_without_excitation_exits_2_and_writes_nothing(tmp_path, capsys):
    bag = _settled(tmp_path)
    model = tmp_path / 'model.yaml'
    assert main(['identify', '--bag', bag, '--scale', 'measured-power', '--out', str(model),
                 '--json']) == 2
    cap = capsys.readouterr()
    err = [line for line in cap.err.splitlines() if line.strip()]
    assert len(err) == 1 and 'not enough excitation' in err[0] and 'no model written' in err[0]
    assert not model.exists()
    out = _last_json(cap.out)
    assert out['ok'] is False and out['out'] is None
    exc = out['excitation']
    assert not exc['sufficient'] and exc['identifiability'] < exc['min_identifiability']


def test_identify_with_excitation_reports_its_measure(tmp_path, capsys):
    bag = _excited(tmp_path)
    model = tmp_path / 'model.yaml'
    assert main(['identify', '--bag', bag, '--scale', 'measured-power', '--start', '30',
                 '--out', str(model), '--json']) == 0
    out = _last_json(capsys.readouterr().out)
    assert model.exists() and out['ok'] is True and out['d'] == 6
    exc = out['excitation']
    assert exc['sufficient'] and exc['identifiability'] > 10 * exc['min_identifiability']
    assert exc['input_cv'] > 0.1


def test_a_multi_circuit_bag_needs_the_circuit(tmp_path, capsys):
    bag = _excited(tmp_path, namespaces=('circuit_1', 'circuit_2'))
    assert bagdata.circuits_in(['/circuit_1/pipe/temperature', '/circuit_2/pipe/temperature',
                                '/clock']) == ['circuit_1', 'circuit_2']
    capsys.readouterr()
    assert main(['identify', '--bag', bag, '--scale', 'measured-power']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'several circuits (circuit_1, circuit_2): give --circuit NAME' \
        in err[0], err
    assert main(['identify', '--bag', bag, '--scale', 'measured-power', '--start', '30',
                 '--circuit', 'circuit_2', '--json']) == 0
    out = _last_json(capsys.readouterr().out)
    assert out['d'] == 6 and out['bag']['circuit'] == 'circuit_2'
    assert main(['identify', '--bag', bag, '--circuit', 'circuit_7']) == 2
    assert "no circuit 'circuit_7' (circuits: circuit_1, circuit_2)" in capsys.readouterr().err
    png = tmp_path / 'plot.png'
    assert main(['bag', 'plot', bag, str(png)]) == 2
    assert 'several circuits (circuit_1, circuit_2)' in capsys.readouterr().err
    assert main(['bag', 'plot', bag, str(png), '--circuit', '/circuit_1']) == 0
    assert png.stat().st_size > 1000


def test_the_player_reads_one_circuit_or_names_them():
    have = ['/circuit_1/pipe/temperature', '/circuit_2/pipe/temperature', '/clock']
    assert bagdata.circuit_topics(['/pipe/temperature'], have, 'circuit_2') == \
        ['/circuit_2/pipe/temperature']
    with pytest.raises(ValueError, match=r'under the circuits circuit_1, circuit_2: give the '
                                         r'circuit \(circuit:=NAME\)'):
        bagdata.circuit_topics(['/pipe/temperature'], have)
    assert bagdata.circuit_topics(['/pipe/temperature'], ['/pipe/temperature']) == \
        ['/pipe/temperature']
