"""The header stamp read from raw CDR bytes (bag_player pace_by header_stamp, bag info --stamp-lag)."""

import struct

import pytest

pytest.importorskip('rclpy')

from rclpy.serialization import serialize_message  # noqa: E402
from sensor_msgs.msg import Temperature  # noqa: E402
from skintrace_msgs.msg import HeatingPower  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402

from skintrace_bringup.bag.decode import has_header, header_stamp_ns  # noqa: E402


@pytest.mark.parametrize('sec,nanosec', [(0, 0), (130, 0), (2**31 - 1, 999_999_999),
                                         (-5, 250)])
def test_stamp_from_little_endian_cdr(sec, nanosec):
    msg = Temperature()
    msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
    msg.header.frame_id = 'pipe'
    msg.temperature = 79.5
    assert header_stamp_ns(serialize_message(msg)) == sec * 1_000_000_000 + nanosec


def test_stamp_from_big_endian_cdr():
    # encapsulation 0x0000 (CDR_BE), options, then int32 sec and uint32 nanosec
    data = b'\x00\x00\x00\x00' + struct.pack('>iI', 42, 7) + b'\x00' * 8
    assert header_stamp_ns(data) == 42_000_000_007


@pytest.mark.parametrize('data', [b'', b'\x00\x01\x00\x00\x01', b'\x00\x02\x00\x00' + b'\x00' * 8,
                                  b'\x07\x01\x00\x00' + b'\x00' * 8])
def test_bad_records_raise_value_error(data):
    with pytest.raises(ValueError):
        header_stamp_ns(data)


def test_which_types_have_a_header():
    assert has_header(Temperature) and has_header(HeatingPower)
    assert not has_header(Float64)
