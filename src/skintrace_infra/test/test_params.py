"""The parameter schema (pure): checks with reasons, descriptors, loop-wide agreement,
documentation tables. Milliseconds, no ROS graph."""

import subprocess
import sys

import pytest

from skintrace_infra.params import (NodeSchema, ParamSpec, check_loop, loop_disagreements,
                                    markdown_table)

H = ParamSpec('sample_period_s', 'float', 10.0, 'Sample period h', 's', 0.001, 3600.0,
              read_only=True, loop_key='sample_period_s')
MODE = ParamSpec('mode', 'str', 'lockstep', 'Time mode', choices=('lockstep', 'realtime'))
N = ParamSpec('count', 'int', 3, 'A count', 'samples', 1, 1000)
FLAG = ParamSpec('flag', 'bool', False, 'A flag')
STEPS = ParamSpec('times_s', 'float[]', [0.0], 'Times', 's')
TOPICS = ParamSpec('topics', 'str[]', None, 'Topics', default_doc='not set')


@pytest.mark.parametrize('spec, value, words', [
    (H, float('nan'), 'finite'),
    (H, float('inf'), 'finite'),
    (H, -1.0, 'must lie in [0.001, 3600]'),
    (H, 3600.5, 'must lie in'),
    (H, 'ten', 'number'),
    (H, True, 'number'),              # a bool is not a number
    (MODE, 'lockstp', 'must be one of lockstep, realtime'),
    (MODE, 3, 'string'),
    (N, 2.5, 'integer'),
    (N, 0, 'must lie in [1, 1000]'),
    (FLAG, 1, 'true or false'),
    (STEPS, [0.0, float('nan')], 'element'),
    (STEPS, 'abc', 'list'),
    (TOPICS, [1], 'element'),
])
def test_a_bad_value_is_rejected_with_a_reason(spec, value, words):
    reason = spec.check(value)
    assert reason and words in reason, reason


@pytest.mark.parametrize('spec, value', [
    (H, 0.001), (H, 3600.0), (H, 10), (H, 0.001 * (1 - 1e-7)),   # rclpy's tolerance at the ends
    (MODE, 'realtime'), (N, 1), (N, 1000), (FLAG, True), (STEPS, [0.0, 500.0]),
    (TOPICS, None), (TOPICS, ['/a', 'b']),
])
def test_a_good_value_passes(spec, value):
    assert spec.check(value) is None


def test_a_spec_refuses_an_inconsistent_definition():
    with pytest.raises(ValueError, match='default'):
        ParamSpec('x', 'float', 5.0, 'x', lo=0.0, hi=1.0)
    with pytest.raises(ValueError, match='both lo and hi'):
        ParamSpec('x', 'float', 0.5, 'x', lo=0.0)
    with pytest.raises(ValueError, match='choices need a str'):
        ParamSpec('x', 'int', 1, 'x', choices=('a',))
    with pytest.raises(ValueError, match='kind'):
        ParamSpec('x', 'double', 1.0, 'x')
    with pytest.raises(ValueError, match='twice'):
        NodeSchema('n', 'n', (H, H))


def test_but_changes_a_copy_and_keeps_the_range():
    other = H.but(description='Another description', default=5.0)
    assert (other.lo, other.hi, other.loop_key) == (H.lo, H.hi, H.loop_key)
    assert other.default == 5.0 and H.default == 10.0


def test_descriptor_is_typed_ranged_read_only_and_names_the_choices():
    pytest.importorskip('rcl_interfaces', reason='rcl_interfaces (ROS) not installed')
    from rcl_interfaces.msg import ParameterType
    from skintrace_infra.params import descriptor
    d = descriptor(H)
    assert d.type == ParameterType.PARAMETER_DOUBLE and d.read_only
    r = d.floating_point_range[0]
    assert (r.from_value, r.to_value, r.step) == (0.001, 3600.0, 0.0)
    assert '[s]' in d.description and not d.integer_range
    d = descriptor(MODE)
    assert d.type == ParameterType.PARAMETER_STRING and not d.read_only
    assert d.additional_constraints == 'one of: lockstep, realtime'
    assert 'one of: lockstep, realtime' in d.description
    d = descriptor(N)
    assert d.type == ParameterType.PARAMETER_INTEGER
    assert (d.integer_range[0].from_value, d.integer_range[0].to_value) == (1, 1000)
    assert descriptor(TOPICS).type == ParameterType.PARAMETER_STRING_ARRAY
    assert descriptor(STEPS).type == ParameterType.PARAMETER_DOUBLE_ARRAY


PRESET = ParamSpec('preset', 'str', 'paper', 'model', loop_key='plant_preset')
PLANT = NodeSchema('plant', 'plant', (PRESET, H))
CTRL = NodeSchema('ctrl', 'ctrl', (PRESET.but(name='plant_preset'), H))
CMD = NodeSchema('cmd', 'cmd', (PRESET.but(name='plant_preset'), H,
                                ParamSpec('k0', 'float', 0.0, 'k0', lo=0.0, hi=1e6)),
                 inactive=lambda v: ('plant_preset',) if v.get('k0', 0.0) > 0 else ())
SCHEMAS = {'plant': PLANT, 'ctrl': CTRL, 'cmd': CMD}


def test_loop_values_that_agree_pass_and_defaults_count():
    assert loop_disagreements({'plant': {'sample_period_s': 10.0}, 'ctrl': {},
                               'cmd': {'sample_period_s': 10}}, SCHEMAS) == []
    check_loop({'plant': {}, 'ctrl': {}, 'other': {'sample_period_s': 1.0}}, SCHEMAS)


def test_a_disagreement_names_the_nodes_and_values():
    lines = loop_disagreements({'plant': {'sample_period_s': 10.0},
                                'ctrl': {'sample_period_s': 5.0}, 'cmd': {}}, SCHEMAS)
    assert lines == ['sample_period_s disagrees: plant sample_period_s=10, '
                     'ctrl sample_period_s=5, cmd sample_period_s=10']
    # a node that leaves it at its default disagrees with a file that sets another value
    lines = loop_disagreements({'plant': {'preset': 'long_pipe'}, 'ctrl': {}}, SCHEMAS)
    assert lines == ["plant_preset disagrees: plant preset='long_pipe', "
                     "ctrl plant_preset='paper'"]
    with pytest.raises(ValueError) as err:
        check_loop({'plant': {'preset': 'a'}, 'ctrl': {'plant_preset': 'b'}}, SCHEMAS, 'f.yaml')
    text = str(err.value)
    assert text.startswith('f.yaml: ') and '\n' not in text and "'a'" in text and "'b'" in text


def test_an_inactive_parameter_is_not_compared():
    assert loop_disagreements({'plant': {'preset': 'x'}, 'ctrl': {'plant_preset': 'x'},
                               'cmd': {'k0': 0.5}}, SCHEMAS) == []
    assert loop_disagreements({'plant': {'preset': 'x'}, 'ctrl': {'plant_preset': 'x'},
                               'cmd': {}}, SCHEMAS)


def test_markdown_table_has_one_row_per_parameter_and_the_derived_default():
    schema = NodeSchema('n', 'n', (H, MODE, ParamSpec('gain', 'float', None, 'Gain', 'W/K',
                                                      0.0, 1e9, default_doc='from the model')))
    table = markdown_table(schema, derived={'gain': 17.5})
    lines = table.splitlines()
    assert len(lines) == 2 + 3
    assert '| `sample_period_s` | float | 10.0 | s | [0.001, 3600.0] | yes |' in table
    assert '`lockstep`, `realtime`' in table
    assert 'from the model (17.5)' in table
    assert 'Loop-wide' in lines[2]


def test_the_schema_modules_import_without_rclpy():
    code = ('import sys\n'
            'import skintrace_infra.params, skintrace_infra.node_main\n'
            'import skintrace_plant.plant_params\n'
            'import skintrace_control.controller_params, skintrace_control.commander_params\n'
            'import skintrace_bringup.bag_params, skintrace_bringup.foxglove_params\n'
            'import skintrace_bringup.parameters\n'
            'assert "rclpy" not in sys.modules, "rclpy imported"\n')
    res = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True)
    if 'No module named' in res.stderr and 'skintrace_' in res.stderr:
        pytest.fail('the workspace is not built/sourced: ' + res.stderr.strip().splitlines()[-1])
    assert res.returncode == 0, res.stderr


def test_no_range_is_restated_in_a_node():
    """One place per range: the node files declare from their schema only."""
    import pathlib
    top = pathlib.Path(__file__).resolve().parents[3]
    nodes = list(top.glob('src/*/*/*_node.py'))
    assert len(nodes) >= 6
    for path in nodes:
        text = path.read_text()
        assert 'finite_in' not in text and 'declare_ranged' not in text, path
        assert 'declare_parameter(' not in text, path
    assert not (top / 'src/skintrace_infra/skintrace_infra/rosutil.py').exists()
