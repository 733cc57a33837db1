"""The launch argument ``container`` of paper.launch.yaml (no ROS graph, milliseconds):
with container:=true the file starts one node_container process and nothing else, and
what that process builds (``node_container --launch ...``, read back by
:func:`skintrace_bringup.container.launch_entries`) is exactly the set of node command
lines the file starts as separate processes with the same arguments."""

import shlex

import pytest

from skintrace_bringup.container import launch_entries, spec_to_dict
from skintrace_bringup.launch_file import load, resolve_launch_path

ARGS = [{}, {'record': 'true', 'record_dir': '/tmp/x/bag', 'duration_s': '300.0'},
        {'mode': 'realtime', 'real_time_factor': '5.0', 'foxglove': 'true'}]


def _without_temp_params(entry):
    """An entry with each ``--params-file`` path replaced by that file's text (the
    reader writes inline parameters to a fresh temporary file per load)."""
    argv = list(entry['argv'])
    for i, a in enumerate(argv[:-1]):
        if a == '--params-file':
            with open(argv[i + 1], encoding='utf-8') as fh:
                argv[i + 1] = fh.read()
    return dict(entry, argv=argv)


@pytest.mark.parametrize('args', ARGS, ids=['default', 'record', 'realtime-foxglove'])
def test_container_true_builds_the_nodes_the_file_starts_as_processes(args):
    path = resolve_launch_path('paper.launch.yaml')
    processes, _ = load(path, dict(args))
    assert [s.executable for s in processes][:3] == ['pipe_plant', 'ladrc_controller',
                                                     'frequency_commander']
    assert all(s.executable != 'node_container' for s in processes)

    inside, _ = load(path, dict(args, container='true'))
    assert [(s.package, s.executable) for s in inside] == [('skintrace_bringup',
                                                            'node_container')]
    (spec,) = inside
    assert spec.on_exit == 'shutdown'
    argv = shlex.split(' '.join(spec.args))
    assert argv[0] == '--launch' and argv[1] == path
    items = [argv[i + 1] for i, a in enumerate(argv) if a == '--arg']
    built = launch_entries(argv[1], items)
    want = [spec_to_dict(s) for s in processes]
    assert [_without_temp_params(e) for e in built] == [_without_temp_params(e) for e in want]


def test_every_launch_argument_reaches_the_container():
    """A new launch argument of paper.launch.yaml must be passed on to node_container."""
    import yaml
    path = resolve_launch_path('paper.launch.yaml')
    with open(path, encoding='utf-8') as fh:
        declared = {a['arg']['name'] for a in yaml.safe_load(fh)['launch'] if 'arg' in a}
    (spec,) = load(path, {'container': 'true'})[0]
    argv = shlex.split(' '.join(spec.args))
    passed = {argv[i + 1].split(':=')[0] for i, a in enumerate(argv) if a == '--arg'}
    assert passed == declared - {'container'}
