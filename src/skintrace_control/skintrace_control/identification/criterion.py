"""Auxiliary-model criterion of the paper's Eq. 27, evaluated for many candidates at once.

The plant (:mod:`skintrace_plant.simulator`) is

    y0(k) = -a1 y0(k-1) + b1 P(k-1-d),   P(k) = k0 f(k)^2,   y(k) = y0(k) + e(k)

with y the temperature rise above ambient. The noise-free output y0 is not
measured, so Eq. 27 replaces it by the output ya of an *auxiliary model* run
with the candidate parameters on the same input:

    ya(k) = -a1 ya(k-1) + c u(k-1-d),       J(a1, c, d) = sum_k (y(k) - ya(k))^2

over a window of L samples. ``u`` is whatever the scale option makes the input
(``k0 f^2`` for a fixed k0, ``f^2`` for the normalised gain, the measured
power P), and ``c`` is its coefficient (b1, k0*b1 or b1). Because ya is
computed from the candidate and the input only, never from the noisy y, the
criterion is the output error of the model; it has no equation-error bias
under white measurement noise.

Start of the record. The auxiliary model starts in steady state at the level
``y_init`` (the inputs before the record are those that hold it). Then for
k <= d nothing of the record's input is visible yet and ya(k) = y_init, and
after that ``ya(k) = c x(k - d) + y_init p^(k-d)`` with ``p = -a1`` and x the
unit-gain filter response ``x(j) = p x(j-1) + u(j-1)``, ``x(0) = 0``. A
record that starts at rest has y_init = 0. By default y_init is the mean of
the first ``d_min + 1`` samples, which no input of the record can reach.

Vectorisation. For n candidates the filter response is a polynomial in the
pole: ``x(j) = sum_m p^m u(j-1-m)``. With V the (n, J) matrix of powers
``p^m`` and U the fixed (J, J) Toeplitz matrix of the input, all n
responses are one matrix product ``X = V U`` (no loop over time). Every
delay d in the range is a shifted read of the same x, and the sums over the
window reduce to two more small matrix products, so one call returns J for
every candidate and every d. U grows with the square of the samples the
model runs over, so :func:`~.identify.identify` runs it over the window plus
a bounded warm-up, not over an arbitrarily long record.
"""

import numpy as np


def _finite_array(name, value):
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 1:
        raise ValueError(f'{name} must be a 1-D sequence, got shape {arr.shape}')
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise ValueError(f'{name} contains NaN or inf (first at sample {int(bad[0])}, '
                         f'{bad.size} sample(s) in all)')
    return arr


class AuxiliaryModelCriterion:
    """Eq. 27 on one data record.

    Parameters
    ----------
    u : sequence of float, length >= N - 1
        Model input per sample, ``u[k]`` held over ``[t_k, t_k + h)`` (e.g.
        ``k0 f(k)^2`` [W], ``f(k)^2`` [Hz^2] or measured power [W]).
    y : sequence of float, length N
        Measured output ``y[k]`` at ``t_k`` (rise above ambient) [K].
    window : int
        Window length L: the criterion sums over ``k = start+1 .. start+L``.
    start : int >= 0
        Sample before the window's first sample.
    d_range : (int, int)
        Smallest and largest dead time [samples] enumerated.
    y_init : float or 'auto'
        Steady level the auxiliary model starts from at k = 0 [K]; 'auto'
        takes the mean of ``y[0 .. d_min]``.

    Raises
    ------
    ValueError
        Too few samples for the window, a window too short for the delays,
        NaN/inf in the data, or an input without variation.
    """

    def __init__(self, u, y, window=100, start=0, d_range=(0, 15), y_init='auto'):
        u = _finite_array('input', u)
        y = _finite_array('temperature', y)
        window, start = int(window), int(start)
        d_lo, d_hi = (int(v) for v in d_range)
        if d_lo < 0 or d_hi < d_lo:
            raise ValueError(f'd_range must be 0 <= d_min <= d_max, got {d_range!r}')
        if start < 0:
            raise ValueError(f'start must be >= 0, got {start}')
        if window < d_hi + 10:
            raise ValueError(f'window L={window} is too short for delays up to d_max={d_hi}: '
                             f'it needs at least d_max + 10 = {d_hi + 10} samples')
        need = start + window + 1
        if y.size < need:
            raise ValueError(f'too few samples: window L={window} after start={start} needs '
                             f'{need} temperature samples, got {y.size}')
        jmax = start + window - d_lo          # largest filter index read
        if u.size < jmax:
            raise ValueError(f'too few input samples: need {jmax}, got {u.size}')
        self.u = u[:jmax].copy()
        # the part of the input that reaches the window for some d in the range
        lo = max(0, start - d_hi)
        seen = self.u[lo:]
        if seen.size < 2 or np.ptp(seen) <= 1e-12 * max(1.0, float(np.max(np.abs(seen)))):
            raise ValueError('constant excitation: the input does not vary over the samples that '
                             'reach the window, so a1, b1 and d cannot be identified')
        self.window, self.start = window, start
        self.d_values = np.arange(d_lo, d_hi + 1)
        if isinstance(y_init, str):
            if y_init != 'auto':
                raise ValueError(f"y_init must be a number or 'auto', got {y_init!r}")
            y_init = float(np.mean(y[:d_lo + 1]))
        self.y_init = float(y_init)
        self.k = np.arange(start + 1, start + window + 1)
        self.y_window = y[self.k].copy()
        self.syy = float(self.y_window @ self.y_window)
        # IDX[d, l] = max(k_l - d, 0); window sums become G @ Ymat and (G*G) @ Cmat
        idx = np.maximum(self.k[None, :] - self.d_values[:, None], 0)
        nd = self.d_values.size
        self._ymat = np.zeros((jmax + 1, nd))
        self._cmat = np.zeros((jmax + 1, nd))
        for i in range(nd):
            np.add.at(self._ymat[:, i], idx[i], self.y_window)
            np.add.at(self._cmat[:, i], idx[i], 1.0)
        # U[m, j] = u(j-1-m) for m < j: x = V @ U with V[:, m] = p^m
        m = np.arange(jmax + 1)
        lag = m[None, :] - 1 - m[:, None]
        self._U = np.where(lag >= 0, np.concatenate([self.u, [0.0]])[np.maximum(lag, 0)], 0.0)
        self._m = m.astype(float)

    @property
    def n_delays(self):
        return int(self.d_values.size)

    # --- the auxiliary model --------------------------------------------------
    def powers(self, p):
        """``p^m`` for m = 0..jmax, shape (n, jmax+1)."""
        p = np.asarray(p, dtype=float).reshape(-1)
        return np.power(p[:, None], self._m[None, :])

    def filter(self, p):
        """Unit-gain responses ``x(j) = p x(j-1) + u(j-1)``, ``j = 0..jmax``, shape (n, jmax+1)."""
        return self.powers(p) @ self._U

    def _outputs_at_filter_index(self, a1, c):
        c = np.asarray(c, dtype=float).reshape(-1)
        v = self.powers(-np.asarray(a1, dtype=float).reshape(-1))
        g = v @ self._U
        g *= c[:, None]
        if self.y_init != 0.0:
            v *= self.y_init
            g += v
        return g

    def evaluate(self, a1, c):
        """J for every candidate and every delay, shape (n, n_delays).

        Parameters
        ----------
        a1, c : array_like, shape (n,)
            Candidate denominator coefficients (``-1 < a1 <= 0``) and input
            coefficients.
        """
        g = self._outputs_at_filter_index(a1, c)
        j = self.syy - 2.0 * (g @ self._ymat) + (g * g) @ self._cmat
        return np.maximum(j, 0.0)

    def profile(self, a1, c):
        """``(min_d J, argmin d)`` per candidate: the objective with d enumerated."""
        j = self.evaluate(a1, c)
        i = np.argmin(j, axis=1)
        return j[np.arange(j.shape[0]), i], self.d_values[i]

    def simulate(self, a1, c, d):
        """Auxiliary-model output ya(k) over the window for one candidate, shape (L,)."""
        d = int(d)
        if d not in self.d_values:
            raise ValueError(f'd={d} is outside the delay range '
                             f'{int(self.d_values[0])}..{int(self.d_values[-1])}')
        g = self._outputs_at_filter_index([a1], [c])[0]
        return g[np.maximum(self.k - d, 0)]

    def residuals(self, a1, c, d):
        """``y(k) - ya(k)`` over the window for one candidate, shape (L,)."""
        return self.y_window - self.simulate(a1, c, d)

    def value(self, a1, c, d):
        """J for one candidate and one delay."""
        r = self.residuals(a1, c, d)
        return float(r @ r)

    def identifiability(self, a1, c, d):
        """How well the window separates a1 from c at one candidate, in [0, 1].

        The smallest singular value of the output sensitivities ``d ya / d a1`` and
        ``d ya / d c`` over the window, each scaled to unit length (central
        differences): 1 when the two move the model output in orthogonal ways, 0
        when only one combination of them (the steady gain ``c / (1 + a1)``, a
        record that holds one level) shows in the data. It measures the excitation
        the record carries for the model structure, independent of the noise (the
        auxiliary model's output does not contain it).
        """
        a1, c, d = float(a1), float(c), int(d)
        ea = 1e-6 * max(1e-3, abs(a1))
        ec = 1e-6 * max(1e-12, abs(c))
        cols = [(self.simulate(a1 + ea, c, d) - self.simulate(a1 - ea, c, d)) / (2 * ea),
                (self.simulate(a1, c + ec, d) - self.simulate(a1, c - ec, d)) / (2 * ec)]
        jac = np.column_stack(cols)
        norms = np.linalg.norm(jac, axis=0)
        if not np.all(np.isfinite(jac)) or np.any(norms <= 0.0):
            return 0.0
        return float(np.linalg.svd(jac / norms, compute_uv=False)[-1])

    def best_gain(self, a1, d):
        """The c that minimises J for a fixed (a1, d): linear least squares."""
        p = -float(a1)
        x = self.filter([p])[0][np.maximum(self.k - int(d), 0)]
        base = self.y_init * p ** np.maximum(self.k - int(d), 0).astype(float)
        den = float(x @ x)
        if den <= 0.0:
            return 0.0
        return float(x @ (self.y_window - base)) / den

    def gain_scale(self):
        """A data scale for the input coefficient: std(y) / std(u) over the window.

        For a first-order lag with positive gain it lies between b1 and the
        static gain K = b1 / (1 + a1), so ``[0, 3 * gain_scale]`` holds b1.
        """
        su = float(np.std(self.u[max(0, self.start - int(self.d_values[-1])):]))
        sy = float(np.std(self.y_window))
        if su <= 0.0:
            raise ValueError('constant excitation: the input has no variation')
        if sy <= 0.0:
            raise ValueError('the temperature does not vary over the window')
        return sy / su


__all__ = ['AuxiliaryModelCriterion']
