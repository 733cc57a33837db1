"""Modbus TCP framing and request handling of the device side, against frames built by
hand from the protocol's layout, and against pymodbus's own encoder."""

import struct

import pytest

from skintrace_field.mbap import (FramingError, ILLEGAL_DATA_ADDRESS, ILLEGAL_DATA_VALUE,
                                  ILLEGAL_FUNCTION, RegisterStore, build_frame, split_frames,
                                  store_for_profile)
from skintrace_field.profile import load_profile


def test_split_frames_and_partial_rest():
    f1 = build_frame(1, 1, bytes([3, 0, 0, 0, 2]))
    f2 = build_frame(2, 1, bytes([4, 0, 10, 0, 1]))
    frames, rest = split_frames(f1 + f2[:5])
    assert [f.transaction_id for f in frames] == [1] and rest == f2[:5]
    frames, rest = split_frames(rest + f2[5:])
    assert frames[0].pdu == bytes([4, 0, 10, 0, 1]) and rest == b''
    # the header by hand: tid 1, protocol 0, length 6, unit 1
    assert f1[:7] == bytes([0, 1, 0, 0, 0, 6, 1])


def test_broken_header_closes_the_stream():
    with pytest.raises(FramingError, match='protocol id 7'):
        split_frames(struct.pack('>HHHB', 1, 7, 6, 1) + b'\x03\x00\x00\x00\x01')
    with pytest.raises(FramingError, match='length 0'):
        split_frames(struct.pack('>HHHB', 1, 0, 0, 1))


def test_read_write_and_exceptions():
    s = RegisterStore({'holding': 4, 'input': 3}, writable={0, 1})
    s.set('input', 0, [11, 22, 33])
    assert s.handle(bytes([4, 0, 1, 0, 2])) == bytes([4, 4, 0, 22, 0, 33])
    assert s.handle(bytes([6, 0, 1, 0x12, 0x34])) == bytes([6, 0, 1, 0x12, 0x34])
    assert s.get('holding', 1, 1) == [0x1234]
    assert s.handle(bytes([16, 0, 0, 0, 2, 4, 0, 5, 0, 6])) == bytes([16, 0, 0, 0, 2])
    assert s.get('holding', 0, 2) == [5, 6]
    assert s.handle(bytes([6, 0, 3, 0, 1])) == bytes([0x86, ILLEGAL_DATA_ADDRESS])
    assert s.handle(bytes([3, 0, 3, 0, 2])) == bytes([0x83, ILLEGAL_DATA_ADDRESS])
    assert s.handle(bytes([3, 0, 0, 0, 0])) == bytes([0x83, ILLEGAL_DATA_VALUE])
    assert s.handle(bytes([3, 0, 0, 0, 126])) == bytes([0x83, ILLEGAL_DATA_VALUE])
    assert s.handle(bytes([16, 0, 0, 0, 2, 3, 0, 5, 0])) == bytes([0x90, ILLEGAL_DATA_VALUE])
    assert s.handle(bytes([1, 0, 0, 0, 1])) == bytes([0x81, ILLEGAL_FUNCTION])
    assert s.handle(b'') == bytes([0x80, ILLEGAL_FUNCTION])
    # 23: write 1 at 0, read 2 from 0
    assert s.handle(bytes([23, 0, 0, 0, 2, 0, 0, 0, 1, 2, 0, 9])) == bytes([23, 4, 0, 9, 0, 6])


def test_pymodbus_request_encoding_is_served():
    """pymodbus's own request PDUs (an outside encoder) are understood."""
    from pymodbus.pdu.register_message import (ReadHoldingRegistersRequest,
                                               WriteMultipleRegistersRequest)
    s = store_for_profile(load_profile('generic'))
    w = WriteMultipleRegistersRequest(address=0, registers=[1234, 3], dev_id=1)
    assert s.handle(bytes([w.function_code]) + w.encode()) == bytes([16, 0, 0, 0, 2])
    r = ReadHoldingRegistersRequest(address=0, count=3, dev_id=1)
    assert s.handle(bytes([r.function_code]) + r.encode()) == bytes([3, 6, 4, 0xD2, 0, 3, 0, 0])


def test_profile_store_writability():
    s = store_for_profile(load_profile('abb_drives'))
    assert s.handle(bytes([6, 0, 3, 0, 1]))[0] == 0x86     # the status word is read-only
    assert s.handle(bytes([6, 0, 1, 0x27, 0x10])) == bytes([6, 0, 1, 0x27, 0x10])
