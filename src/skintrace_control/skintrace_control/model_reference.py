"""Model-based reference path of a two-degree-of-freedom controller: a planned
trajectory, its nominal power, and a check of the plan against the first response.

The feedback controller (the LADRC, or the searched PID in the comparison)
acts on the *deviation* from a plan computed from the identified model
``y(k+1) = a y(k) + b u(k-d)`` (``a = -a1``, power in W, rise in K):

- a reference filter, two first-order lags (time constants ``tau1_s`` and
  ``tau2_s``, unity DC gain) driven by the setpoint, gives the desired path
  ``rho(k)`` (a rise over the level at the last reset, in K);
- the feedforward power is the one-step inverse of the plan model
  ``y(k+1) = a y(k) + b (g0 u(k-d') + g1 u(k-d'-1))``, ``d' = d + s`` (taps g0, g1
  and delay shift s; at first 1, 0 and 0, the identified model)::

      u_ff(k) = (rho(k+1) - a ym(k + d') - g1 b u_ff(k-1)) / (g0 b)

  clipped to what the converter can add (``[power_min_w, power_max_w]`` minus
  the power at the reset) and, with ``peak_ratio``, to a band around the power
  that holds the target (a deadbeat inverse of a slow pipe with power to spare
  is a pulse train, whose effect on the true pipe depends on dynamics within a
  sample that the model does not hold), where ``ym(k + d')`` is the plan model's output d'
  samples ahead, already fixed by the feedforward applied so far; the model's
  own response to ``u_ff`` is the planned trajectory ``ym(k)``, which equals
  ``rho(k - d')`` when nothing is clipped;
- the feedback then sees ``y - ym`` and adds its power to ``u_ff``: with a
  correct model the step follows the plan and the feedback only meets model
  error and disturbances (:class:`~skintrace_control.ladrc.Ladrc` with
  ``reference_tau1_s > 0``).

The check (``check_samples`` m > 0): the first response to a step cannot be
planned for a plant that is x1.25 or one sample faster than identified without
either overshooting it or being slow on the nominal one (no causal controller
settles before 2 floors while the x1.25 / d + 1 plant stays within 10 %,
:mod:`skintrace_control.settling_bound`), so the plan first aims at
``partial_fraction`` of the step; ``d + 1 + m`` samples after the step (when
m + 1 samples of the response are in, one more or less for d -+ 1) the
measured rise is fitted by least squares, ``y(j) = c + g0 p_s(j) + g1 p_s+1(j)``
(and with g1 = 0), where ``p_s`` is the unit-gain response of the identified
model with delay ``d + s`` (s = -1, 0, 1) to the power applied since the step:
a plant slower or faster by one sample, or by a fraction of one (an input
filter such as D(z) = 1 + 0.5 z^-1, which the first-order model lumps into
b1), with another gain. The best fit with ``-0.5 g0 <= g1 <= 0.9 g0`` (an
invertible plan) becomes the plan model (its gain g0 + g1 clamped to [0.5, 2]),
the model's trajectory is recomputed for it (the feedback sees the deviation
from what *this* plant was expected to do with the power it got), and the plan
aims at the whole step; when the fit needs a second tap above 0.15 of the
first (``SECOND_TAP_SLOW``: a pipe whose shape the model does not hold), the rest
of the plan runs with lags of at least one sample, and the plan model's pole is
fitted too (the shape check): on such a pipe the identified pole is a compromise
between the pipe's pole and its input filter, and the two-tap fit over it reads the
early response's gain (up to a tenth above the static one on the D(z) plants), so a
plan holding with it stalls short of the target and the feedback removes the rest
only at the pipe's pace. The shape check fits ``y(j+1) - c = a' (y(j) - c) +
beta0 u(j - d') + beta1 u(j - d' - 1)`` over the window (c: the mean of the d' + 1
samples before the response, the rest level), which a first-order pipe behind a
two-tap input filter meets exactly; it needs at least 3 rows with input (``d' <=
d + m - 2``: not for a fit at d + 1 with m = 2) and a result with ``0 <= a' < 1``
and taps the plan can invert. Its static gain ``(beta0 + beta1) / (1 - a')`` over the identified
one is kept between 1 (the commissioning's static gain, from a long experiment) and
the two-tap fit's gain (the short window's reading, which moves from the identified
gain in the direction of a true gain change and beyond it in the direction of the
early response): with the pole near 1 its sensitivity to noise is ``1 / (1 - a')``.
When it is moved into that range, ``a'`` and ``beta0`` are fitted again with the
static gain held (``beta1`` follows from it). The plan model becomes pole ``a'``, taps
``beta0, beta1`` (over ``b' = K (1 - a')``, K the identified static gain: the hold
power is the identified model's). Once per step; the estimate stays until the next
step's check or reset.

Pure Python; temperatures in degC, power in W, time in s.
"""

from collections import deque
import math
from operator import mul

#: gain factors the check may conclude (a disconnected sensor is not a gain)
GAIN_RANGE = (0.5, 2.0)
#: a check that fits a second tap above this share of the first (a pipe of another shape
#: than the first-order model's: an input filter, a fractional delay) finishes the plan
#: with lags of at least one sample each. The plan's inverse uses the identified pole, which
#: is a compromise on such a pipe, and a fast re-plan then wobbles: the slower lags remove
#: the dips of the D(z) plants, and plants without one are unchanged (their fits have no
#: second tap; docs/commissioning.md, "Design choices inside the model reference")
SECOND_TAP_SLOW = 0.15
#: the second tap may lie between -0.5 and 0.9 times the first (the plan inverts the
#: input filter g0 + g1 z^-1: its zero -g1/g0 must lie inside the unit circle)
TAP_RATIO = (0.5, 0.9)
#: the shape check's fit needs this many rows with input (three coefficients)
SHAPE_ROWS = 3


def least_squares(columns, y):
    """Least-squares coefficients c minimising ``sum_j (y[j] - sum_i c[i] columns[i][j])^2``.

    For the check's few columns and samples (2-3 columns, d + 2 + m rows): the normal
    equations, solved by Gaussian elimination, in pure Python (a
    tenth of numpy's ``lstsq`` call overhead at this size, which was a third of the
    commissioning search's time). A near-singular system (a pivot below 1e-9 of the
    largest diagonal entry: collinear columns) is solved by ``numpy.linalg.lstsq``
    (SVD, minimum norm), which is what every system was solved with before.

    Parameters
    ----------
    columns : sequence of sequences of float
        The regressors, one sequence of len(y) values per coefficient.
    y : sequence of float
        The data.

    Returns
    -------
    list of float
        One coefficient per column.
    """
    m = len(columns)
    g = [[0.0] * (m + 1) for _ in range(m)]
    for i in range(m):
        ci = columns[i]
        for j in range(i, m):
            g[i][j] = g[j][i] = sum(map(mul, ci, columns[j]))
        g[i][m] = sum(map(mul, ci, y))
    scale = max(g[i][i] for i in range(m))
    ok = scale > 0.0
    # the Gram matrix is symmetric positive semi-definite: elimination in order (no
    # pivoting) is stable, and a small pivot is a (near) collinear column
    for k in range(m):
        gk = g[k]
        if not ok or gk[k] <= 1e-9 * scale:
            ok = False
            break
        for i in range(k + 1, m):
            gi = g[i]
            f = gi[k] / gk[k]
            for j in range(k, m + 1):
                gi[j] -= f * gk[j]
    if ok:
        c = [0.0] * m
        for k in range(m - 1, -1, -1):
            gk = g[k]
            c[k] = (gk[m] - sum(gk[j] * c[j] for j in range(k + 1, m))) / gk[k]
        return c
    import numpy as np
    coef, *_ = np.linalg.lstsq(np.column_stack(columns), np.asarray(y, dtype=float), rcond=None)
    return [float(v) for v in coef]


class ModelReference:
    """The plan of the module doc.

    Parameters
    ----------
    model : DiscreteFOPDT
        Identified linear part (a1, b1 [K/W], d [samples]).
    tau1_s, tau2_s : float > 0
        Time constants of the reference filter [s].
    partial_fraction : float in (0, 1]
        Share of a step the plan aims at until the check [-] (1 with m = 0).
    check_samples : int >= 0
        m of the module doc [samples]; 0: no check (the plan model stays the model).
    power_min_w, power_max_w : float
        What the converter can deliver [W].
    peak_ratio : float >= 1, or 0
        The feedforward stays within ``(peak_ratio - 1) |hold|`` of ``hold``, the power
        (over the reset's) that holds the target on the identified model: [0, 2 hold]
        for 2 and a rise [-]; 0: only the converter's limits.
    ambient_c : float or None
        The pipe's rest temperature without heating on the identified model [degC].
        Given, a fresh start (:meth:`reset` with ``fresh``) plans from the power that
        holds the start temperature on the model, ``(level - ambient) / K``, instead of
        taking the power applied at the reset for it: a converter whose floor is above
        0 W (the `physical` pipe: 7.67 kW at 0 Hz) reports that floor at a cold start,
        which never heated the pipe. None: the reset's power holds the start.
    """

    def __init__(self, model, tau1_s, tau2_s, partial_fraction=1.0, check_samples=0,
                 power_min_w=0.0, power_max_w=math.inf, peak_ratio=0.0, ambient_c=None):
        h = float(model.sample_period_s)
        # the identified model; the plan model's pole and b (the shape check may replace
        # them, with the same static gain) start there at every reset
        self._a_id = -float(model.a1)
        self._b_id = float(model.b1)
        self._a, self._b = self._a_id, self._b_id
        self.delay_samples = int(model.d)
        self._p1 = math.exp(-h / float(tau1_s))
        self._p2 = math.exp(-h / float(tau2_s))
        self._p_searched = (self._p1, self._p2)
        self.partial_fraction = float(partial_fraction) if check_samples else 1.0
        self.check_samples = int(check_samples)
        self._pmin, self._pmax = float(power_min_w), float(power_max_w)
        self.peak_ratio = float(peak_ratio)
        self.slow_second_tap = SECOND_TAP_SLOW
        self.ambient_c = None if ambient_c is None else float(ambient_c)
        d = self.delay_samples
        # history kept: enough to re-run the plan model over a step's check window
        self._keep = 3 * (d + 2) + self.check_samples + 4
        self.reset(0.0, 0.0)

    # --- state ---------------------------------------------------------------------
    def reset(self, level_c, applied_power_w, fresh=False):
        """Start at rest at ``level_c`` [degC] with ``applied_power_w`` [W] applied
        (``fresh`` with ``ambient_c``: held by the model's power for ``level_c``)."""
        self.level_c = float(level_c)
        self._u0 = float(applied_power_w)
        self._a, self._b = self._a_id, self._b_id
        self.shape_fit = None            # the shape check's (pole, taps, gain), if it ran
        # the feedforward's constant correction of the start's holding power [W]
        self._hold_fix = 0.0
        self._p1, self._p2 = self._p_searched
        if fresh and self.ambient_c is not None:
            self._hold_fix = ((self.level_c - self.ambient_c) * (1.0 - self._a) / self._b
                              - self._u0)
        self._first = True
        self.gain = 1.0                  # g0 + g1: the plan model's gain factor
        self.delay_shift = 0             # s
        self._g0, self._g1 = 1.0, 0.0    # the taps at delays d + s and d + s + 1
        self._x1 = 0.0                   # reference filter states (rise over level_c)
        self._rho = 0.0
        # the plan model run d' samples ahead: A(k) = ym(k + d'), A(k+1) = a A(k) + g b u_ff(k)
        # (the output of the plan model without its dead time); ym(k) = A(k - d')
        self._u = deque([0.0] * self._keep, maxlen=self._keep)     # u_ff(k-keep .. k-1)
        self._ahead = deque([0.0] * self._keep, maxlen=self._keep)  # A(k-keep+1 .. k)
        self._target = self.level_c      # the setpoint the current plan goes to
        self._from = self.level_c        # ... and the one before it
        self._window = None              # the running check: (measured y, applied power)
        self._last_ff = 0.0
        self.checks = 0                  # checks done since the reset
        self.last_fit = None             # the last check's fit (gain, delay_shift, rms_k, span_k)

    def set_power_limits(self, power_min_w, power_max_w):
        """New converter limits [W] (the plan so far is kept)."""
        self._pmin, self._pmax = float(power_min_w), float(power_max_w)

    # --- one sample ----------------------------------------------------------------------
    def step(self, measurement_c, setpoint_c, applied_power_w=None):
        """Sample k: returns ``(ym(k), u_ff(k))``, the planned rise [K] over ``level_c``
        and the feedforward power [W] over the reset's power.

        ``applied_power_w`` [W] is the power applied over the previous sample (None:
        the reset's power plus the last feedforward), ``measurement_c`` y(k) [degC]
        (both for the check only).
        """
        r = setpoint_c
        if self._window is not None or r != self._target:
            self._track(measurement_c, r, applied_power_w)
        aim = self._target
        if self._window is not None:
            aim = self._from + self.partial_fraction * (aim - self._from)
        p1, p2, a = self._p1, self._p2, self._a
        x1 = p1 * self._x1 + (1.0 - p1) * (aim - self.level_c)
        rho_next = p2 * self._rho + (1.0 - p2) * x1
        b = self._b
        g1b = self._g1 * b
        ahead = self._ahead
        a_k = ahead[-1]                  # ym(k + d'), fixed by the feedforward so far
        u_last = self._u[-1]
        u = (rho_next - a * a_k - g1b * u_last) / (self._g0 * b)
        fix = self._hold_fix
        if self.peak_ratio:
            # the plan's change within (peak_ratio - 1) |hold| of hold, the change that
            # holds the target on the identified model: [0, 2 hold] for 2 and a rise
            hold = (self._target - self.level_c) * (1.0 - self._a_id) / self._b_id
            room = (self.peak_ratio - 1.0) * abs(hold)
            u = hold - room if u < hold - room else (hold + room if u > hold + room else u)
        # what goes out (the change plus the correction of the start's holding power,
        # which is no change for the pipe: it never had the other) within what the
        # converter can add over the reset's power
        lo = self._pmin - self._u0 - fix
        hi = self._pmax - self._u0 - fix
        u = lo if u < lo else (hi if u > hi else u)
        out = ahead[-1 - self.delay_samples - self.delay_shift]    # ym(k)
        self._u.append(u)
        ahead.append(a * a_k + self._g0 * b * u + g1b * u_last)
        self._x1 = x1
        self._rho = rho_next
        self._last_ff = u + fix
        self._first = False
        return out, u + fix

    def _track(self, measurement_c, r, applied_power_w):
        """A new step starts a check window; a running window takes the sample."""
        applied = self._u0 + self._last_ff if applied_power_w is None else float(applied_power_w)
        r = float(r)
        if r != self._target:            # a new step: the plan aims at it, a check starts
            self._from, self._target = self._target, r
            self._p1, self._p2 = self._p_searched
            # the window: measured y from this sample on, the applied power from this
            # sample on over the power applied just before the step
            # (before the first sample of a fresh start: the model's holding power)
            base = applied + (self._hold_fix if self._first else 0.0)
            self._window = ([], [], base) if self.check_samples else None
        if self._window is not None:
            ys, us, base = self._window
            if ys:
                us.append(applied - base)
            ys.append(float(measurement_c))
            if len(ys) == self.delay_samples + 2 + self.check_samples:
                self._check(ys, us)
                self._window = None

    # --- the check -----------------------------------------------------------------------
    def _check(self, ys, us):
        """Least squares of the module doc over the window; updates the taps, gain,
        delay_shift and the plan model's trajectory."""
        n = len(ys)
        y = [float(v) for v in ys]
        u = [float(v) for v in us]
        a, b = self._a_id, self._b_id     # the fit is against the identified model

        def response(d):                 # unit-gain model, delay d, from rest at the step
            p = [0.0] * n
            x = 0.0
            for j in range(n - 1):       # p(j+1) = a p(j) + b u(j - d)
                x = a * x + b * (u[j - d] if j - d >= 0 else 0.0)
                p[j + 1] = x
            return p

        ones = [1.0] * n
        best = None
        for s in (-1, 0, 1):
            d = self.delay_samples + s
            if d < 0:
                continue
            p0, p1 = response(d), response(d + 1)
            if not any(p0):
                continue
            fits = [(ones, p0, p1), (ones, p0)] if any(p1) else [(ones, p0)]
            for cols in fits:
                coef = least_squares(cols, y)
                g0 = coef[1]
                g1 = coef[2] if len(coef) > 2 else 0.0
                if not (g0 > 0 and -TAP_RATIO[0] * g0 <= g1 <= TAP_RATIO[1] * g0):
                    continue             # not a plant this plan can invert
                fit = [coef[0] + coef[1] * v for v in p0]
                if len(coef) > 2:
                    fit = [f + coef[2] * v for f, v in zip(fit, p1)]
                res = sum((yj - fj) ** 2 for yj, fj in zip(y, fit))
                if best is None or res < best[0]:
                    best = (res, g0, g1, s)
        self.checks += 1
        span = max(y) - min(y)
        self.last_fit = None if best is None else {
            'gain': best[1] + best[2], 'taps': (best[1], best[2]), 'delay_shift': best[3],
            'span_k': span, 'rms_k': math.sqrt(best[0] / n)}
        if best is None:
            return
        g = best[1] + best[2]
        lo, hi = GAIN_RANGE
        scale = min(max(g, lo), hi) / g
        self._a, self._b = a, b
        self._g0, self._g1 = best[1] * scale, best[2] * scale
        self.gain = self._g0 + self._g1
        self.delay_shift = best[3]
        if self.slow_second_tap and self._g1 > self.slow_second_tap * self._g0:
            # a pipe of another shape than the model's: the rest of the plan no faster than
            # lags of one sample each (the inverse of a wrong pole wobbles: a dip)
            lim = math.exp(-1.0)
            self._p1, self._p2 = max(self._p1, lim), max(self._p2, lim)
            shape = self._shape_fit(y, u, self.delay_samples + best[3], g)
            if shape is not None:
                self.shape_fit = shape
                self._a, self._b = shape['pole'], shape['b']
                self._g0, self._g1 = shape['taps']
                self.gain = self._g0 + self._g1
        self._rerun_model()

    def _shape_fit(self, y, u, d, fit_gain):
        """The shape check of the module doc over the window ``y`` [degC], ``u`` [W] at
        delay ``d`` [samples] after a two-tap fit of gain ``fit_gain`` [-]; None when the
        window is too short or the result is not a plan model (a pole outside [0, 1),
        taps the plan cannot invert). Returns ``{'pole', 'b' [K/W], 'taps', 'gain'}``."""
        n = len(y)
        if n - 1 - d < SHAPE_ROWS:
            return None
        c = sum(y[:d + 1]) / (d + 1)
        yc = [v - c for v in y]
        u0 = [u[j - d] if j - d >= 0 else 0.0 for j in range(n - 1)]
        u1 = [u[j - d - 1] if j - d - 1 >= 0 else 0.0 for j in range(n - 1)]
        lhs, rhs = yc[:-1], yc[1:]
        k_id = self._b_id / (1.0 - self._a_id)      # the identified static gain [K/W]
        pole, beta0, beta1 = least_squares([lhs, u0, u1], rhs)
        if not pole < 1.0:
            return None
        g = (beta0 + beta1) / (1.0 - pole) / k_id
        held = min(max(g, min(1.0, fit_gain)), max(1.0, fit_gain))
        if held != g:
            # the static gain held at ``held``: beta1 = K (1 - pole) - beta0, linear in
            # (pole, beta0): y(j+1) - K u1 = pole (y(j) - K u1) + beta0 (u0 - u1)
            k = k_id * held
            pole, beta0 = least_squares([[v - k * w for v, w in zip(lhs, u1)],
                                         [v - w for v, w in zip(u0, u1)]],
                                        [v - k * w for v, w in zip(rhs, u1)])
            beta1 = k * (1.0 - pole) - beta0
        if not (0.0 <= pole < 1.0 and beta0 > 0.0
                and -TAP_RATIO[0] * beta0 <= beta1 <= TAP_RATIO[1] * beta0):
            return None
        lo, hi = GAIN_RANGE
        b = k_id * (1.0 - pole)                     # a unit-gain model with this pole
        g0, g1 = beta0 / b, beta1 / b
        scale = min(max(g0 + g1, lo), hi) / (g0 + g1)
        return {'pole': pole, 'b': b, 'taps': (g0 * scale, g1 * scale),
                'gain': (g0 + g1) * scale}

    def _rerun_model(self):
        """The plan model's run-ahead output again over the kept history, with the new
        taps (from the oldest kept value: the history reaches back to before the step's
        first input, where the plan was at rest)."""
        b0, b1 = self._g0 * self._b, self._g1 * self._b
        u = self._u                      # u[i] = u_ff(k - keep + i)
        old = self._ahead                # old[i] = A(k - keep + 1 + i)
        new = deque([old[0]], maxlen=self._keep)
        x = old[0]
        for i in range(1, len(old)):     # A(t) = a A(t-1) + b (g0 u_ff(t-1) + g1 u_ff(t-2))
            x = self._a * x + b0 * u[i] + b1 * u[i - 1]
            new.append(x)
        self._ahead = new


__all__ = ['ModelReference', 'least_squares', 'GAIN_RANGE', 'TAP_RATIO', 'SECOND_TAP_SLOW',
           'SHAPE_ROWS']
