"""What a setpoint step can physically reach: lower bounds on the settling time
(pure numpy/scipy, no controller involved).

The plant is the linear part in the power domain (the commander inverts the
static curve), from rest::

    Pe(k)   = sum_i c_i P(k - i)                 input filter (D(z) = 1 + 0.5 z^-1: c = (1, 0.5))
    y(k+1)  = -a1 y(k) + gain b1 Pe(k - d)       rise above ambient [K]
    P(k) in [power_min_w, power_max_w]           what the converter can deliver [W]

so ``y = G P`` with ``G`` the lower-triangular Toeplitz matrix of the impulse
response (:func:`impulse_response`). "Settled at sample j" is the issue's 2 %
band: ``|y(k) - rise| <= band rise`` for every ``k >= j`` (the convention of
:func:`skintrace_control.metrics.settling_time_s`, the step starting at
sample 0). Feasibility of "settled at j" is a linear program in the inputs; the
least feasible j is found by a scan (single plant) or by bisection (it is
monotone in j). The band is imposed over a finite horizon only, which relaxes
the problem: both results are *lower bounds* (no input sequence, hence no
controller, does better), and for one first-order plant the bound is attained
(full power, then the holding power).

- :func:`time_optimal_settling`: perfect knowledge of one plant (the true one,
  its D(z) included): the bang-bang optimum within the actuator bounds.
  For a first-order plant without input filter it has the closed form
  ``j = d + n``, ``n`` the least ``n >= 1`` with
  ``K P_max (1 - (-a1)^n) >= (1 - band) rise`` (``K = b1 / (1 + a1)``).
- :func:`robust_settling_bound`: the least nominal settling that any *causal*
  controller can reach while it also holds a set of perturbed plants (gain
  x0.8 / x1.25, d +-1, the issue's perturbed truth) within an overshoot and a
  settling limit. The controller is granted more than it can know: it is told
  which plant it drives as soon as the plants' impulse responses differ (no
  measurement can tell them apart earlier, whatever the input: a noise-free
  linear plant from rest), so the inputs of plants whose impulse responses
  agree up to lag k are equal up to sample k (non-anticipativity) and free
  afterwards. Every causal controller satisfies those equalities, so the LP's
  optimum is a lower bound for all of them (the LADRC, the PIDs, the
  time-optimal feedforward alike).
"""

import math

import numpy as np

#: The issue's perturbed truth: (gain factor, delay shift) against the nominal plant.
PERTURBED_TRUTH = ((0.8, -1), (0.8, 1), (1.25, -1), (1.25, 1))


def impulse_response(model, n, gain=1.0, d_shift=0, input_filter=(1.0,)):
    """Response ``y(0..n-1)`` [K/W] of the plant to a unit power at sample 0 (rest before).

    Parameters
    ----------
    model : DiscreteFOPDT
        Linear part (a1, b1 [K/W], d [samples]).
    n : int
        Samples.
    gain : float
        Factor on b1 [-].
    d_shift : int
        Added to d [samples] (clipped at 0).
    input_filter : sequence of float
        FIR coefficients c_i of the input filter (D(z) = 1 + 0.5 z^-1: ``(1.0, 0.5)``).
    """
    a = -float(model.a1)
    b = float(model.b1) * float(gain)
    d = max(0, int(model.d) + int(d_shift))
    k = np.arange(int(n))
    g = np.zeros(int(n))
    for i, c in enumerate(input_filter):
        lag = k - (d + 1 + i)
        on = lag >= 0
        g[on] += float(c) * b * a ** lag[on]
    return g


def _toeplitz(g):
    n = g.size
    idx = np.arange(n)[:, None] - np.arange(n)[None, :]
    out = np.where(idx >= 0, g[np.clip(idx, 0, None)], 0.0)
    return out


def _horizon(model, extra_k):
    a = -float(model.a1)
    tau = 0.0 if a <= 0 else -1.0 / math.log(a)
    return int(extra_k + 4 * (int(model.d) + 3) + math.ceil(10 * tau) + 20)


def _feasible(plants, rise_k, power_min_w, power_max_w, n):
    """LP feasibility. ``plants``: list of (impulse response g, [(k_from, lo, hi), ...]) where
    each row bounds y(k) for k >= k_from to [lo, hi] [K]; the inputs of plants whose impulse
    responses agree up to lag k are equal up to k. Returns the inputs (m, n) or None."""
    from scipy.optimize import linprog
    from scipy.sparse import csr_matrix, lil_matrix, vstack
    m = len(plants)
    a_ub, b_ub = [], []
    for i, (g, rows) in enumerate(plants):
        big = _toeplitz(g[:n])
        for k_from, lo, hi in rows:
            k_from = max(0, int(k_from))
            if k_from >= n:
                continue
            blk = np.zeros((n - k_from, m * n))
            blk[:, i * n:(i + 1) * n] = big[k_from:]
            if hi is not None:
                a_ub.append(csr_matrix(blk))
                b_ub.append(np.full(n - k_from, float(hi)))
            if lo is not None:
                a_ub.append(csr_matrix(-blk))
                b_ub.append(np.full(n - k_from, -float(lo)))
    eq = lil_matrix((0, m * n))
    rows_eq = []
    for i in range(m):
        for j in range(i + 1, m):
            gi, gj = plants[i][0][:n], plants[j][0][:n]
            tol = 1e-12 * max(np.max(np.abs(gi)), np.max(np.abs(gj)), 1e-300)
            diff = np.flatnonzero(np.abs(gi - gj) > tol)
            first = diff[0] if diff.size else n     # they differ from lag `first` on
            for k in range(first):                  # u(k) may use y(0..k): equal while y is
                rows_eq.append((i * n + k, j * n + k))
    if rows_eq:
        eq = lil_matrix((len(rows_eq), m * n))
        for r, (p, q) in enumerate(rows_eq):
            eq[r, p] = 1.0
            eq[r, q] = -1.0
    res = linprog(np.zeros(m * n), A_ub=vstack(a_ub).tocsr() if a_ub else None,
                  b_ub=np.concatenate(b_ub) if b_ub else None,
                  A_eq=eq.tocsr() if rows_eq else None,
                  b_eq=np.zeros(len(rows_eq)) if rows_eq else None,
                  bounds=[(float(power_min_w), float(power_max_w))] * (m * n), method='highs')
    if res.status != 0:
        return None
    return res.x.reshape(m, n)


def _check(rise_k, power_min_w, power_max_w, band):
    if not (rise_k > 0 and math.isfinite(rise_k)):
        raise ValueError(f'rise_k must be a finite step > 0 [K], got {rise_k!r}')
    if not (power_max_w > power_min_w):
        raise ValueError(f'power_max_w ({power_max_w!r}) must exceed power_min_w ({power_min_w!r})')
    if not (0 < band < 1):
        raise ValueError(f'band must lie in (0, 1), got {band!r}')


def time_optimal_settling(model, rise_k, power_min_w, power_max_w, band=0.02,
                          input_filter=(1.0,), gain=1.0, d_shift=0):
    """The earliest 2 % settling of a step of ``rise_k`` from rest, with perfect knowledge.

    Parameters
    ----------
    model : DiscreteFOPDT
        The plant's linear part in the power domain (the true one, for the physical bound).
    rise_k : float > 0
        The step [K].
    power_min_w, power_max_w : float
        What the converter delivers at 0 Hz and at f_max [W].
    band : float
        Settling band, fraction of the step (0.02).
    input_filter : sequence of float
        D(z) at the input as FIR coefficients (``(1.0, 0.5)`` for the paper's D(z)).
    gain, d_shift : float, int
        Perturbation of b1 and d (see :func:`impulse_response`).

    Returns
    -------
    dict or None
        ``samples`` j, ``settling_time_s`` j h, ``floors`` j / (d + 1) (of the unperturbed
        d) and ``power_w`` (the input sequence found); None when the plant cannot hold the
        band at all within the bounds.
    """
    _check(rise_k, power_min_w, power_max_w, band)
    d_eff = max(0, int(model.d) + int(d_shift))
    h = float(model.sample_period_s)
    lo, hi = (1.0 - band) * rise_k, (1.0 + band) * rise_k
    top = 40 * (int(model.d) + 1)
    g = impulse_response(model, _horizon(model, top) + d_eff, gain, d_shift, input_filter)
    j = _earliest_reach(g, lo, power_min_w, power_max_w)
    while j is not None and j <= top:    # usually feasible at once (full power, then hold)
        n = _horizon(model, j) + d_eff
        x = _feasible([(g[:n], [(j, lo, hi)])], rise_k, power_min_w, power_max_w, n)
        if x is not None:
            return {'samples': j, 'settling_time_s': j * h,
                    'floors': j / (int(model.d) + 1), 'power_w': x[0]}
        j += 1
    return None


def _earliest_reach(g, lo, power_min_w, power_max_w):
    """First sample at which full power brings y to ``lo`` [K]: with a nonnegative impulse
    response y(k) is largest under full power, so nothing is in the band earlier."""
    if np.any(g < 0):
        return int(np.flatnonzero(g)[0]) if np.any(g) else None
    y = np.cumsum(g) * power_max_w
    hit = np.flatnonzero(y >= lo)
    return int(hit[0]) if hit.size else None


def robust_settling_bound(model, rise_k, power_min_w, power_max_w, band=0.02,
                          input_filter=(1.0,), perturbations=PERTURBED_TRUTH,
                          perturbed_overshoot_pct=10.0, perturbed_settling_floors=6.0,
                          nominal_overshoot_pct=5.0):
    """The least nominal settling that a causal controller can reach under the perturbed truth.

    Lower bound (module doc): minimise the nominal plant's settling sample j subject to
    nominal overshoot <= ``nominal_overshoot_pct``, and on every perturbed plant (b1 x gain,
    d + shift, same input filter) overshoot <= ``perturbed_overshoot_pct`` and settled
    within ``perturbed_settling_floors`` floors of the nominal ``(d + 1)``; inputs in the
    bounds; inputs shared while the plants cannot be told apart. A perturbed plant whose
    static gain cannot bring the step within reach at ``power_max_w`` is left out (as the
    benchmark leaves it out).

    Returns
    -------
    dict or None
        ``samples``, ``settling_time_s``, ``floors`` (nominal), ``plants`` (the perturbations
        kept), ``power_w`` (inputs per plant, nominal first); None when no input sequence
        meets the perturbed limits at all.
    """
    _check(rise_k, power_min_w, power_max_w, band)
    d = int(model.d)
    h = float(model.sample_period_s)
    gain_dc = float(model.b1) / (1.0 + float(model.a1)) * float(sum(input_filter))
    kept = [(g, s) for g, s in perturbations
            if g * gain_dc * power_max_w > rise_k and d + s >= 0]
    k_box = int(math.ceil(perturbed_settling_floors * (d + 1) - 1e-9))
    n = _horizon(model, k_box) + 2
    lo, hi = (1.0 - band) * rise_k, (1.0 + band) * rise_k
    g_nom = impulse_response(model, n, 1.0, 0, input_filter)
    box = [(impulse_response(model, n, g, s, input_filter),
            [(0, None, (1 + perturbed_overshoot_pct / 100.0) * rise_k), (k_box, lo, hi)])
           for g, s in kept]

    def solve(j):
        rows = [(0, None, (1 + nominal_overshoot_pct / 100.0) * rise_k), (j, lo, hi)]
        return _feasible([(g_nom, rows)] + box, rise_k, power_min_w, power_max_w, n)

    first = time_optimal_settling(model, rise_k, power_min_w, power_max_w, band, input_filter)
    if first is None:
        return None
    # feasibility is monotone in j: bisection between the time-optimal sample (the bound of
    # the nominal plant alone) and the box's settling limit, then the whole horizon
    lo_j = first['samples'] - 1
    best = solve(first['samples'])
    if best is not None:
        hi_j = first['samples']
    else:
        hi_j = max(k_box, first['samples'] + 1)
        best = solve(hi_j)
        if best is None:
            lo_j, hi_j = hi_j, n - 4 * (d + 3)
            best = solve(hi_j)
            if best is None:
                return None
    while hi_j - lo_j > 1:
        mid = (lo_j + hi_j) // 2
        x = solve(mid)
        if x is None:
            lo_j = mid
        else:
            hi_j, best = mid, x
    return {'samples': hi_j, 'settling_time_s': hi_j * h, 'floors': hi_j / (d + 1),
            'plants': [(1.0, 0)] + kept, 'power_w': best}


__all__ = ['PERTURBED_TRUTH', 'impulse_response', 'time_optimal_settling',
           'robust_settling_bound']
