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


# --- the safety envelope, through the validator (a stand-in node, no ROS) ----------

class _Param:
    def __init__(self, value):
        self.value = value


class _FakeNode:
    """What ParameterValidator reads of a node: its parameters and the callback hook."""

    def __init__(self, values):
        self._parameters = {k: _Param(v) for k, v in dict(values, parameter_store='').items()}
        self.callbacks = []

    def has_parameter(self, name):
        return name in self._parameters

    def get_parameter(self, name):
        return self._parameters[name]

    def add_on_set_parameters_callback(self, cb):
        self.callbacks.append(cb)


def _band_schema():
    from skintrace_infra.params import Envelope, NodeSchema, ParamSpec, Rule
    return NodeSchema('n', 'n', (
        ParamSpec('setpoint_c', 'float', 80.0, 'sp', 'degC', -20.0, 200.0),
        ParamSpec('trip_c', 'float', 110.0, 'trip', 'degC', -20.0, 300.0),
    ), envelope=Envelope((Rule('setpoint_below_trip', 'setpoint_c < trip_c',
                                lambda v: None if v['setpoint_c'] < v['trip_c']
                                else f"setpoint_c {v['setpoint_c']:g} >= trip_c",
                                ('setpoint_c', 'trip_c')),)))


def test_a_set_that_breaks_the_envelope_is_refused_with_the_rule_name():
    from skintrace_infra.params import ParameterValidator
    applied = []
    v = ParameterValidator(_FakeNode({'setpoint_c': 80.0, 'trip_c': 110.0}), _band_schema(),
                           apply=applied.append)
    ok, reason = v.judge({'setpoint_c': 120.0})
    assert not ok and reason == 'rule setpoint_below_trip: setpoint_c 120 >= trip_c'
    assert applied == []        # nothing applied: the node keeps its value
    ok, reason = v.judge({'setpoint_c': 100.0})
    assert ok and applied == [{'setpoint_c': 100.0}]


def test_a_start_outside_the_envelope_is_one_value_error():
    from skintrace_infra.params import ParameterValidator
    with pytest.raises(ValueError, match='n: the parameters break the safety envelope: rule '
                                         'setpoint_below_trip'):
        ParameterValidator(_FakeNode({'setpoint_c': 120.0, 'trip_c': 110.0}), _band_schema())


def test_envelope_names_are_unique_and_removable():
    from skintrace_infra.params import Envelope, Rule
    env = Envelope()
    env.add(Rule('a', 'a', lambda v: None))
    with pytest.raises(ValueError, match="'a' exists already"):
        env.add(Rule('a', 'again', lambda v: None))
    env.remove('a')
    assert len(env) == 0


def test_the_parameter_store_round_trips_and_refuses_a_non_mapping(tmp_path):
    from skintrace_infra.params import load_store, save_store
    path = tmp_path / 'sub' / 'ctl.yaml'
    assert load_store(str(path)) == {}              # none yet: nothing to restore
    save_store(str(path), {'setpoint_c': 60.0, 'omega_c': 0.5})
    assert load_store(str(path)) == {'setpoint_c': 60.0, 'omega_c': 0.5}
    assert [p.name for p in path.parent.iterdir()] == ['ctl.yaml']   # no temporary left
    path.write_text('- not\n- a mapping\n')
    with pytest.raises(ValueError, match='not a mapping of parameter names'):
        load_store(str(path))


def test_values_of_maps_a_configuration_by_the_schema_names_and_kinds():
    """A configuration object's attributes named like the schema's parameters, each as
    its kind (an enum's value, a numpy scalar as float); None and unknown ones left out."""
    import enum

    import numpy as np

    class Mode(enum.Enum):
        REALTIME = 'realtime'

    class Config:
        sample_period_s = np.float64(5.0)
        mode = Mode.REALTIME
        count = np.int64(7)
        flag = None                 # not set: not written
        other = 1.0                 # not a parameter

    schema = NodeSchema('n', 'n', (H, MODE, N, FLAG))
    got = schema.values_of(Config())
    assert got == {'sample_period_s': 5.0, 'mode': 'realtime', 'count': 7}
    assert [type(v) for v in got.values()] == [float, str, int]


def test_section_refuses_a_value_the_node_would_refuse():
    schema = NodeSchema('n', 'n', (H, MODE, N))
    assert schema.section({'count': 3, 'use_sim_time': True}) == {
        'ros__parameters': {'count': 3, 'use_sim_time': True}}
    with pytest.raises(ValueError, match=r'n: count must lie in \[1, 1000\], got 0; mode'):
        schema.section({'count': 0, 'mode': 'fast'})


def test_an_integer_given_to_a_float_parameter_is_taken_as_a_float():
    """``ros2 param set NODE setpoint_c 60`` sends an INTEGER: rclpy alone refuses it
    ("Wrong parameter type"); the validator widens it and the rules still judge it."""
    rclpy = pytest.importorskip('rclpy', reason='rclpy (ROS) not installed')
    from rclpy.parameter import Parameter
    from skintrace_infra.params import ParameterValidator, declare_all
    from skintrace_infra.params import ParamSpec as Spec
    schema = NodeSchema('n', 'n', _band_schema().specs + (
        Spec('gains_w', 'float[]', [1.0], 'gains', 'W'),
        Spec('count', 'int', 3, 'count', '', 0, 10)), envelope=_band_schema().envelope)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=0)
    try:
        node = rclpy.create_node('widen_test', context=ctx, start_parameter_services=False)
        declare_all(node, schema)
        ParameterValidator(node, schema)
        res = node.set_parameters([Parameter('setpoint_c', value=60)])[0]
        assert res.successful, res.reason
        assert node.get_parameter('setpoint_c').type_ == Parameter.Type.DOUBLE
        assert node.get_parameter('setpoint_c').value == 60.0
        res = node.set_parameters([Parameter('setpoint_c', value=150)])[0]
        assert not res.successful and res.reason.startswith('rule setpoint_below_trip')
        assert node.get_parameter('setpoint_c').value == 60.0
        res = node.set_parameters([Parameter('gains_w', value=[2, 3])])[0]
        assert res.successful and list(node.get_parameter('gains_w').value) == [2.0, 3.0]
        res = node.set_parameters([Parameter('count', value=4)])[0]
        assert res.successful and node.get_parameter('count').type_ == Parameter.Type.INTEGER
        res = node.set_parameters([Parameter('setpoint_c', value='hot')])[0]
        assert not res.successful and 'type' in res.reason
        assert node.get_parameter('setpoint_c').value == 60.0
        node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)


def test_an_integer_range_has_no_tolerance_at_its_ends():
    """rclpy's IntegerRange is exact: one past the end of an int parameter's range is
    refused, while a float range keeps rclpy's relative tolerance at its ends."""
    from skintrace_infra.params import REL_TOL, ParamSpec
    seed = ParamSpec('noise_seed', 'int', 0, 'seed', '', 0, 2**31 - 1)
    assert seed.check(2**31 - 1) is None
    assert 'must lie in' in seed.check(2**31)
    gain = ParamSpec('gain', 'float', 1.0, 'gain', '', 0.0, 2.0)
    assert gain.check(2.0 * (1 + 0.5 * REL_TOL)) is None
    assert 'must lie in' in gain.check(2.0 * (1 + 10 * REL_TOL))
