"""Temperature inputs: decoding with the module's status bits, and the vote, pure.

Each input is a register of the profile (``temperature``, ``temperature_2``,
``temperature_3``) and, when the profile has ``registers.temperature_status``,
``stride`` status bits per input (open circuit, short circuit, out of range).
A failed input is NaN with its cause (:func:`read_inputs`).

:func:`vote` joins one to three inputs into the one measurement:

- ``median``: the median of the valid inputs (two: their mean); one valid input
  of several carries on, with an alarm;
- ``2oo3``: two valid inputs that agree within ``band_k`` are needed; the
  value is the median of the valid inputs, and an input outside the band of
  the agreeing pair is left out (alarm); fewer than two: NaN;
- either mode raises the disagreement alarm when the valid inputs span more
  than ``band_k``.
"""

from dataclasses import dataclass
import math

from .codec import decode

VOTING = ('median', '2oo3')


@dataclass(frozen=True)
class InputReading:
    """One input: value [degC] (NaN when failed) and the cause."""

    value_c: float
    cause: str = ''

    @property
    def ok(self):
        return not self.cause and math.isfinite(self.value_c)


def read_inputs(profile, blocks):
    """The :class:`InputReading` of every temperature input.

    ``blocks``: name -> words of that register (None: the read failed; the cause
    then is ``blocks['_error']``)."""
    regs = profile.temperature_inputs()
    status_reg = profile.register('temperature_status')
    status_word = None
    status_cause = ''
    if status_reg is not None:
        words = blocks.get(status_reg.name)
        if words is None:
            status_cause = blocks.get('_error', 'status not read')
        else:
            r = decode(status_reg, words)
            if r.ok:
                status_word = int(r.raw)
            else:
                status_cause = r.error
    out = []
    for i, reg in enumerate(regs):
        words = blocks.get(reg.name)
        if words is None:
            out.append(InputReading(math.nan, blocks.get('_error', 'not read')))
            continue
        if status_cause:
            out.append(InputReading(math.nan, f'input {i + 1}: status unknown ({status_cause})'))
            continue
        if status_word is not None:
            bad = [name for name, b in sorted((profile.input_status_bits or {}).items())
                   if (status_word >> (i * profile.input_status_stride + b)) & 1]
            if bad:
                out.append(InputReading(math.nan, f'input {i + 1}: ' + ', '.join(
                    n.replace('_', ' ') for n in bad)))
                continue
        r = decode(reg, words)
        out.append(InputReading(r.value, f'input {i + 1}: {r.error}' if r.error else ''))
    return out


@dataclass(frozen=True)
class Vote:
    """The voted measurement [degC] (NaN: none), the inputs used, and the alarms."""

    value_c: float
    used: tuple
    alarms: tuple = ()
    disagreement: bool = False


def _median(xs):
    s = sorted(xs)
    n = len(s)
    return s[n // 2] if n % 2 else 0.5 * (s[n // 2 - 1] + s[n // 2])


def vote(readings, mode='median', band_k=2.0):
    """See the module doc; ``readings``: list of :class:`InputReading`."""
    if mode not in VOTING:
        raise ValueError(f'voting must be one of {", ".join(VOTING)}, got {mode!r}')
    alarms = [r.cause for r in readings if not r.ok and r.cause]
    valid = [(i, r.value_c) for i, r in enumerate(readings) if r.ok]
    n = len(readings)
    if not valid:
        return Vote(math.nan, (), tuple(alarms) or ('no valid input',))
    values = [v for _, v in valid]
    spread = max(values) - min(values)
    disagree = spread > band_k
    if disagree:
        alarms.append(f'inputs disagree by {spread:.2f} K (band {band_k:g} K)')
    if mode == '2oo3' and n >= 2:
        if len(valid) < 2:
            alarms.append(f'2oo3: only {len(valid)} valid input of {n}')
            return Vote(math.nan, (), tuple(alarms), disagree)
        if disagree:
            # the pair that agrees best; an input outside its band is left out
            pairs = sorted(((abs(a - b), i, j) for ii, (i, a) in enumerate(valid)
                            for (j, b) in valid[ii + 1:]))
            d, i, j = pairs[0]
            if d > band_k:
                alarms.append('2oo3: no two inputs agree')
                return Vote(math.nan, (), tuple(alarms), True)
            keep = [(k, v) for k, v in valid if abs(v - 0.5 * (dict(valid)[i] + dict(valid)[j]))
                    <= band_k]
            return Vote(_median([v for _, v in keep]), tuple(k for k, _ in keep),
                        tuple(alarms), True)
    if n > 1 and len(valid) == 1:
        alarms.append(f'one valid input of {n}')
    return Vote(_median(values), tuple(i for i, _ in valid), tuple(alarms), disagree)
