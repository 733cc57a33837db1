"""Register values <-> engineering values, pure (struct only).

A register of a profile (:class:`skintrace_field.profile.Register`) is one or two
16-bit words; :func:`decode` turns the words read into an engineering value
``(raw - offset) / scale`` and says why when it cannot (wrong count, a word out
of 0..65535, a float32 NaN or infinity, a value outside the register's
``min``/``max``); :func:`encode` does the reverse and clamps to what the type can
carry (and says so). Neither ever raises on data from the wire.
"""

from dataclasses import dataclass
import math
import struct

_FORMATS = {'uint16': '>H', 'int16': '>h', 'uint32': '>I', 'int32': '>i', 'float32': '>f'}


def type_range(dtype):
    """(lowest, highest) raw value of ``dtype``."""
    return {'uint16': (0, 0xFFFF), 'int16': (-0x8000, 0x7FFF), 'uint32': (0, 0xFFFFFFFF),
            'int32': (-0x80000000, 0x7FFFFFFF),
            'float32': (-3.4028234663852886e38, 3.4028234663852886e38)}[dtype]


@dataclass(frozen=True)
class Reading:
    """A decoded register: ``value`` (NaN when ``error``), ``raw`` and the cause."""

    value: float
    raw: float = math.nan
    error: str = ''

    @property
    def ok(self):
        return not self.error


def words_to_raw(words, dtype, word_order='big'):
    """The raw number carried by ``words`` (a list of ints 0..65535); raises ValueError."""
    n = 2 if dtype in ('uint32', 'int32', 'float32') else 1
    if len(words) != n:
        raise ValueError(f'{dtype} needs {n} register(s), got {len(words)}')
    for w in words:
        if isinstance(w, bool) or not isinstance(w, int) or not 0 <= w <= 0xFFFF:
            raise ValueError(f'register word out of 0..65535: {w!r}')
    ws = list(words) if word_order == 'big' else list(reversed(words))
    data = b''.join(struct.pack('>H', w) for w in ws)
    return struct.unpack(_FORMATS[dtype], data)[0]


def raw_to_words(raw, dtype, word_order='big'):
    """The words carrying ``raw`` (already within the type's range)."""
    if dtype != 'float32':
        raw = int(raw)
    data = struct.pack(_FORMATS[dtype], raw)
    ws = [struct.unpack('>H', data[i:i + 2])[0] for i in range(0, len(data), 2)]
    return ws if word_order == 'big' else list(reversed(ws))


def decode(reg, words):
    """:class:`Reading` of register ``reg`` from the ``words`` read (never raises)."""
    try:
        raw = words_to_raw(list(words), reg.type, reg.word_order)
    except (ValueError, TypeError, struct.error) as exc:
        return Reading(math.nan, error=f'{reg.name}: {exc}')
    if isinstance(raw, float) and not math.isfinite(raw):
        return Reading(math.nan, raw, f'{reg.name}: not a number on the wire ({raw!r})')
    value = (raw - reg.offset) / reg.scale
    if reg.min is not None and value < reg.min:
        return Reading(math.nan, raw, f'{reg.name}: {value:g} {reg.unit} below the plausible '
                                      f'{reg.min:g} {reg.unit} (raw {raw:g})')
    if reg.max is not None and value > reg.max:
        return Reading(math.nan, raw, f'{reg.name}: {value:g} {reg.unit} above the plausible '
                                      f'{reg.max:g} {reg.unit} (raw {raw:g})')
    return Reading(float(value), raw)


def encode(reg, value):
    """``(words, clamped)``: the words for engineering ``value`` of ``reg``, rounded and
    clamped into the type's range (``clamped`` True when it had to). NaN raises
    ValueError (the caller decides what NaN means)."""
    v = float(value)
    if math.isnan(v):
        raise ValueError(f'{reg.name}: NaN cannot be written')
    raw = v * reg.scale + reg.offset
    lo, hi = type_range(reg.type)
    clamped = False
    if reg.type != 'float32':
        raw = round(raw) if math.isfinite(raw) else (hi if raw > 0 else lo)
    if raw < lo:
        raw, clamped = lo, True
    elif raw > hi:
        raw, clamped = hi, True
    return raw_to_words(raw, reg.type, reg.word_order), clamped


def span(registers):
    """(first address, count) covering ``registers`` (all of one table)."""
    first = min(r.address for r in registers)
    last = max(r.address + r.words for r in registers)
    return first, last - first


def slice_words(block, first, reg):
    """The words of ``reg`` out of ``block`` read from address ``first`` (may be short)."""
    i = reg.address - first
    return list(block[i:i + reg.words])


def bit(word, n):
    """Bit ``n`` of a 16-bit word (None for ``n`` None)."""
    if n is None:
        return None
    return bool((int(word) >> n) & 1)
