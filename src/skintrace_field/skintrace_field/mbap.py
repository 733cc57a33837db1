"""Modbus TCP framing and the register server's request handling, pure (no sockets).

The simulated field device serves its registers with this module; the fuzz tests
throw random bytes at it. Framing (MBAP header): transaction id (2 bytes),
protocol id (2, always 0), length (2: the bytes that follow, unit id
included), unit id (1), then the PDU (function code and data), all big-endian.

Functions served: 3 read holding registers, 4 read input registers, 6 write
single register, 16 write multiple registers, 23 read/write multiple registers.
Anything else is answered with exception 1 (illegal function); an address
outside the table or a register that may not be written, exception 2 (illegal
data address); a bad count or byte count, exception 3 (illegal data value).
A frame whose header is broken (protocol id not 0, length out of 2..254) makes
the stream unusable: :func:`split_frames` says so and the server closes the
connection, as Modbus TCP servers do.
"""

from dataclasses import dataclass, field
import struct

ILLEGAL_FUNCTION = 1
ILLEGAL_DATA_ADDRESS = 2
ILLEGAL_DATA_VALUE = 3
SERVER_DEVICE_FAILURE = 4
SERVER_DEVICE_BUSY = 6

MAX_READ = 125
MAX_WRITE = 123


class FramingError(ValueError):
    """The byte stream is not Modbus TCP: close the connection."""


@dataclass(frozen=True)
class Frame:
    transaction_id: int
    unit_id: int
    pdu: bytes


def split_frames(buffer):
    """``(frames, rest)``: the complete frames at the start of ``buffer`` and the bytes
    left over (an incomplete frame). Raises :class:`FramingError` on a broken header."""
    frames = []
    i = 0
    n = len(buffer)
    while n - i >= 7:
        tid, proto, length = struct.unpack_from('>HHH', buffer, i)
        if proto != 0:
            raise FramingError(f'protocol id {proto}, not 0 (Modbus)')
        if not 2 <= length <= 254:
            raise FramingError(f'MBAP length {length} outside 2..254')
        if n - i < 6 + length:
            break
        unit = buffer[i + 6]
        frames.append(Frame(tid, unit, bytes(buffer[i + 7:i + 6 + length])))
        i += 6 + length
    return frames, bytes(buffer[i:])


def build_frame(transaction_id, unit_id, pdu):
    """The bytes of one Modbus TCP frame."""
    return struct.pack('>HHHB', transaction_id & 0xFFFF, 0, len(pdu) + 1, unit_id & 0xFF) + pdu


def exception_pdu(function, code):
    """The exception response to ``function``."""
    return bytes([(function | 0x80) & 0xFF, code & 0xFF])


@dataclass
class RegisterStore:
    """The registers of a device: two tables of 16-bit words.

    Parameters
    ----------
    sizes : dict
        table -> number of registers (addresses 0..size-1 exist).
    writable : set
        Holding addresses a master may write.
    on_write : callable, optional
        ``on_write(address, words)`` after a write was stored.
    """

    sizes: dict
    writable: set = field(default_factory=set)
    on_write: object = None
    tables: dict = field(default_factory=dict)

    def __post_init__(self):
        for t, size in self.sizes.items():
            self.tables.setdefault(t, [0] * size)

    def get(self, table, address, count):
        return list(self.tables[table][address:address + count])

    def set(self, table, address, words):
        """Set words from the device side (no write checks)."""
        self.tables[table][address:address + len(words)] = [int(w) & 0xFFFF for w in words]

    def _read(self, table, address, count):
        if not 1 <= count <= MAX_READ:
            return None, ILLEGAL_DATA_VALUE
        if address + count > len(self.tables.get(table, ())):
            return None, ILLEGAL_DATA_ADDRESS
        return self.get(table, address, count), 0

    def _write(self, address, words):
        if any(a not in self.writable for a in range(address, address + len(words))):
            return ILLEGAL_DATA_ADDRESS
        self.set('holding', address, words)
        if self.on_write is not None:
            self.on_write(address, list(words))
        return 0

    def handle(self, pdu):
        """The response PDU to a request PDU (never raises)."""
        if not pdu:
            return exception_pdu(0, ILLEGAL_FUNCTION)
        fc = pdu[0]
        try:
            if fc in (3, 4):
                if len(pdu) != 5:
                    return exception_pdu(fc, ILLEGAL_DATA_VALUE)
                address, count = struct.unpack_from('>HH', pdu, 1)
                words, err = self._read('holding' if fc == 3 else 'input', address, count)
                if err:
                    return exception_pdu(fc, err)
                return bytes([fc, 2 * count]) + struct.pack(f'>{count}H', *words)
            if fc == 6:
                if len(pdu) != 5:
                    return exception_pdu(fc, ILLEGAL_DATA_VALUE)
                address, value = struct.unpack_from('>HH', pdu, 1)
                err = self._write(address, [value])
                return exception_pdu(fc, err) if err else bytes(pdu)
            if fc == 16:
                if len(pdu) < 6:
                    return exception_pdu(fc, ILLEGAL_DATA_VALUE)
                address, count, nbytes = struct.unpack_from('>HHB', pdu, 1)
                if not 1 <= count <= MAX_WRITE or nbytes != 2 * count or len(pdu) != 6 + nbytes:
                    return exception_pdu(fc, ILLEGAL_DATA_VALUE)
                words = list(struct.unpack_from(f'>{count}H', pdu, 6))
                err = self._write(address, words)
                return exception_pdu(fc, err) if err else bytes([fc]) + struct.pack(
                    '>HH', address, count)
            if fc == 23:
                if len(pdu) < 10:
                    return exception_pdu(fc, ILLEGAL_DATA_VALUE)
                r_addr, r_count, w_addr, w_count, nbytes = struct.unpack_from('>HHHHB', pdu, 1)
                if (not 1 <= w_count <= 121 or nbytes != 2 * w_count
                        or len(pdu) != 10 + nbytes or not 1 <= r_count <= MAX_READ):
                    return exception_pdu(fc, ILLEGAL_DATA_VALUE)
                err = self._write(w_addr, list(struct.unpack_from(f'>{w_count}H', pdu, 10)))
                if err:
                    return exception_pdu(fc, err)
                words, err = self._read('holding', r_addr, r_count)
                if err:
                    return exception_pdu(fc, err)
                return bytes([fc, 2 * r_count]) + struct.pack(f'>{r_count}H', *words)
        except struct.error:
            return exception_pdu(fc, ILLEGAL_DATA_VALUE)
        return exception_pdu(fc, ILLEGAL_FUNCTION)


def store_for_profile(profile, on_write=None):
    """A :class:`RegisterStore` sized for ``profile`` (every register it names, and the
    gaps between), with the holding registers the bridge and the limiter write made writable."""
    sizes = {'holding': 1, 'input': 1}
    for reg in profile.registers.values():
        sizes[reg.table] = max(sizes[reg.table], reg.address + reg.words)
    writable = set()
    for name in ('frequency_reference', 'control_word', 'keep_alive', 'limiter_enable'):
        reg = profile.register(name)
        if reg is not None and reg.table == 'holding':
            writable |= set(range(reg.address, reg.address + reg.words))
    return RegisterStore(sizes, writable, on_write)
