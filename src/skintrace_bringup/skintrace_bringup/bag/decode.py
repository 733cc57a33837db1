"""Decode the CDR bytes of a bag and flatten messages to numeric columns.

``deserialize(type_name, data)`` uses rclpy's typesupport when the type's Python
package is importable (the ROS environment of this project); otherwise it falls
back to rosbags with the definition stored in the bag's schema
(``schema_text``), so a bag can be read where its message packages are not
installed.

``flatten(msg)`` turns a message into ``{column: number}``: numbers and bools
(as 0/1) by dotted field path (``header.stamp``, ``observer_states[0]``);
``builtin_interfaces`` Time/Duration become one float in seconds; strings and
other non-numeric fields are left out.
"""

import importlib
import math
import numbers
import struct

from skintrace_infra.stamps import ns_to_seconds, sec_nanosec_to_ns, time_to_ns

_rclpy_classes = {}
_rosbags_stores = {}


def message_class(type_name):
    """The rclpy message class of ``pkg/msg/Type``, or None when not importable."""
    if type_name in _rclpy_classes:
        return _rclpy_classes[type_name]
    cls = None
    parts = type_name.split('/')
    if len(parts) == 3:
        try:
            cls = getattr(importlib.import_module(f'{parts[0]}.{parts[1]}'), parts[2], None)
        except Exception:  # noqa: BLE001 - missing or broken package: fall back
            cls = None
    _rclpy_classes[type_name] = cls
    return cls


def deserialize(type_name, data, schema_text=None):
    """CDR bytes -> message object. ValueError when the bytes do not decode."""
    cls = message_class(type_name)
    if cls is not None:
        from rclpy.serialization import deserialize_message
        try:
            return deserialize_message(bytes(data), cls)
        except Exception as exc:  # noqa: BLE001 - malformed bytes
            raise ValueError(f'cannot deserialize {type_name}: {exc}') from None
    if not schema_text:
        raise ValueError(f'type {type_name} is not installed and the bag has no definition')
    store = _rosbags_store(type_name, schema_text)
    try:
        return store.deserialize_cdr(bytes(data), type_name)
    except Exception as exc:  # noqa: BLE001
        raise ValueError(f'cannot deserialize {type_name}: {exc}') from None


def _rosbags_store(type_name, schema_text):
    key = (type_name, schema_text)
    store = _rosbags_stores.get(key)
    if store is None:
        from rosbags.typesys import Stores, get_types_from_msg, get_typestore
        store = get_typestore(Stores.EMPTY)
        store.register(get_types_from_msg(schema_text, type_name))
        _rosbags_stores[key] = store
    return store


def _fields(msg):
    if hasattr(msg, 'get_fields_and_field_types'):
        return list(msg.get_fields_and_field_types())
    fields = getattr(msg, '__dataclass_fields__', None)
    if fields is not None:
        return [f for f in fields if f != '__msgtype__']
    return None


def _type_name(msg):
    name = getattr(msg, '__msgtype__', None)
    if name:
        return name
    cls = type(msg)
    module = cls.__module__.split('.')
    if len(module) >= 2:
        return f'{module[0]}/{module[1].lstrip("_")}/{cls.__name__}'
    return cls.__name__


def flatten(msg, prefix=''):
    """Numeric leaves of a message as an ordered ``{dotted_name: float|int}``."""
    out = {}
    _flatten_into(msg, prefix, out)
    return out


def _flatten_into(value, name, out):
    if isinstance(value, bool):
        out[name] = int(value)
        return
    if isinstance(value, numbers.Number):
        out[name] = float(value) if isinstance(value, float) else value
        return
    if hasattr(value, 'dtype') and getattr(value, 'shape', None) == ():  # numpy scalar
        _flatten_into(value.item(), name, out)
        return
    if isinstance(value, (str, bytes)):
        return
    fields = _fields(value)
    if fields is not None:
        if _type_name(value) in ('builtin_interfaces/msg/Time',
                                 'builtin_interfaces/msg/Duration'):
            out[name] = ns_to_seconds(time_to_ns(value))
            return
        for f in fields:
            _flatten_into(getattr(value, f), f'{name}.{f}' if name else f, out)
        return
    try:
        items = list(value)
    except TypeError:
        return
    for i, item in enumerate(items):
        _flatten_into(item, f'{name}[{i}]', out)


def to_float(value):
    """A flattened value as a float (NaN for missing)."""
    if value is None:
        return math.nan
    return float(value)


def has_header(cls):
    """True when a message class starts with a std_msgs/Header field ``header``."""
    fields = list(cls.get_fields_and_field_types().items())
    return bool(fields) and fields[0] == ('header', 'std_msgs/Header')


def header_stamp_ns(cdr):
    """header.stamp [ns] of a CDR-serialized message that starts with a std_msgs/Header.

    The 4-byte encapsulation header says the byte order (0x0001 little endian,
    0x0000 big endian); builtin_interfaces/Time (int32 sec, uint32 nanosec)
    follows at once. Raises ValueError for a record too short or of another
    encapsulation.
    """
    data = bytes(cdr)
    if len(data) < 12:
        raise ValueError(f'CDR record of {len(data)} bytes has no header stamp')
    kind = data[1]
    if data[0] != 0 or kind not in (0, 1):
        raise ValueError(f'unsupported CDR encapsulation 0x{data[0]:02x}{kind:02x}')
    sec, nanosec = struct.unpack_from('<iI' if kind == 1 else '>iI', data, 4)
    return sec_nanosec_to_ns(sec, nanosec)
