"""config/foxglove/skintrace_layout.json opens the circuit's panels.

The layout is the classic exported-layout JSON that both the Foxglove app
("Import from file") and Lichtblick read: ``configById`` plus a mosaic tree in
``layout``. Checked here: the tree and the configs match one to one, every
panel type is a built-in of both apps, every message path names a topic the
bridge serves by default and a field the installed message type has (the
rosidl classes are the oracle), the service is the one the bridge offers, and
the panels the issue asks for are there.
"""

import json
from pathlib import Path

import pytest

LAYOUT = Path(__file__).resolve().parents[3] / 'config' / 'foxglove' / 'skintrace_layout.json'
#: built-in panel types present in both the Foxglove app and Lichtblick
BUILTIN = {'Plot', 'StateTransitions', 'Indicator', 'CallService', 'Parameters',
           'DiagnosticSummary', 'RawMessages', 'RosOut', 'Gauge', 'Table'}
#: message type of each topic the layout may use (what the nodes publish)
TOPIC_TYPES = {
    '/pipe/temperature': 'sensor_msgs/msg/Temperature',
    '/pipe/state': 'skintrace_msgs/msg/PlantState',
    '/heating/power': 'skintrace_msgs/msg/HeatingPower',
    '/heating/frequency': 'skintrace_msgs/msg/FrequencyCommand',
    '/ladrc_controller/state': 'skintrace_msgs/msg/ControllerState',
}


@pytest.fixture(scope='module')
def layout():
    with open(LAYOUT, encoding='utf-8') as f:
        return json.load(f)


def leaves(node):
    if isinstance(node, str):
        return [node]
    return leaves(node['first']) + leaves(node['second'])


def message_paths(config):
    paths = [p['value'] for p in config.get('paths', [])]
    if 'path' in config:
        paths.append(config['path'])
    return paths


def test_tree_and_configs_match_and_types_are_builtin(layout):
    ids = leaves(layout['layout'])
    assert sorted(ids) == sorted(layout['configById'])
    for pid in ids:
        assert pid.split('!', 1)[0] in BUILTIN, pid


def test_every_message_path_is_a_served_topic_and_an_existing_field(layout):
    from skintrace_bringup.bag.decode import message_class
    from skintrace_bringup.foxglove_params import DEFAULT_TOPICS
    served = {t if t.startswith('/') else '/' + t for t in DEFAULT_TOPICS}
    n = 0
    for pid, config in layout['configById'].items():
        for path in message_paths(config):
            topic, _, field = path.partition('.')
            assert topic in served, f'{pid}: {topic} is not bridged by default'
            cls = message_class(TOPIC_TYPES[topic])
            for part in field.split('.'):
                fields = cls.get_fields_and_field_types()
                assert part in fields, f'{pid}: {TOPIC_TYPES[topic]} has no field {part!r}'
                sub = fields[part]
                cls = message_class(sub.replace('/', '/msg/', 1)) if '/' in sub else None
            n += 1
    assert n >= 12


def test_the_asked_for_panels_are_there(layout):
    from skintrace_bringup.foxglove_params import DEFAULT_SERVICES
    cfg = layout['configById']
    all_paths = {p for c in cfg.values() for p in message_paths(c)}
    for need in ('/pipe/temperature.temperature', '/ladrc_controller/state.setpoint_c',
                 '/heating/power.power_w', '/heating/frequency.frequency_hz',
                 '/ladrc_controller/state.mode', '/ladrc_controller/state.trip_over_temperature',
                 '/ladrc_controller/state.alarm_high_temperature'):
        assert need in all_paths, need
    types = [pid.split('!')[0] for pid in cfg]
    assert 'Parameters' in types
    (call,) = [c for pid, c in cfg.items() if pid.startswith('CallService!')]
    assert call['serviceName'].lstrip('/') in DEFAULT_SERVICES
    assert json.loads(call['requestPayload']) == {'reason': 'reset from the viewer'}
