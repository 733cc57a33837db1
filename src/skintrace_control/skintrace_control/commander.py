"""Power request -> supply frequency: the inverse nonlinearity, limits and soft start.

Per sample, :meth:`FrequencyCommander.command` does, in this order:

1. sanitise the request: NaN -> the heater is switched off at once
   (f = 0, like :meth:`~FrequencyCommander.zero`, reason ``'nan_request'``);
   a negative request -> 0 W (reason ``'negative_request'``); a request above
   the power at f_max -> f_max (reason ``'above_max'``);
2. invert the nonlinearity: ``inverse='model'`` uses the plant model's own
   inverse ``nonlinearity.frequency_hz(P)`` (1.2217 sqrt(P) for k0 = 0.67);
   ``inverse='paper_printed'`` uses the paper's printed ``f = 1.49 sqrt(P)``
   (docs/paper.md, C1: it is the inverse of 0.45 f^2, so it delivers about
   1.49 times the requested power);
3. clip into [0, f_max];
4. slew limit: ``|f(k) - f(k-1)| <= slew_rate_hz_per_s * h`` (soft start; it
   limits both directions; reason ``'slew'``).

``expected_power_w`` is always the true model's ``nonlinearity.power_w(f)`` of
the frequency sent, whichever inverse was used: it is what the controller must
be told was applied (``set_applied_power``).

:meth:`~FrequencyCommander.zero` (watchdog, trip, NaN) goes to f = 0 at once,
bypassing the slew limit: switching the heater off must never be slowed down.
"""

from dataclasses import dataclass
import math

from skintrace_plant.nonlinearity import PAPER_PRINTED_INVERSE_GAIN

INVERSES = ('model', 'paper_printed')


@dataclass(frozen=True)
class CommandOutput:
    """One frequency command.

    ``limited`` is True when the frequency sent differs from the exact inverse
    of the request (clip, slew, NaN, negative); ``reason`` says why ('' when not
    limited; several reasons are joined with '+').
    """

    frequency_hz: float
    expected_power_w: float
    requested_power_w: float
    limited: bool
    reason: str = ''


class FrequencyCommander:
    """Inverse nonlinearity with frequency limits and a slew limit.

    Parameters
    ----------
    nonlinearity : PowerNonlinearity
        The plant's P = F(f) (``PlantSimulator.nonlinearity`` or a preset's).
    slew_rate_hz_per_s : float > 0 or None
        Largest frequency change [Hz/s]; None for no slew limit.
    sample_period_s : float > 0
        Sample period h [s] (the slew step is ``slew * h`` per sample).
    inverse : {'model', 'paper_printed'}
        Which inverse turns power into frequency (module doc).
    """

    def __init__(self, nonlinearity, slew_rate_hz_per_s, sample_period_s, inverse='model'):
        if inverse not in INVERSES:
            raise ValueError(f'inverse must be one of {INVERSES}, got {inverse!r}')
        h = float(sample_period_s)
        if not (math.isfinite(h) and h > 0):
            raise ValueError(f'sample_period_s must be > 0, got {sample_period_s!r}')
        if slew_rate_hz_per_s is not None:
            s = float(slew_rate_hz_per_s)
            if not (math.isfinite(s) and s > 0):
                raise ValueError(f'slew_rate_hz_per_s must be > 0 or None, got {slew_rate_hz_per_s!r}')
            self._slew_step = s * h
        else:
            self._slew_step = None
        self.nonlinearity = nonlinearity
        self.slew_rate_hz_per_s = slew_rate_hz_per_s
        self.sample_period_s = h
        self.inverse = inverse
        self.f_max_hz = float(nonlinearity.f_max_hz)
        self.max_power_w = float(nonlinearity.max_power_w)
        self._f = 0.0

    @property
    def frequency_hz(self):
        """The last frequency sent [Hz]."""
        return self._f

    def reset(self, frequency_hz=0.0):
        """Set the frequency the slew limit starts from (the converter's present one)."""
        f = float(frequency_hz)
        if not math.isfinite(f) or f < 0 or f > self.f_max_hz:
            raise ValueError(f'frequency_hz must lie in [0, {self.f_max_hz:g}], got {frequency_hz!r}')
        self._f = f

    def _invert(self, p):
        if self.inverse == 'model':
            return float(self.nonlinearity.frequency_hz(p))
        return PAPER_PRINTED_INVERSE_GAIN * math.sqrt(p)

    def command(self, power_w):
        """Frequency for a power request ``power_w`` [W]; never raises on a number."""
        try:
            req = float(power_w)
        except (TypeError, ValueError):
            req = math.nan
        if math.isnan(req):
            out = self.zero()
            return CommandOutput(out.frequency_hz, out.expected_power_w, req, True, 'nan_request')
        reasons = []
        p = req
        if p < 0.0:
            p = 0.0
            reasons.append('negative_request')
        elif p > self.max_power_w:
            p = self.max_power_w
            reasons.append('above_max')
        f = self._invert(p)
        if f > self.f_max_hz:
            f = self.f_max_hz
            if 'above_max' not in reasons:
                reasons.append('above_max')
        if self._slew_step is not None:
            lo, hi = self._f - self._slew_step, self._f + self._slew_step
            if f > hi or f < lo:
                f = min(max(f, lo), hi)
                reasons.append('slew')
        f = min(max(f, 0.0), self.f_max_hz)
        self._f = f
        return CommandOutput(f, float(self.nonlinearity.power_w(f)), req, bool(reasons),
                             '+'.join(reasons))

    def zero(self):
        """Heater off now: f = 0, bypassing the slew limit (watchdog / trip)."""
        self._f = 0.0
        return CommandOutput(0.0, float(self.nonlinearity.power_w(0.0)), 0.0, True, 'zero')


__all__ = ['FrequencyCommander', 'CommandOutput', 'INVERSES']
