"""The safety envelope on the offline paths a value takes: parameter files
(``param check``, the check ``up`` runs before any node starts) and the flags of
``simulate`` and ``commission``. Pure (no ROS graph)."""

import pathlib

import pytest
import yaml

from skintrace_bringup.cli import main
from skintrace_bringup.launch_file import NodeSpec
from skintrace_bringup.parameters import check_param_file, check_specs

TOP = pathlib.Path(__file__).resolve().parents[3]


def _file(tmp_path, name, controller):
    doc = yaml.safe_load((TOP / 'config' / 'paper.yaml').read_text())
    doc['/**/ladrc_controller']['ros__parameters'].update(controller)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc))
    return path


@pytest.mark.parametrize('controller, said', [
    ({'setpoint_c': 150.0}, '(150 + 15) = 165 C must lie below trip_c (110 C)'),
    ({'setpoint_c': 100.0, 'trip_c': 105.0}, '(100 + 15) = 115 C must lie below trip_c (105 C)'),
])
def test_param_check_refuses_a_setpoint_whose_band_reaches_the_trip(tmp_path, capsys,
                                                                     controller, said):
    path = _file(tmp_path, 'sp.yaml', controller)
    found = check_param_file(str(path))
    assert len(found) == 1 and 'rule alarm_band_below_trip' in found[0] and said in found[0]
    capsys.readouterr()
    assert main(['param', 'check', str(path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'ladrc_controller: rule alarm_band_below_trip' in err[0]


def test_up_check_refuses_the_file_and_an_override_alike(tmp_path):
    cfg = str(TOP / 'config' / 'paper.yaml')
    nodes = ('pipe_plant', 'ladrc_controller', 'frequency_commander')

    def specs(files, **ctl):
        return [NodeSpec(package='x', executable=e, name=e, param_files=list(files),
                         params={k: str(v) for k, v in (ctl if e == 'ladrc_controller'
                                                        else {}).items()})
                for e in nodes]
    check_specs(specs([cfg]))
    with pytest.raises(ValueError, match='rule alarm_band_below_trip') as err:
        check_specs(specs([cfg], setpoint_c='120.0'))
    assert '\n' not in str(err.value)
    with pytest.raises(ValueError, match='rule alarm_band_below_trip'):
        check_specs(specs([str(_file(tmp_path, 'trip.yaml', {'setpoint_c': 100.0,
                                                             'trip_c': 105.0}))]))


def test_simulate_refuses_a_setpoint_whose_band_reaches_the_trip(capsys):
    assert main(['simulate', '--setpoint-c', '120', '--duration-s', '50']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and '--setpoint-c 120: rule alarm_band_below_trip' in err[0], err
    # the bare loop has no trip: nothing to protect there
    assert main(['simulate', '--setpoint-c', '120', '--duration-s', '50', '--supervision',
                 'none', '--json']) == 0


def test_commission_refuses_its_flags_before_it_creates_anything(tmp_path, capsys):
    out = tmp_path / 'c'
    assert main(['commission', '--setpoint-c', '100', '--out', str(out)]) == 2
    err = capsys.readouterr().err
    assert 'rule alarm_band_below_trip of ladrc_controller' in err and not out.exists()


def test_unknown_node_names_and_keys_are_errors_in_check_and_at_up(tmp_path, capsys):
    typo = tmp_path / 'typo.yaml'
    typo.write_text('/**/ladrc_controler:\n  ros__parameters:\n    setpoint_c: 60.0\n'
                    '/**/pipe_plant:\n  ros__parameters:\n    setpont_c: 60.0\n')
    found = check_param_file(str(typo))
    assert "unknown node 'ladrc_controler'" in found[0] and \
        "did you mean 'ladrc_controller'?" in found[0]
    assert "/**/pipe_plant: unknown parameter 'setpont_c' of pipe_plant" in found[1]
    assert main(['param', 'check', str(typo)]) == 1
    nodes = ('pipe_plant', 'ladrc_controller', 'frequency_commander')
    with pytest.raises(ValueError, match="unknown node 'ladrc_controler'"):
        check_specs([NodeSpec(package='x', executable=e, name=e, param_files=[str(typo)],
                              params={}) for e in nodes])
    # the shipped file: every name known
    assert check_param_file(str(TOP / 'config' / 'paper.yaml')) == []
