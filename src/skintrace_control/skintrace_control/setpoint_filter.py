"""Setpoint prefilter: the reference path of a two-degree-of-freedom controller.

A step of the setpoint is shaped before the control law sees it, so that the
reference response and the feedback (disturbance rejection, robustness to
model error) can be tuned apart. The filter is a lead-lag of unity DC gain::

    F(s) = (lead T s + 1) / (T s + 1)

discretised as ``x(k) = a x(k-1) + (1 - a) r(k)`` with ``a = exp(-h / T)``
and ``r_f(k) = lead r(k) + (1 - lead) x(k)``: ``lead = 1`` or ``T = 0`` is no
filter (``r_f = r``), ``lead < 1`` softens a step (a lag: the law sees a
fraction ``lead + (1 - lead)(1 - a)`` of it at once, the rest over T),
``lead > 1`` sharpens it.

Pure Python; units: temperatures in degC, ``filter_s`` (T) in s.
"""

import math


class SetpointFilter:
    """The lead-lag prefilter of the module doc.

    Parameters
    ----------
    lead : float > 0
        Share of a setpoint step passed at once [-] (1: no filter).
    filter_s : float >= 0
        Time constant T of the filter [s] (0: no filter).
    sample_period_s : float > 0
        Sample period h [s].
    """

    def __init__(self, lead, filter_s, sample_period_s):
        self.set_parameters(lead, filter_s, sample_period_s)
        self._x = None

    def set_parameters(self, lead, filter_s, sample_period_s):
        """New lead and T (the state is kept: at steady state the output does not move)."""
        self.lead = float(lead)
        self.filter_s = float(filter_s)
        self._a = math.exp(-sample_period_s / self.filter_s) if self.filter_s > 0 else 0.0
        self._active = self.filter_s > 0 and self.lead != 1.0

    @property
    def active(self):
        """True when the filter changes the setpoint (lead != 1 and T > 0)."""
        return self._active

    def reset(self, start_c):
        """Start the filter state at ``start_c`` [degC]: a setpoint away from it is a step."""
        self._x = float(start_c)

    def filter(self, setpoint_c):
        """r_f(k) for the setpoint r(k) [degC] (the state starts at r if never reset)."""
        r = float(setpoint_c)
        if not self._active:
            self._x = r
            return r
        if self._x is None:
            self._x = r
        a = self._a
        self._x = a * self._x + (1.0 - a) * r
        return self.lead * r + (1.0 - self.lead) * self._x


__all__ = ['SetpointFilter']
