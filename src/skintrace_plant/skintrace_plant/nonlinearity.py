"""Static power nonlinearity P = F(f) of the Hammerstein model, with its inverse.

Every model implements :class:`PowerNonlinearity`: ``power_w(f)`` on the domain
``0 <= f <= f_max_hz`` and ``frequency_hz(P)`` on ``0 <= P <= max_power_w``.
Inputs outside the domain (or NaN) raise ``ValueError`` naming the input; the
callers (commander, simulator) clip explicitly and say so.

The paper's model (Eqs. 16, 24, 28) is :class:`QuadraticPower`,
``P = k0 f^2`` with ``k0 = 0.67 W/Hz^2``. The physical ``I^2 R_ac(f)`` model
lives in :mod:`skintrace_plant.electromagnetics` and implements the same
interface.
"""

from abc import ABC, abstractmethod
import math

import numpy as np

from .validation import require_positive

#: k0 of the paper's identified nonlinearity, Eq. 28 [W/Hz^2].
PAPER_K0_W_PER_HZ2 = 0.67
#: The inverse gain the paper prints, F^-1(P) = 1.49 sqrt(P) [Hz/sqrt(W)].
#: It is the inverse of P = 0.45 f^2, not of k0 = 0.67 (docs/paper.md, C1).
PAPER_PRINTED_INVERSE_GAIN = 1.49


def _check_array(name, value, lo, hi):
    if type(value) is float or type(value) is int:
        # the per-sample scalar path: the same checks without numpy's per-call cost
        x = float(value)
        if not math.isfinite(x):
            raise ValueError(f'{name} must be finite, got {value!r}')
        if x < lo or x > hi:
            raise ValueError(f'{name} must lie in [{lo:g}, {hi:g}], got {value!r}')
        return np.float64(x)
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f'{name} must be finite, got {value!r}')
    if np.any(arr < lo) or np.any(arr > hi):
        raise ValueError(f'{name} must lie in [{lo:g}, {hi:g}], got {value!r}')
    return arr


class PowerNonlinearity(ABC):
    """Interface of a frequency-to-power map and its inverse.

    Parameters
    ----------
    f_max_hz : float > 0
        Highest supply frequency the converter delivers [Hz].
    """

    name = 'abstract'

    def __init__(self, f_max_hz):
        self.f_max_hz = require_positive('f_max_hz', f_max_hz)

    @property
    def max_power_w(self):
        """Power at ``f_max_hz`` [W]."""
        return float(self._power(np.asarray(self.f_max_hz)))

    def power_w(self, frequency_hz):
        """Heating power [W] at supply frequency ``frequency_hz`` [Hz] (scalar or array)."""
        f = _check_array('frequency_hz', frequency_hz, 0.0, self.f_max_hz)
        p = self._power(f)
        return float(p) if np.ndim(p) == 0 else p

    def frequency_hz(self, power_w):
        """Supply frequency [Hz] that delivers ``power_w`` [W] (scalar or array)."""
        p = _check_array('power_w', power_w, 0.0, self.max_power_w * (1 + 1e-12))
        f = np.minimum(self._inverse(p), self.f_max_hz)
        return float(f) if np.ndim(f) == 0 else f

    def clip_frequency_hz(self, frequency_hz):
        """Clip ``frequency_hz`` into [0, f_max_hz]; NaN raises. Returns (f, clipped)."""
        f = float(frequency_hz)
        if math.isnan(f):
            raise ValueError('frequency_hz must not be NaN')
        g = min(max(f, 0.0), self.f_max_hz)
        return g, g != f

    @abstractmethod
    def _power(self, f):
        """Power for an array of valid frequencies."""

    @abstractmethod
    def _inverse(self, p):
        """Frequency for an array of valid powers."""

    def describe(self):
        """Plain dict of the model parameters (for logs, JSON and YAML)."""
        return {'type': self.name, 'f_max_hz': self.f_max_hz}


class QuadraticPower(PowerNonlinearity):
    """The paper's nonlinearity ``P = k0 f^2`` on [0, f_max] (Eqs. 16, 24, 28).

    Parameters
    ----------
    k0_w_per_hz2 : float > 0
        Gain k0 [W/Hz^2]; the paper identifies 0.67.
    f_max_hz : float > 0
        Highest frequency [Hz].

    Examples
    --------
    >>> nl = QuadraticPower(0.67, 300.0)
    >>> round(nl.frequency_hz(26756.0), 1)
    199.8
    """

    name = 'quadratic'

    def __init__(self, k0_w_per_hz2=PAPER_K0_W_PER_HZ2, f_max_hz=300.0):
        super().__init__(f_max_hz)
        self.k0_w_per_hz2 = require_positive('k0_w_per_hz2', k0_w_per_hz2)

    @classmethod
    def from_inverse_gain(cls, gain_hz_per_sqrt_w, f_max_hz=300.0):
        """Model whose inverse is ``f = gain sqrt(P)``, i.e. ``k0 = 1 / gain^2``."""
        g = require_positive('gain_hz_per_sqrt_w', gain_hz_per_sqrt_w)
        return cls(1.0 / (g * g), f_max_hz)

    @property
    def inverse_gain(self):
        """The c in ``f = c sqrt(P)`` [Hz/sqrt(W)]; 1.2217 for k0 = 0.67."""
        return 1.0 / math.sqrt(self.k0_w_per_hz2)

    def _power(self, f):
        return self.k0_w_per_hz2 * f * f

    def _inverse(self, p):
        return np.sqrt(p / self.k0_w_per_hz2)

    def describe(self):
        return {'type': self.name, 'k0_w_per_hz2': self.k0_w_per_hz2, 'f_max_hz': self.f_max_hz}


class OffsetPowerLaw(PowerNonlinearity):
    """An identified static curve ``P = p0 + c f^alpha`` on [0, f_max].

    The parametric family commissioning fits to measured power when the square
    law does not fit (e.g. the ``physical`` preset's ``I^2 R_ac(f)``: a DC
    power at f = 0 and a growth slower than f^2). ``P = k0 f^2`` is the member
    ``p0 = 0, c = k0, alpha = 2``.

    Parameters
    ----------
    p0_w : float >= 0
        Power at f = 0 [W].
    c_w : float > 0
        Coefficient [W / Hz^alpha].
    alpha : float > 0
        Exponent [-].
    f_max_hz : float > 0
        Highest frequency [Hz].

    Notes
    -----
    The inverse saturates at 0 Hz for ``P <= p0`` (the least power the
    converter can deliver), as :class:`~skintrace_plant.electromagnetics.PhysicalPower` does.
    """

    name = 'offset_power_law'

    def __init__(self, p0_w, c_w, alpha, f_max_hz=300.0):
        super().__init__(f_max_hz)
        self.p0_w = float(p0_w)
        if not (math.isfinite(self.p0_w) and self.p0_w >= 0):
            raise ValueError(f'p0_w must be >= 0, got {p0_w!r}')
        self.c_w = require_positive('c_w', c_w)
        self.alpha = require_positive('alpha', alpha)
        self.min_power_w = self.p0_w

    def _power(self, f):
        return self.p0_w + self.c_w * np.power(f, self.alpha)

    def _inverse(self, p):
        return np.power(np.maximum(p - self.p0_w, 0.0) / self.c_w, 1.0 / self.alpha)

    def describe(self):
        return {'type': self.name, 'p0_w': self.p0_w, 'c_w': self.c_w, 'alpha': self.alpha,
                'f_max_hz': self.f_max_hz}
