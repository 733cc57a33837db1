"""The physical power nonlinearity ``P(f) = I^2 R_ac(f)`` at a fixed supply current."""

import math

import numpy as np
from scipy import optimize

from .circuit import HeatTracingCircuit
from .line_data import PHYSICAL_PRESET_CURRENT_A
from .nonlinearity import PowerNonlinearity
from .validation import require_nonnegative, require_positive


class PhysicalPower(PowerNonlinearity):
    """``P(f) = I^2 (R_pipe(f) + R_cable(f))`` at a fixed supply current.

    Parameters
    ----------
    current_a : float > 0
        Supply current, held constant by the converter [A rms]; default 100 A
        (the paper's FEM case).
    f_max_hz : float > 0
        Highest converter frequency [Hz].
    circuit : HeatTracingCircuit, optional
        The line; default the paper's pipe and cable (exact tube model for
        the wall, so that P is right from DC to f_max).

    Notes
    -----
    ``P(0)`` is the DC power ``I^2 R_dc`` (about 7.7 kW for the paper's line
    at 100 A), not 0: at a fixed current the line cannot be switched off by
    the frequency. In the thick-wall regime P grows like ``sqrt(f)``, not
    like ``f^2`` (docs/paper.md).

    Inverse rule: ``frequency_hz(P)`` for ``0 <= P <= P(0)`` returns 0 Hz, the
    frequency of least power (the inverse saturates at the bottom as it does
    at ``f_max`` on top); ``min_power_w`` tells where that begins. Above
    ``P(0)`` the unique root of ``P(f) = P`` is found by ``scipy.optimize.brentq``
    (P is checked to be strictly increasing on [0, f_max] at construction).
    Powers above ``max_power_w`` or below 0 raise ValueError (base class).

    Examples
    --------
    >>> nl = PhysicalPower(100.0, 300.0)
    >>> round(nl.power_w(200.0))
    24105
    """

    name = 'physical'

    def __init__(self, current_a=PHYSICAL_PRESET_CURRENT_A, f_max_hz=300.0, circuit=None):
        super().__init__(f_max_hz)
        self.current_a = require_positive('current_a', current_a)
        self.circuit = HeatTracingCircuit() if circuit is None else circuit
        if not isinstance(self.circuit, HeatTracingCircuit):
            raise ValueError('circuit must be a HeatTracingCircuit')
        if self.circuit.pipe_model != 'tube':
            raise ValueError("PhysicalPower needs pipe_model='tube' (valid down to DC)")
        grid = np.linspace(0.0, self.f_max_hz, 65)
        p = self._power(grid)
        if not np.all(np.diff(p) > 0):
            raise ValueError('P(f) is not strictly increasing on [0, f_max_hz]; no unique inverse')
        self.min_power_w = float(p[0])
        self._max_power_w = float(p[-1])

    @property
    def max_power_w(self):
        """Power at ``f_max_hz`` [W]."""
        return self._max_power_w

    def _power_scalar(self, f):
        return self.current_a ** 2 * self.circuit.resistance_ohm(float(f))

    def _power(self, f):
        f = np.asarray(f, dtype=float)
        out = np.array([self._power_scalar(x) for x in f.ravel()]).reshape(f.shape)
        return out

    def _inverse_scalar(self, p):
        if p <= self.min_power_w:
            return 0.0
        if p >= self._max_power_w:
            return self.f_max_hz
        return optimize.brentq(lambda f: self._power_scalar(f) - p, 0.0, self.f_max_hz,
                               xtol=1e-10, rtol=1e-13)

    def _inverse(self, p):
        p = np.asarray(p, dtype=float)
        return np.array([self._inverse_scalar(x) for x in p.ravel()]).reshape(p.shape)

    def current_for_power_a(self, power_w, frequency_hz):
        """Current that delivers ``power_w`` [W] at ``frequency_hz`` [Hz] on this line [A]."""
        p = require_nonnegative('power_w', power_w)
        return math.sqrt(p / self.circuit.resistance_ohm(frequency_hz))

    def describe(self):
        return {'type': self.name, 'current_a': self.current_a, 'f_max_hz': self.f_max_hz,
                'min_power_w': self.min_power_w, 'max_power_w': self.max_power_w,
                'circuit': self.circuit.describe()}



__all__ = ['PhysicalPower']
