"""Pure parts of the Foxglove bridge: frames, parameter conversion, CDR stamps, schemas.

Oracles: the byte layouts of the protocol spec (foxglove/ws-protocol
docs/spec.md, "Binary messages"), rclpy's own CDR serializer for the stamp
offsets, rcl_interfaces' ParameterType constants, and rosbags' ``.msg`` parser
for the generated service schemas.
"""

import base64
import json
import struct

import pytest

from skintrace_bringup.foxglove_ws import protocol as fp
from skintrace_bringup.foxglove_ws.schemas import service_definitions
from skintrace_bringup.bag.schema import DELIMITER


def test_message_data_and_time_frames_follow_the_spec_layout():
    frame = fp.message_data(7, 130_000_000_005, b'\x00\x01payload')
    assert frame[0] == 0x01
    assert struct.unpack_from('<I', frame, 1)[0] == 7
    assert struct.unpack_from('<Q', frame, 5)[0] == 130_000_000_005
    assert frame[13:] == b'\x00\x01payload'
    t = fp.time_frame(2_000_000_000_123)
    assert len(t) == 9 and t[0] == 0x02
    assert struct.unpack_from('<Q', t, 1)[0] == 2_000_000_000_123


def test_service_call_request_and_response_round_trip():
    enc = b'cdr'
    req = struct.pack('<BIII', 0x02, 3, 99, len(enc)) + enc + b'\x00\x01\x00\x00abc'
    assert fp.parse_service_call_request(req) == (3, 99, 'cdr', b'\x00\x01\x00\x00abc')
    resp = fp.service_call_response(3, 99, 'cdr', b'xyz')
    assert resp[0] == 0x03
    sid, cid, n = struct.unpack_from('<III', resp, 1)
    assert (sid, cid, resp[13:13 + n], resp[13 + n:]) == (3, 99, b'cdr', b'xyz')
    with pytest.raises(fp.ProtocolError):
        fp.parse_service_call_request(req[:10])
    with pytest.raises(fp.ProtocolError):
        fp.parse_service_call_request(struct.pack('<BIII', 0x02, 3, 99, 50) + b'cdr')


def test_client_text_must_be_an_object_with_an_op():
    assert fp.parse_client_text('{"op": "subscribe", "subscriptions": []}')['op'] == 'subscribe'
    for bad in ('not json', '[1, 2]', '{"op": 3}', '{}'):
        with pytest.raises(fp.ProtocolError):
            fp.parse_client_text(bad)


def test_parameter_type_constants_are_rcl_interfaces():
    from rcl_interfaces.msg import ParameterType as T
    assert (fp.NOT_SET, fp.BOOL, fp.INTEGER, fp.DOUBLE, fp.STRING, fp.BYTE_ARRAY, fp.BOOL_ARRAY,
            fp.INTEGER_ARRAY, fp.DOUBLE_ARRAY, fp.STRING_ARRAY) == (
        T.PARAMETER_NOT_SET, T.PARAMETER_BOOL, T.PARAMETER_INTEGER, T.PARAMETER_DOUBLE,
        T.PARAMETER_STRING, T.PARAMETER_BYTE_ARRAY, T.PARAMETER_BOOL_ARRAY,
        T.PARAMETER_INTEGER_ARRAY, T.PARAMETER_DOUBLE_ARRAY, T.PARAMETER_STRING_ARRAY)
    from rcl_interfaces.msg import ParameterValue
    fields = ParameterValue.get_fields_and_field_types()
    assert set(fp.VALUE_FIELDS.values()) <= set(fields)


@pytest.mark.parametrize('ptype, value, expected', [
    (fp.DOUBLE, 3.0, {'value': 3.0, 'type': 'float64'}),
    (fp.INTEGER, 4, {'value': 4}),
    (fp.BOOL, True, {'value': True}),
    (fp.STRING, 'lockstep', {'value': 'lockstep'}),
    (fp.DOUBLE_ARRAY, [0.0, 1.5], {'value': [0.0, 1.5], 'type': 'float64_array'}),
    (fp.INTEGER_ARRAY, [1, 2], {'value': [1, 2]}),
    (fp.STRING_ARRAY, ['a'], {'value': ['a']}),
    (fp.BYTE_ARRAY, [65, 66], {'value': base64.b64encode(b'AB').decode(), 'type': 'byte_array'}),
    (fp.NOT_SET, None, {}),
])
def test_ros_parameters_become_foxglove_entries_and_come_back(ptype, value, expected):
    entry = fp.to_foxglove_parameter('/n.p', ptype, value)
    assert entry == {'name': '/n.p', **expected}
    json.dumps(entry, allow_nan=False)   # always valid JSON
    if ptype != fp.NOT_SET:
        # what a client sends back unchanged is the same ROS parameter again
        assert fp.from_foxglove_parameter(json.loads(json.dumps(entry)), ptype) == (ptype, value)


def test_json_numbers_take_the_parameters_current_type():
    # JSON (and JavaScript) write 60.0 as 60: a double parameter stays a double
    assert fp.from_foxglove_parameter({'name': 'x', 'value': 60}, fp.DOUBLE) == (fp.DOUBLE, 60.0)
    assert fp.from_foxglove_parameter({'name': 'x', 'value': 60}, None) == (fp.INTEGER, 60)
    assert fp.from_foxglove_parameter({'name': 'x', 'value': 3.0}, fp.INTEGER) == (fp.INTEGER, 3)
    assert fp.from_foxglove_parameter({'name': 'x', 'value': 3.5}, fp.INTEGER) == (fp.DOUBLE, 3.5)
    assert fp.from_foxglove_parameter({'name': 'x', 'value': [1, 2]}, fp.DOUBLE_ARRAY) == (
        fp.DOUBLE_ARRAY, [1.0, 2.0])
    assert fp.from_foxglove_parameter({'name': 'x', 'value': 60, 'type': 'float64'}) == (
        fp.DOUBLE, 60.0)
    assert fp.from_foxglove_parameter({'name': 'x', 'value': []}, fp.STRING_ARRAY) == (
        fp.STRING_ARRAY, [])


@pytest.mark.parametrize('entry', [
    {'name': 'x'}, {'name': 'x', 'value': None}, {'name': 'x', 'value': {'a': 1}},
    {'name': 'x', 'value': [1, 'a']}, {'name': 'x', 'value': 'abc', 'type': 'float64'},
    {'name': 'x', 'value': '***', 'type': 'byte_array'}, {'value': 1},
    {'name': 'x', 'value': 1, 'type': 'int128'},
])
def test_values_without_a_ros_type_are_refused_with_a_reason(entry):
    with pytest.raises(fp.ParameterInputError) as err:
        fp.from_foxglove_parameter(entry, fp.DOUBLE)
    assert str(err.value)


def test_non_finite_doubles_are_still_valid_json():
    entry = fp.to_foxglove_parameter('/n.p', fp.DOUBLE, float('nan'))
    assert entry['value'] == 'nan' and entry['type'] == 'float64'
    json.dumps(entry, allow_nan=False)


def test_parameter_names_split_at_the_longest_known_node():
    nodes = ['/ladrc_controller', '/circuit_1/pipe_plant', '/circuit_1/pipe_plant_2']
    assert fp.split_parameter_name('/ladrc_controller.setpoint_c', nodes) == (
        '/ladrc_controller', 'setpoint_c')
    assert fp.split_parameter_name(
        '/circuit_1/pipe_plant.qos_overrides./clock.publisher.depth', nodes) == (
        '/circuit_1/pipe_plant', 'qos_overrides./clock.publisher.depth')
    assert fp.split_parameter_name('/circuit_1/pipe_plant_2.mode', nodes) == (
        '/circuit_1/pipe_plant_2', 'mode')
    assert fp.split_parameter_name('/other.mode', nodes) is None
    assert fp.split_parameter_name('/ladrc_controller.', nodes) is None
    assert fp.join_parameter_name('/a/b', 'c.d') == '/a/b.c.d'


def test_leading_stamp_matches_rclpy_serialization():
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Temperature
    msg = Temperature()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 130, 5
    msg.header.frame_id = 'circuit'
    msg.temperature = 79.25
    assert fp.cdr_leading_stamp_ns(serialize_message(msg)) == 130_000_000_005
    clock = Clock()
    clock.clock.sec, clock.clock.nanosec = 4_000_000, 999_999_999
    assert fp.cdr_leading_stamp_ns(serialize_message(clock)) == 4_000_000_999_999_999
    # big-endian CDR (encapsulation 0x0000) is read in its own byte order
    assert fp.cdr_leading_stamp_ns(b'\x00\x00\x00\x00' + struct.pack('>iI', 12, 34)) == (
        12_000_000_034)
    assert fp.cdr_leading_stamp_ns(b'\x00\x01\x00\x00') is None
    assert fp.cdr_leading_stamp_ns(b'\x00\x01\x00\x00' + struct.pack('<iI', -1, 0)) is None


def _msg_types(text, root):
    """Every section of a ros2msg definition parsed by rosbags (an independent parser)."""
    from rosbags.typesys import get_types_from_msg
    parts = text.split(DELIMITER)
    types = dict(get_types_from_msg(parts[0], root))
    for part in parts[1:]:
        head, _, body = part.partition('\n')
        assert head.startswith('MSG: ')
        name = head[5:].strip()
        full = name if name.count('/') == 2 else name.replace('/', '/msg/')
        types.update(get_types_from_msg(body, full))
    return types


def test_reset_trip_service_schemas():
    (req_name, req), (resp_name, resp) = service_definitions('skintrace_msgs/srv/ResetTrip')
    assert req_name == 'skintrace_msgs/srv/ResetTrip_Request'
    assert resp_name == 'skintrace_msgs/srv/ResetTrip_Response'
    def fields(types, suffix):
        (entry,) = [v for k, v in types.items() if k.endswith(suffix)]
        return [f[0] for f in entry[1]]
    assert fields(_msg_types(req, req_name), '/ResetTrip_Request') == ['reason']
    assert fields(_msg_types(resp, resp_name), '/ResetTrip_Response') == ['success', 'message']


def test_nested_service_schemas_carry_each_dependency_once():
    (req_name, req), (resp_name, resp) = service_definitions('rcl_interfaces/srv/SetParameters')
    heads = [p.partition('\n')[0] for p in req.split(DELIMITER)[1:]]
    assert len(heads) == len(set(heads)), heads
    assert {'MSG: rcl_interfaces/Parameter', 'MSG: rcl_interfaces/ParameterValue'} <= set(heads)
    types = _msg_types(req, req_name)
    assert 'rcl_interfaces/msg/ParameterValue' in types
    types = _msg_types(resp, resp_name)
    assert 'rcl_interfaces/msg/SetParametersResult' in types


def test_a_missing_service_is_a_clear_error():
    from skintrace_bringup.foxglove_ws.schemas import SchemaNotFoundError
    with pytest.raises(SchemaNotFoundError, match='no .srv definition'):
        service_definitions('skintrace_msgs/srv/NoSuchService')
