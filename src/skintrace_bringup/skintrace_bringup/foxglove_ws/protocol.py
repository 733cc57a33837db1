"""The Foxglove WebSocket protocol (v1) as pure functions: frames, messages, parameters.

Wire format of ``foxglove.websocket.v1`` (the subprotocol Lichtblick and the
``@foxglove/ws-protocol`` client offer), which ``foxglove.sdk.v1`` (the one the
current Foxglove app and the foxglove-sdk servers speak) keeps unchanged for
everything served here: JSON text messages with an ``op`` field, and binary
messages that start with a one-byte opcode, integers little-endian.

Parameters are named the way the ROS 2 ``foxglove_bridge`` names them, so the
Foxglove Parameters panel reads the same: ``<fully qualified node>.<parameter>``
(``/ladrc_controller.setpoint_c``, ``/circuit_1/pipe_plant.real_time_factor``).
A parameter is ``(type, value)`` here, ``type`` one of the
``rcl_interfaces/msg/ParameterType`` constants below (the node module maps them
to and from ``rcl_interfaces/msg/ParameterValue``).

No rclpy, no I/O.
"""

import base64
import json
import math
import struct

#: Subprotocols accepted, in the server's order of preference (same wire format).
SUBPROTOCOLS = ('foxglove.websocket.v1', 'foxglove.sdk.v1')

# server -> client binary opcodes
OP_MESSAGE_DATA = 0x01
OP_TIME = 0x02
OP_SERVICE_CALL_RESPONSE = 0x03
# client -> server binary opcodes
OP_CLIENT_MESSAGE_DATA = 0x01
OP_SERVICE_CALL_REQUEST = 0x02

STATUS_INFO, STATUS_WARNING, STATUS_ERROR = 0, 1, 2

#: Close code of a normal closure (RFC 6455 7.4.1).
CLOSE_NORMAL = 1000

# rcl_interfaces/msg/ParameterType
NOT_SET, BOOL, INTEGER, DOUBLE, STRING, BYTE_ARRAY = 0, 1, 2, 3, 4, 5
BOOL_ARRAY, INTEGER_ARRAY, DOUBLE_ARRAY, STRING_ARRAY = 6, 7, 8, 9
#: The field of rcl_interfaces/msg/ParameterValue that holds each type.
VALUE_FIELDS = {BOOL: 'bool_value', INTEGER: 'integer_value', DOUBLE: 'double_value',
                STRING: 'string_value', BYTE_ARRAY: 'byte_array_value',
                BOOL_ARRAY: 'bool_array_value', INTEGER_ARRAY: 'integer_array_value',
                DOUBLE_ARRAY: 'double_array_value', STRING_ARRAY: 'string_array_value'}
ARRAY_TYPES = (BYTE_ARRAY, BOOL_ARRAY, INTEGER_ARRAY, DOUBLE_ARRAY, STRING_ARRAY)

_U32 = 0xFFFFFFFF
_U64 = 0xFFFFFFFFFFFFFFFF


class ProtocolError(ValueError):
    """A client message that does not follow the protocol (the reason is the text)."""


class ParameterInputError(ValueError):
    """A parameter value from a client that has no ROS 2 parameter type."""


# --- text messages ---------------------------------------------------------------------

def dumps(obj):
    """A server message as compact JSON text (no NaN: JSON has none)."""
    return json.dumps(obj, separators=(',', ':'), allow_nan=False)


def server_info(name, capabilities, supported_encodings=(), metadata=None, session_id=None):
    msg = {'op': 'serverInfo', 'name': str(name), 'capabilities': list(capabilities)}
    if supported_encodings:
        msg['supportedEncodings'] = list(supported_encodings)
    if metadata:
        msg['metadata'] = {str(k): str(v) for k, v in metadata.items()}
    if session_id is not None:
        msg['sessionId'] = str(session_id)
    return msg


def channel(channel_id, topic, encoding, schema_name, schema, schema_encoding=None):
    """One entry of an ``advertise`` message."""
    entry = {'id': int(channel_id), 'topic': topic, 'encoding': encoding,
             'schemaName': schema_name, 'schema': schema}
    if schema_encoding:
        entry['schemaEncoding'] = schema_encoding
    return entry


def advertise(channels):
    return {'op': 'advertise', 'channels': list(channels)}


def unadvertise(channel_ids):
    return {'op': 'unadvertise', 'channelIds': [int(i) for i in channel_ids]}


def status(level, message, status_id=None):
    msg = {'op': 'status', 'level': int(level), 'message': str(message)}
    if status_id is not None:
        msg['id'] = str(status_id)
    return msg


def parameter_values(parameters, request_id=None):
    """``parameters``: entries made by :func:`to_foxglove_parameter`."""
    msg = {'op': 'parameterValues', 'parameters': list(parameters)}
    if request_id is not None:
        msg['id'] = str(request_id)
    return msg


def service(service_id, name, service_type, request, response, encoding='cdr',
            schema_encoding='ros2msg'):
    """One entry of ``advertiseServices``; ``request``/``response`` are (schemaName, schema).

    Both the ``request``/``response`` objects and the older
    ``requestSchema``/``responseSchema`` strings are given, for old and new clients.
    """
    def part(pair):
        return {'encoding': encoding, 'schemaName': pair[0],
                'schemaEncoding': schema_encoding, 'schema': pair[1]}
    return {'id': int(service_id), 'name': name, 'type': service_type,
            'request': part(request), 'response': part(response),
            'requestSchema': request[1], 'responseSchema': response[1]}


def advertise_services(services):
    return {'op': 'advertiseServices', 'services': list(services)}


def service_call_failure(service_id, call_id, message):
    return {'op': 'serviceCallFailure', 'serviceId': int(service_id), 'callId': int(call_id),
            'message': str(message)}


# --- binary messages -------------------------------------------------------------------

def message_data(subscription_id, log_time_ns, payload):
    """Message Data: opcode 0x01, uint32 subscription id, uint64 log time [ns], payload."""
    return struct.pack('<BIQ', OP_MESSAGE_DATA, subscription_id & _U32,
                       max(0, int(log_time_ns)) & _U64) + bytes(payload)


def time_frame(timestamp_ns):
    """Time: opcode 0x02, uint64 server time [ns]."""
    return struct.pack('<BQ', OP_TIME, max(0, int(timestamp_ns)) & _U64)


def service_call_response(service_id, call_id, encoding, payload):
    enc = encoding.encode()
    return (struct.pack('<BIII', OP_SERVICE_CALL_RESPONSE, service_id, call_id, len(enc))
            + enc + bytes(payload))


def parse_service_call_request(data):
    """(service_id, call_id, encoding, payload) of a binary Service Call Request."""
    if len(data) < 13 or data[0] != OP_SERVICE_CALL_REQUEST:
        raise ProtocolError('service call request shorter than its 13-byte header')
    service_id, call_id, n = struct.unpack_from('<III', data, 1)
    if len(data) < 13 + n:
        raise ProtocolError('service call request: encoding longer than the message')
    try:
        encoding = bytes(data[13:13 + n]).decode()
    except UnicodeDecodeError as exc:
        raise ProtocolError(f'service call request: encoding is not UTF-8 ({exc})') from None
    return service_id, call_id, encoding, bytes(data[13 + n:])


def parse_client_text(text):
    """A client's JSON message as a dict with a string ``op``; ProtocolError otherwise."""
    try:
        msg = json.loads(text)
    except ValueError as exc:
        raise ProtocolError(f'not JSON ({exc})') from None
    if not isinstance(msg, dict) or not isinstance(msg.get('op'), str):
        raise ProtocolError('a JSON message must be an object with a string "op"')
    return msg


# --- CDR stamps ------------------------------------------------------------------------

def cdr_leading_stamp_ns(data):
    """Time [ns] in the first 8 bytes of a CDR message's body, or None.

    For a type whose first field is ``std_msgs/Header`` or
    ``builtin_interfaces/Time`` (int32 sec, uint32 nanosec right after the
    4-byte encapsulation header); the encapsulation says the byte order.
    None when too short or the time is negative.
    """
    if len(data) < 12:
        return None
    order = '<' if data[1] & 0x01 else '>'
    sec, nanosec = struct.unpack_from(order + 'iI', data, 4)
    if sec < 0:
        return None
    return sec * 1_000_000_000 + nanosec


# --- parameters ------------------------------------------------------------------------

def join_parameter_name(node, parameter):
    """``/ns/node`` + ``param`` -> ``/ns/node.param``."""
    return f'{node}.{parameter}'


def split_parameter_name(full_name, nodes):
    """(node, parameter) of ``full_name`` for the longest matching node of ``nodes``, or None.

    Parameter names may themselves hold dots and slashes
    (``qos_overrides./clock.subscription.depth``), so the node is matched as a
    prefix among the known nodes rather than split at a character.
    """
    best = None
    for node in nodes:
        if full_name.startswith(node + '.') and len(full_name) > len(node) + 1:
            if best is None or len(node) > len(best):
                best = node
    if best is None:
        return None
    return best, full_name[len(best) + 1:]


def to_foxglove_parameter(name, ptype, value):
    """A ROS 2 parameter as a ``parameterValues`` entry.

    Doubles carry ``type: float64`` (so 3.0 stays a double once JSON made it
    3), double arrays ``float64_array``, byte arrays ``byte_array`` with the
    value in base64; an unset parameter has no value. A non-finite double has
    no JSON number: its value is given as a string (``"nan"``, ``"inf"``).
    """
    entry = {'name': name}
    if ptype == NOT_SET:
        return entry
    if ptype == DOUBLE:
        entry['type'] = 'float64'
        value = float(value)
        entry['value'] = value if math.isfinite(value) else repr(value)
    elif ptype == DOUBLE_ARRAY:
        entry['type'] = 'float64_array'
        entry['value'] = [float(v) if math.isfinite(v) else repr(float(v)) for v in value]
    elif ptype == BYTE_ARRAY:
        entry['type'] = 'byte_array'
        raw = bytes(b if isinstance(b, int) else ord(b) for b in value)
        entry['value'] = base64.b64encode(raw).decode('ascii')
    elif ptype == BOOL:
        entry['value'] = bool(value)
    elif ptype == INTEGER:
        entry['value'] = int(value)
    elif ptype == STRING:
        entry['value'] = str(value)
    elif ptype == BOOL_ARRAY:
        entry['value'] = [bool(v) for v in value]
    elif ptype == INTEGER_ARRAY:
        entry['value'] = [int(v) for v in value]
    elif ptype == STRING_ARRAY:
        entry['value'] = [str(v) for v in value]
    else:
        raise ValueError(f'unknown ROS 2 parameter type {ptype!r}')
    return entry


def _number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def from_foxglove_parameter(entry, current_type=None):
    """(type, value) for a ROS 2 set request from a ``setParameters`` entry.

    The ``type`` hint (``float64``, ``float64_array``, ``byte_array``) wins;
    without one the JSON value decides, with the parameter's current type
    breaking the ties JSON leaves (an integer JSON number for a double
    parameter is a double; an integral number for an integer parameter an
    integer). Whether the value is acceptable is the node's decision, not
    this function's.

    Raises
    ------
    ParameterInputError
        No value (unsetting a parameter is not supported), or a value that has
        no ROS 2 parameter type (null, an object, a mixed list).
    """
    if not isinstance(entry, dict) or not isinstance(entry.get('name'), str):
        raise ParameterInputError('a parameter needs a string "name"')
    if 'value' not in entry or entry['value'] is None:
        raise ParameterInputError('no value given (unsetting a ROS 2 parameter is not supported)')
    value = entry['value']
    hint = entry.get('type')
    if hint == 'float64':
        if not _number(value):
            raise ParameterInputError(f'type float64 needs a number, got {value!r}')
        return DOUBLE, float(value)
    if hint == 'float64_array':
        if not isinstance(value, list) or not all(_number(v) for v in value):
            raise ParameterInputError(f'type float64_array needs a list of numbers, got {value!r}')
        return DOUBLE_ARRAY, [float(v) for v in value]
    if hint == 'byte_array':
        if not isinstance(value, str):
            raise ParameterInputError('type byte_array needs a base64 string')
        try:
            return BYTE_ARRAY, list(base64.b64decode(value, validate=True))
        except ValueError as exc:
            raise ParameterInputError(f'byte_array: not base64 ({exc})') from None
    if hint is not None:
        raise ParameterInputError(f'unknown parameter type hint {hint!r}')
    if isinstance(value, bool):
        return BOOL, value
    if isinstance(value, int):
        return (DOUBLE, float(value)) if current_type == DOUBLE else (INTEGER, value)
    if isinstance(value, float):
        if current_type == INTEGER and value.is_integer():
            return INTEGER, int(value)
        return DOUBLE, value
    if isinstance(value, str):
        return STRING, value
    if isinstance(value, list):
        if not value:
            return (current_type if current_type in ARRAY_TYPES else STRING_ARRAY), []
        if all(isinstance(v, bool) for v in value):
            return BOOL_ARRAY, list(value)
        if all(isinstance(v, int) and not isinstance(v, bool) for v in value):
            if current_type == DOUBLE_ARRAY:
                return DOUBLE_ARRAY, [float(v) for v in value]
            return INTEGER_ARRAY, list(value)
        if all(_number(v) for v in value):
            if current_type == INTEGER_ARRAY and all(float(v).is_integer() for v in value):
                return INTEGER_ARRAY, [int(v) for v in value]
            return DOUBLE_ARRAY, [float(v) for v in value]
        if all(isinstance(v, str) for v in value):
            return STRING_ARRAY, list(value)
        raise ParameterInputError(f'a list parameter must hold one type, got {value!r}')
    raise ParameterInputError(f'no ROS 2 parameter type for {value!r}')


def describe_value(ptype, value):
    """Short text of a parameter value for status messages."""
    if ptype == NOT_SET:
        return '(not set)'
    if ptype == STRING:
        return repr(value)
    if ptype in ARRAY_TYPES:
        return '[' + ', '.join(str(v) for v in value) + ']'
    return f'{value}'
