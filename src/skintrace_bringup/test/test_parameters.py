"""docs/parameters.md is what the schemas generate; every shipped parameter file
passes the checks; a circuit whose nodes disagree on a loop-wide value is refused
before any node starts. Pure (no ROS graph)."""

import pathlib

import pytest
import yaml

from skintrace_bringup.launch_file import NodeSpec
from skintrace_bringup.parameters import (check_param_file, check_specs, parameter_count,
                                          render_docs, schemas)

TOP = pathlib.Path(__file__).resolve().parents[3]
CONFIGS = sorted((TOP / 'config').glob('*.yaml'))


def test_committed_docs_equal_the_generated_ones():
    committed = (TOP / 'docs' / 'parameters.md').read_text(encoding='utf-8')
    assert committed == render_docs(), ('docs/parameters.md is stale: run '
                                        './skintrace param docs --out docs/parameters.md')


def test_docs_cover_every_parameter_of_every_node():
    text = render_docs()
    for exe, schema in schemas().items():
        assert f'## `{schema.node}`' in text, exe
        for spec in schema.specs:
            assert f'| `{spec.name}` |' in text, (exe, spec.name)
    # both control laws of the controller
    assert '### LADRC' in text and '### PID' in text and '| `kp` |' in text
    assert set(schemas()) == {'pipe_plant', 'ladrc_controller', 'frequency_commander',
                              'temperature_limiter', 'exciter', 'bag_recorder', 'bag_player',
                              'foxglove_bridge', 'opcua_gateway', 'converter_bridge',
                              'temperature_bridge'}
    # realtime_priority and parameter_store once, under "Every node"
    from skintrace_infra.node_main import NODE_MAIN
    shared = len(NODE_MAIN.specs)
    rows = text.count('\n| `')
    assert rows == sum(len(set(s.names())) for s in schemas().values()) + shared
    assert parameter_count() == rows - shared + shared * len(schemas())


@pytest.mark.parametrize('path', CONFIGS, ids=[p.name for p in CONFIGS])
def test_every_shipped_parameter_file_passes(path):
    assert check_param_file(path) == []


def test_a_config_whose_nodes_disagree_is_reported(tmp_path):
    doc = yaml.safe_load((TOP / 'config' / 'paper.yaml').read_text())
    doc['/**/ladrc_controller']['ros__parameters']['sample_period_s'] = 5.0
    doc['/**/frequency_commander']['ros__parameters']['f_max_hz'] = 250.0
    doc['/**/pipe_plant']['ros__parameters']['mode'] = 'lockstp'
    bad = tmp_path / 'bad.yaml'
    bad.write_text(yaml.safe_dump(doc))
    found = check_param_file(bad)
    assert "pipe_plant mode: must be one of lockstep, realtime, got 'lockstp'" in found
    assert any(line.startswith('sample_period_s disagrees: pipe_plant sample_period_s=10, '
                               'ladrc_controller sample_period_s=5, frequency_commander '
                               'sample_period_s=10') for line in found)
    assert any(line.startswith('f_max_hz disagrees') and 'frequency_commander f_max_hz=250'
               in line for line in found)


def _spec(exe, pkg, files=(), **params):
    return NodeSpec(package=pkg, executable=exe, name=exe, param_files=list(files),
                    params={k: str(v) for k, v in params.items()})


def test_check_specs_uses_files_then_overrides(tmp_path):
    cfg = str(TOP / 'config' / 'paper.yaml')
    good = [_spec('pipe_plant', 'skintrace_plant', [cfg], duration_s='100.0'),
            _spec('ladrc_controller', 'skintrace_control', [cfg]),
            _spec('frequency_commander', 'skintrace_control', [cfg])]
    check_specs(good)
    bad = good[:2] + [_spec('frequency_commander', 'skintrace_control', [cfg],
                            sample_period_s='1.0')]
    with pytest.raises(ValueError) as err:
        check_specs(bad)
    text = str(err.value)
    assert '\n' not in text and 'frequency_commander sample_period_s=1' in text
    assert 'pipe_plant sample_period_s=10' in text
    # the commander with its own k0 does not use the preset: no disagreement
    other = tmp_path / 'other.yaml'
    other.write_text(yaml.safe_dump({'/**/pipe_plant': {'ros__parameters': {
        'preset': 'paper'}}, '/**/ladrc_controller': {'ros__parameters': {
            'plant_preset': 'paper'}}, '/**/frequency_commander': {'ros__parameters': {
                'plant_preset': 'something_else', 'k0_w_per_hz2': 0.67}}}))
    check_specs([_spec(e, 'x', [str(other)]) for e in
                 ('pipe_plant', 'ladrc_controller', 'frequency_commander')])
    # the simulated plant (the truth) may differ from the design model on purpose
    # (commissioning, robustness runs); controller and commander must agree
    truth = tmp_path / 'truth.yaml'
    truth.write_text(yaml.safe_dump({'/**/pipe_plant': {'ros__parameters': {
        'preset': 'physical'}}, '/**/ladrc_controller': {'ros__parameters': {
            'plant_preset': 'paper'}}, '/**/frequency_commander': {'ros__parameters': {
                'plant_preset': 'paper'}}}))
    check_specs([_spec(e, 'x', [str(truth)]) for e in
                 ('pipe_plant', 'ladrc_controller', 'frequency_commander')])
    split = tmp_path / 'split.yaml'
    split.write_text(yaml.safe_dump({'/**/ladrc_controller': {'ros__parameters': {
        'plant_preset': 'paper'}}, '/**/frequency_commander': {'ros__parameters': {
            'plant_preset': 'physical'}}}))
    with pytest.raises(ValueError, match='design_model disagrees'):
        check_specs([_spec(e, 'x', [str(split)]) for e in
                     ('pipe_plant', 'ladrc_controller', 'frequency_commander')])


def test_up_refuses_a_disagreeing_circuit_before_starting_nodes(tmp_path):
    pytest.importorskip('ament_index_python', reason='ament_index_python (ROS) not installed')
    from skintrace_bringup.cli.up import build_specs
    from skintrace_bringup.launch_file import LaunchError, resolve_launch_path
    try:
        launch = resolve_launch_path('paper.launch.yaml')
    except LaunchError as exc:
        pytest.fail(f'workspace not built: {exc}')
    doc = yaml.safe_load((TOP / 'config' / 'paper.yaml').read_text())
    doc['/**/pipe_plant']['ros__parameters']['sample_period_s'] = 20.0
    bad = tmp_path / 'bad.yaml'
    bad.write_text(yaml.safe_dump(doc))
    with pytest.raises(ValueError, match='sample_period_s disagrees: pipe_plant '
                                         'sample_period_s=20, ladrc_controller'):
        build_specs(launch, {'config': str(bad)}, 1, None)
    specs, _ = build_specs(launch, {'config': str(TOP / 'config' / 'paper.yaml')}, 2, None)
    assert len(specs) == 8      # plant, controller, commander, limiter per circuit


def test_param_docs_and_check_verbs(tmp_path, capsys):
    from skintrace_bringup.cli import main
    out = tmp_path / 'parameters.md'
    assert main(['param', 'docs', '--out', str(out)]) == 0
    assert out.read_text(encoding='utf-8') == render_docs()
    assert main(['param', 'check', str(TOP / 'config' / 'paper.yaml')]) == 0
    doc = yaml.safe_load((TOP / 'config' / 'paper.yaml').read_text())
    doc['/**/ladrc_controller']['ros__parameters']['plant_preset'] = 'long_pipe'
    bad = tmp_path / 'bad.yaml'
    bad.write_text(yaml.safe_dump(doc))
    capsys.readouterr()
    assert main(['param', 'check', str(bad)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"{bad}: design_model disagrees: "
                   "ladrc_controller plant_preset='long_pipe', "
                   "frequency_commander plant_preset='paper'"]
    assert main(['param', 'check']) == 2          # no FILE: one line, exit 2
    assert main(['param', 'get']) == 2            # the graph verbs still want a NODE


def test_the_limiter_limit_must_lie_above_the_controller_trip(tmp_path):
    from skintrace_bringup.parameters import protection_order
    assert protection_order({'temperature_limiter': {}, 'ladrc_controller': {}}) is None
    assert protection_order({'ladrc_controller': {'trip_c': 130.0}}) is None  # no limiter
    line = protection_order({'temperature_limiter': {'limit_c': 110.0},
                             'ladrc_controller': {'trip_c': 110.0}})
    assert 'limit_c (110 degC) must lie above ladrc_controller trip_c (110 degC)' in line
    cfg = tmp_path / 'low.yaml'
    cfg.write_text(yaml.safe_dump({'temperature_limiter': {'ros__parameters': {'limit_c': 105.0}},
                                   '/**/ladrc_controller': {'ros__parameters': {}}}))
    with pytest.raises(ValueError, match='must lie above'):
        check_specs([_spec('temperature_limiter', 'skintrace_protection', [str(cfg)]),
                     _spec('ladrc_controller', 'skintrace_control', [str(cfg)])])
