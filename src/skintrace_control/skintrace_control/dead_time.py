"""Dead-time strategies of the LADRC: what the ESO observes and which input it is fed.

The paper's plant has d = 6 samples of dead time plus the hold (70 s) against
a 6.8 s time constant. Each way of handling it is a named type with one job:
given the measurement y(k) and the power applied over the last sample
u(k-1), say which measurement and which input the ESO's update uses.

:class:`DeadTimeHandling` names the strategies (its values are the strings of
the ``dead_time_handling`` parameter); :func:`make_strategy` builds the one a
:class:`~skintrace_control.ladrc_config.LadrcConfig` asks for:

:class:`NoDeadTimeHandling` (``'none'``)
    the ESO is fed u(k-1) and y(k), the paper's structure.
:class:`DelayedInput` (``'delayed_input'``)
    the ESO is fed the power applied d samples earlier, u(k-1-d), so that its
    model lines up in time with the measurement.
:class:`SmithPredictor` (``'smith'``)
    a delay-free copy of the plant model ``ym(k) = -a1 ym(k-1) + b1 u(k-1)``
    and the same copy delayed by d samples give the prediction
    ``yp(k) = y(k) + ym(k) - ym(k-d)``, which the ESO observes instead of y;
    an optional first-order filter (time constant Tf) on the model error
    ``y - ym(k-d)`` makes it a filtered Smith predictor.

Pure Python; the strategies hold their own delay lines and are reset with the
controller: filled as if ``u`` had been applied for ever, or, when the powers
applied over the earlier intervals are known (a restart beside a converter
that reports what it applied), from that history: a heater gap still on its
way through the dead time is then expected instead of taken for a disturbance.
"""

from collections import deque
from enum import Enum
import math


class DeadTimeHandling(str, Enum):
    """The names of the dead-time strategies (equal to their parameter strings)."""

    NONE = 'none'
    DELAYED_INPUT = 'delayed_input'
    SMITH = 'smith'

    @classmethod
    def parse(cls, value):
        """The member for ``value`` (a member or its string); ValueError naming the choices."""
        try:
            return cls(value)
        except ValueError:
            raise ValueError(f'dead_time_handling must be one of {DEAD_TIME_HANDLING}, '
                             f'got {value!r}') from None


#: The strategy names, in the order of :class:`DeadTimeHandling` (parameter choices).
DEAD_TIME_HANDLING = tuple(m.value for m in DeadTimeHandling)


class NoDeadTimeHandling:
    """The ESO sees y(k) and u(k-1): no dead-time handling (the paper's structure)."""

    handling = DeadTimeHandling.NONE

    def reset(self, measurement_c, applied_power_w, earlier_power_w=()):
        """Bumpless start at ``measurement_c`` [degC]; ``applied_power_w`` [W] was
        applied over the last interval, ``earlier_power_w`` [W] over the ones
        before it (oldest first; empty: ``applied_power_w`` for ever)."""

    def eso_start(self, measurement_c, applied_power_w):
        """(measurement [degC], input [W]) the ESO starts at equilibrium with, after reset."""
        return measurement_c, applied_power_w

    def eso_inputs(self, measurement_c, applied_power_w):
        """(measurement [degC], input [W]) for the ESO update of this sample."""
        return measurement_c, applied_power_w

    def next_eso_input(self, applied_power_w):
        """The input the ESO's next prediction will use, as far as it is known now [W]."""
        return applied_power_w


class DelayedInput(NoDeadTimeHandling):
    """The ESO is fed u(k-1-d): its model lines up in time with the measurement.

    Parameters
    ----------
    delay_samples : int >= 0
        Known dead time d [samples] (not counting the hold).
    """

    handling = DeadTimeHandling.DELAYED_INPUT

    def __init__(self, delay_samples):
        self.delay_samples = int(delay_samples)
        self._inputs = deque([0.0] * (self.delay_samples + 1), maxlen=self.delay_samples + 1)

    def reset(self, measurement_c, applied_power_w, earlier_power_w=()):
        d = self.delay_samples
        past = _padded(earlier_power_w, d + 1, applied_power_w)
        self._inputs = deque(past, maxlen=d + 1)   # [u(k-2-d) ... u(k-2)]

    def eso_start(self, measurement_c, applied_power_w):
        # the measurement now shows the input the next update feeds: u(k-1-d)
        return measurement_c, self.next_eso_input(applied_power_w)

    def eso_inputs(self, measurement_c, applied_power_w):
        inputs = self._inputs
        inputs.append(applied_power_w)          # now [u(k-1-d) ... u(k-1)]
        return measurement_c, inputs[0]

    def next_eso_input(self, applied_power_w):
        inputs = self._inputs
        return inputs[1] if len(inputs) > 1 else applied_power_w


class SmithPredictor(NoDeadTimeHandling):
    """The ESO observes ``ym(k) + (y(k) - ym(k-d))`` (optionally filtered model error).

    Parameters
    ----------
    model : DiscreteFOPDT
        Predictor model (a1, b1, d; its DC gain starts the model output).
    sample_period_s : float > 0
        Controller sample period h [s].
    predictor_filter_s : float >= 0
        Time constant Tf [s] of the low-pass on the model error; 0 = plain Smith.
    """

    handling = DeadTimeHandling.SMITH

    def __init__(self, model, sample_period_s, predictor_filter_s=0.0):
        self.model = model
        self.delay_samples = int(model.d)
        self._ma, self._mb = -model.a1, model.b1
        self._filter_pole = (math.exp(-sample_period_s / predictor_filter_s)
                             if predictor_filter_s > 0 else 0.0)
        self._ym = 0.0                                   # ym(k)
        n = max(self.delay_samples, 1)
        self._ym_hist = deque([0.0] * n, maxlen=n)       # ym(k-d) ... ym(k-1)
        self._err = 0.0                                  # (filtered) y - ym(k-d)

    def reset(self, measurement_c, applied_power_w, earlier_power_w=()):
        n = max(self.delay_samples, 1)
        earlier = [float(u) for u in earlier_power_w]
        if not earlier:
            self._ym = self.model.gain_k_per_w * applied_power_w
            self._ym_hist = deque([self._ym] * n, maxlen=n)
        else:
            # the model at rest with the oldest known power, then driven by the rest:
            # ym(k-1) and [ym(k-d) ... ym(k-1)] as if it had run through them
            ym = self.model.gain_k_per_w * earlier[0]
            hist = deque([ym] * n, maxlen=n)
            for u in earlier:
                ym = self._ma * ym + self._mb * u
                hist.append(ym)
            self._ym, self._ym_hist = ym, hist
        # the measurement already holds whatever the model does not explain
        self._err = measurement_c - (self._ym_hist[0] if self.delay_samples > 0 else self._ym)

    def eso_start(self, measurement_c, applied_power_w):
        # the ESO observes the prediction y + ym - ym(k-d): the part of the past
        # inputs still on its way through the dead time
        if self.delay_samples > 0:
            return measurement_c + self._ym - self._ym_hist[0], applied_power_w
        return measurement_c, applied_power_w

    def eso_inputs(self, measurement_c, applied_power_w):
        ym = self._ma * self._ym + self._mb * applied_power_w
        self._ym = ym
        if self.delay_samples > 0:
            hist = self._ym_hist
            ym_delayed = hist[0]
            hist.append(ym)
        else:
            ym_delayed = ym
        err = measurement_c - ym_delayed
        a = self._filter_pole
        if a > 0.0:
            err = a * self._err + (1.0 - a) * err
        self._err = err
        return ym + err, applied_power_w


def _padded(values, n, default):
    """The last ``n`` of ``values`` (floats), front-padded with the oldest (or ``default``)."""
    vals = [float(v) for v in values][-n:] if n > 0 else []
    fill = vals[0] if vals else float(default)
    return [fill] * (n - len(vals)) + vals


def make_strategy(config):
    """The strategy a :class:`~skintrace_control.ladrc_config.LadrcConfig` names."""
    handling = DeadTimeHandling.parse(config.dead_time_handling)
    if handling is DeadTimeHandling.DELAYED_INPUT:
        return DelayedInput(config.delay_samples)
    if handling is DeadTimeHandling.SMITH:
        return SmithPredictor(config.model, config.sample_period_s, config.predictor_filter_s)
    return NoDeadTimeHandling()


__all__ = ['DeadTimeHandling', 'DEAD_TIME_HANDLING', 'NoDeadTimeHandling', 'DelayedInput',
           'SmithPredictor', 'make_strategy']
