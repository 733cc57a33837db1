"""The project's launch reader types values and honours node attributes as launch_ros
(Jazzy) does, or rejects the file with one line naming what it does not support.
Reference: launch_ros normalize_parameters / evaluate_parameters (a literal keeps its
YAML type, a substituted value is read as YAML, `type:` coerces), launch_yaml's Entity
(respawn is text; respawn_delay a literal number; unknown keys are errors)."""

import textwrap

import pytest

from skintrace_bringup.launch_file import LaunchError, load, yaml_text


def launch(tmp_path, body, args=None):
    path = tmp_path / 'x.launch.yaml'
    path.write_text(textwrap.dedent(body))
    return load(str(path), args or {})


NODE = """
launch:
- arg: {name: d, default: "0"}
- arg: {name: p, default: "15"}
- node:
    pkg: p
    exec: e
    name: n
%s
"""


def node(tmp_path, extra, args=None):
    (spec,), _ = launch(tmp_path, NODE % textwrap.indent(textwrap.dedent(extra), '    '), args)
    return spec


def test_values_are_typed_as_launch_ros_types_them(tmp_path):
    spec = node(tmp_path, """
        param:
        - {name: quoted, value: "0.5"}
        - {name: bare, value: 0.5}
        - {name: two, value: "2"}
        - {name: subst, value: "$(var d)"}
        - {name: as_float, value: "$(var d)", type: float}
        - {name: strings, value: ['/pipe/temperature']}
        - {name: ints, value: [1, 2]}
        - {name: mixed_numbers, value: [1, 2.5]}
        - {name: word, value: header_stamp}
        - {name: flag, value: "$(var d)", type: bool}
    """)
    assert spec.params == {'quoted': '0.5', 'bare': 0.5, 'two': '2', 'subst': 0, 'as_float': 0.0,
                           'strings': ['/pipe/temperature'], 'ints': [1, 2],
                           'mixed_numbers': [1.0, 2.5], 'word': 'header_stamp', 'flag': False}
    assert [type(v) for v in spec.params.values()][:5] == [str, float, str, int, float]
    cmd = spec.command('/bin/e')
    # on the command line each keeps its type (rcl reads -p values as YAML)
    assert "quoted:='0.5'" in cmd and 'bare:=0.5' in cmd and 'as_float:=0.0' in cmd
    import yaml
    given = dict(a.split(':=', 1) for a in cmd if ':=' in a and not a.startswith('__'))
    assert {k: yaml.safe_load(v) for k, v in given.items()} == spec.params


def test_yaml_text_round_trips():
    import yaml
    for v in ('0.5', 0.5, 2, True, 'true', ['a', 'b'], [1.0, 2.0], 'x y', ''):
        assert yaml.safe_load(yaml_text(v)) == v


def test_process_attributes_are_honoured(tmp_path):
    spec = node(tmp_path, """
        output: screen
        on_exit: shutdown
        respawn: "$(var d)"
        respawn_delay: 2.5
        respawn_max_retries: 3
        launch-prefix: "nice -n 5"
        env: [{name: A, value: "1"}]
        cwd: /tmp
        sigterm_timeout: 3.0
        sigkill_timeout: 4.0
    """, {'d': 'true'})
    assert (spec.output, spec.on_exit, spec.respawn, spec.respawn_delay_s,
            spec.respawn_max_retries, spec.prefix, spec.env, spec.cwd, spec.sigterm_timeout_s,
            spec.sigkill_timeout_s) == ('screen', 'shutdown', True, 2.5, 3, ['nice', '-n', '5'],
                                        {'A': '1'}, '/tmp', 3.0, 4.0)
    assert spec.command('/bin/e')[:4] == ['nice', '-n', '5', '/bin/e']


@pytest.mark.parametrize('d, want', [
    ('', ['--port', '15', '', 'tail']),
    ('--fault drop@1:2 --inputs 2', ['--port', '15', '--fault drop@1:2 --inputs 2', 'tail']),
])
def test_args_keep_a_substitution_whole_as_launch_does(tmp_path, d, want):
    # launch (ExecuteProcess._parse_cmdline) splits the literal text into words and keeps
    # each substitution's result, with the text it touches, as one argument
    spec = node(tmp_path, 'args: "--port $(var p) $(var d) tail"', {'d': d})
    assert spec.args == want
    spec = node(tmp_path, 'args: "--x=$(var d) \'a b\'"', {'d': d})
    assert spec.args == [f'--x={d}', 'a b']


@pytest.mark.parametrize('extra, words', [
    ('shell: true', 'shell'),
    ('emulate_tty: true', 'emulate_tty'),
    ('foo: 1', 'foo'),
    ('respawn: true', 'respawn must be text'),
    ('respawn_delay: "$(var d)"', 'respawn_delay'),
    ('on_exit: restart', 'on_exit'),
    ('output: everywhere', 'output'),
    ('param: [{name: x, value: 1, kind: int}]', 'kind'),
])
def test_unsupported_attributes_are_rejected_with_their_name(tmp_path, extra, words):
    with pytest.raises(LaunchError) as err:
        node(tmp_path, extra)
    assert words in str(err.value) and '\n' not in str(err.value)


def test_scoped_group_keeps_its_let_and_unscoped_group_does_not(tmp_path):
    body = """
    launch:
    - arg: {name: record, default: "false"}
    - let: {name: readers, value: "1"}
    - group:
        if: "$(var record)"
        scoped: %s
        children:
        - let: {name: readers, value: "2"}
    - node: {pkg: p, exec: e, param: [{name: n, value: "$(var readers)", type: int}]}
    """
    for scoped, record, want in (('false', 'true', 2), ('false', 'false', 1), ('true', 'true', 1)):
        (spec,), _ = launch(tmp_path, body % scoped, {'record': record})
        assert spec.params == {'n': want}, (scoped, record)


def test_group_actions_key_is_rejected(tmp_path):
    with pytest.raises(LaunchError, match='children'):
        launch(tmp_path, """
        launch:
        - group: {actions: [{node: {pkg: p, exec: e}}]}
        """)


def test_push_ros_namespace_inside_a_group(tmp_path):
    specs, _ = launch(tmp_path, """
    launch:
    - group:
        children:
        - push-ros-namespace: {namespace: c1}
        - node: {pkg: p, exec: e, name: n}
    - node: {pkg: p, exec: e, name: m}
    """)
    assert [s.label for s in specs] == ['c1/n', 'm']


def test_project_launch_files_under_the_reader(tmp_path):
    """Both launch files as the runner reads them: the plant ends the run, the
    controller, commander, limiter and recorder respawn, values typed (duration_s:=0 a double)."""
    import os
    here = os.path.join(os.path.dirname(__file__), '..', 'launch')
    cfg = tmp_path / 'c.yaml'
    cfg.write_text('{}')
    specs, _ = load(os.path.join(here, 'paper.launch.yaml'),
                    {'duration_s': '0', 'record': 'true', 'config': str(cfg)})
    by = {s.executable: s for s in specs}
    assert by['pipe_plant'].on_exit == 'shutdown'
    assert by['pipe_plant'].params['duration_s'] == 0.0
    assert isinstance(by['pipe_plant'].params['duration_s'], float)
    assert by['pipe_plant'].params['min_temperature_subscribers'] == 2
    assert {e for e, s in by.items() if s.respawn} == {'ladrc_controller', 'frequency_commander',
                                                      'temperature_limiter', 'bag_recorder'}
    assert all(s.respawn_delay_s > 0 for s in specs if s.respawn)
    specs, _ = load(os.path.join(here, 'paper.launch.yaml'), {'config': str(cfg)})
    assert {s.executable: s for s in specs}['pipe_plant'].params['min_temperature_subscribers'] == 1
    specs, _ = load(os.path.join(here, 'whatif.launch.yaml'),
                    {'bag': str(tmp_path), 'config': str(cfg)})
    by = {s.executable: s for s in specs}
    assert by['bag_player'].on_exit == 'shutdown'
    assert by['bag_player'].params['topics'] == ['/pipe/temperature']
    assert by['bag_player'].params['min_subscribers'] == 1
    assert by['ladrc_controller'].params['applied_power_timeout_s'] == 0.5


def test_field_launch_file_runs_the_limiter_over_its_own_connection(tmp_path):
    """field.launch.yaml: the limiter in io modbus mode on the device's host and port
    (its own connection; the device enforces its lease), respawned; limiter:=false
    leaves it out and the device does not enforce the lease."""
    import os
    here = os.path.join(os.path.dirname(__file__), '..', 'launch')
    cfg = tmp_path / 'c.yaml'
    cfg.write_text('{}')
    base = {'config': str(cfg), 'limiter_config': str(cfg), 'port': '15999'}
    specs, _ = load(os.path.join(here, 'field.launch.yaml'), base)
    by = {s.executable: s for s in specs}
    lim = by['temperature_limiter']
    assert lim.params['io'] == 'modbus' and lim.params['port'] == 15999
    assert lim.params['host'] == '127.0.0.1' and lim.params['profile'] == 'generic'
    assert isinstance(lim.params['real_time_factor'], float)
    assert lim.respawn and lim.respawn_delay_s > 0
    dev = ' '.join(by['field_device'].args)
    assert '--limiter-lease on' in dev
    specs, _ = load(os.path.join(here, 'field.launch.yaml'), dict(base, limiter='false'))
    by = {s.executable: s for s in specs}
    assert 'temperature_limiter' not in by
    assert '--limiter-lease off' in ' '.join(by['field_device'].args)


def test_field_launch_file_runs_the_controller_in_real_time(tmp_path):
    """field.launch.yaml: the controller runs with time_mode realtime whatever the
    parameter file says (a field circuit runs on its sample clock: in lockstep mode the
    controller could take the commander's echo as the applied power before the
    converter's reports came, and start from it)."""
    import os
    here = os.path.join(os.path.dirname(__file__), '..', 'launch')
    cfg = tmp_path / 'c.yaml'
    cfg.write_text('{}')
    specs, _ = load(os.path.join(here, 'field.launch.yaml'),
                    {'config': str(cfg), 'limiter_config': str(cfg)})
    ctl = {s.executable: s for s in specs}['ladrc_controller']
    assert ctl.params['time_mode'] == 'realtime'
