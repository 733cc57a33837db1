"""The search that produced the named LADRC tunings (minutes of CPU; not used at run time).

:func:`search_ladrc` re-runs the differential evolution plus Nelder-Mead
polish over closed-loop simulations whose results are the constants of
:mod:`skintrace_control.ladrc_tunings`. It lives apart from
:mod:`skintrace_control.tuning` because it needs the closed-loop simulator,
which itself uses :func:`skintrace_control.tuning.simc_pid` (one way only).
"""

from . import metrics as M
from .closed_loop import build, design_model, simulate
from .ladrc import Ladrc
from .ladrc_tunings import fast_tuning, robust_tuning

#: Flows of the robust search (the targets name 0.3, 0.5 and 0.8 m/s; the ones in
#: between are searched too so that the tuning does not fit three points only).
ROBUST_SEARCH_FLOWS = (0.3, 0.4, 0.5, 0.6, 0.7, 0.8)


def continuous_settling_time_s(t, y, setpoint, band=0.02, initial=0.0):
    """Settling time with the last band crossing interpolated between samples [s].

    The metric of record is :func:`skintrace_control.metrics.settling_time_s`
    (whole samples); this smooth variant only gives the optimiser a slope.
    A run that ends outside the band scores 3000 s plus the final error.
    """
    import numpy as np
    tol = band * abs(setpoint - initial)
    e = np.abs(np.asarray(y) - setpoint) - tol
    out = np.flatnonzero(e > 0)
    if out.size == 0:
        return 0.0
    j = out[-1]
    if j + 1 >= len(t):
        return 3000.0 + float(e[-1])
    return float(t[j] + e[j] / (e[j] - e[j + 1]) * (t[j + 1] - t[j]))


def _search_config(kind, handling, x, model, search_predictor=True):
    from dataclasses import replace
    from skintrace_plant.thermal import discretize_fopdt
    h = model.sample_period_s
    if kind == 'fast':
        wc = 10 ** x[0] / h
        return fast_tuning(model, dead_time_handling=handling, omega_c=wc,
                           omega_o=wc * 10 ** x[1], b0=10 ** x[2] * model.b1 / h)
    wc = 10 ** x[0]
    cfg = robust_tuning(model, dead_time_handling=handling, omega_c=wc, omega_o=wc * 10 ** x[1],
                        b0=10 ** x[2] * model.b1 / h)
    if handling == 'smith':
        if search_predictor:
            pm = discretize_fopdt(model.gain_k_per_w * x[3], model.time_constant_s * x[4],
                                  model.dead_time_s, h)
        else:
            pm = model
        cfg = replace(cfg, model=pm)
    return cfg


def _search_bounds(kind, dead_time_handling, search_predictor):
    """The search box of the parameter vector (see :func:`search_ladrc`)."""
    import numpy as np
    if kind == 'fast':
        bounds = [(np.log10(0.2), np.log10(10.0)), (np.log10(0.2), 2.0), (np.log10(0.5), 1.0)]
    else:
        bounds = [(np.log10(0.02), np.log10(0.8)), (np.log10(0.2), 1.0),
                  (np.log10(0.5), np.log10(20.0))]
        if dead_time_handling == 'smith' and search_predictor:
            bounds += [(1.0, 2.0), (0.5, 3.0)]
    return bounds


def _search_cost(kind, r, presets):
    """The search objective of the results ``r`` ((settling [s], overshoot [%], IAE ratio)
    per scenario): see :func:`search_ladrc`."""
    if kind == 'fast':
        ts, os_, _ = r[('none', 0.5)]
        return ts + 30.0 * max(0.0, os_ - 1.0)
    j = max(r[('input', v)][0] for v in ROBUST_SEARCH_FLOWS)
    j += sum(30.0 * max(0.0, r[('input', v)][1] - 2.0)
             + 2000.0 * max(0.0, r[('input', v)][2] - 0.6) for v in ROBUST_SEARCH_FLOWS)
    ts, os_, _ = r[('none', 0.5)]
    j += max(0.0, ts - 350.0) + 50.0 * max(0.0, os_ - 1.0)
    for v in (0.3, 0.8):
        ts, os_, _ = r[('none', v)]
        j += max(0.0, ts - 450.0) + 50.0 * max(0.0, os_ - 2.0)
    for g in presets:
        for v in (0.3, 0.8):
            ts, os_, _ = r[('input', v, g)]
            j += max(0.0, ts - 300.0) + 30.0 * max(0.0, os_ - 5.0)
        ts, os_, _ = r[('none', 0.5, g)]
        j += max(0.0, ts - 500.0) + 30.0 * max(0.0, os_ - 3.0)
    return j


def search_ladrc(kind='robust', dead_time_handling='delayed_input', seed=11, maxiter=30,
                 popsize=12, polish_evaluations=300, duration_s=1200.0, search_predictor=True,
                 plant_gain_margin=None, verbose=False):
    """Re-run the differential-evolution search behind the named tunings (minutes of CPU).

    ``kind='robust'`` minimises the worst settling time (interpolated, see
    :func:`continuous_settling_time_s`) over D(z) at the input and
    :data:`ROBUST_SEARCH_FLOWS`, plus penalties: 30 per % of overshoot above 2 %
    and 2000 per unit of IAE / IAE(SIMC PID) above 0.6 (each D(z) flow); on the
    nominal plant 1 per s of settling above 350 s and 50 per % of overshoot
    above 1 %; without D(z) at 0.3 and 0.8 m/s 1 per s above 450 s and 50 per %
    above 2 %. Parameters: log10 omega_c, log10 omega_o/omega_c, log10 b0_factor
    (and, for 'smith', the predictor's gain and time-constant factors).
    ``kind='fast'`` minimises the settling time on the nominal plant with 30 per
    % of overshoot above 1 %; its omega_c is searched as omega_c h.

    ``search_predictor=False`` keeps the Smith predictor's model at the design
    model (only the bandwidths and b0 are searched). ``plant_gain_margin=(lo,
    hi)`` adds plants whose b1 is scaled by lo and hi (D(z) at 0.3 and 0.8 m/s:
    1 per s above 300 s, 30 per % above 5 %; nominal: 1 per s above 500 s, 30
    per % above 3 %): a tuning with a margin beyond the target set.

    The differential evolution (scipy, ``seed``, ``maxiter``, ``popsize``) is
    followed by a Nelder-Mead polish from its best point
    (``polish_evaluations``; 0 to skip).

    Returns (LadrcConfig, dict with the parameter vector and the objective).
    Deterministic for a given seed.
    """
    import numpy as np
    from scipy.optimize import differential_evolution

    from skintrace_plant.simulator import PlantConfig

    if kind not in ('robust', 'fast'):
        raise ValueError(f"kind must be 'robust' or 'fast', got {kind!r}")
    model = design_model(PlantConfig())
    if kind == 'robust':
        scen = ([('input', v) for v in ROBUST_SEARCH_FLOWS]
                + [('none', 0.5), ('none', 0.3), ('none', 0.8)])
    else:
        scen = [('none', 0.5)]
    presets = {}
    if kind == 'robust' and plant_gain_margin:
        from skintrace_plant.presets import PAPER, HammersteinPreset
        for g in plant_gain_margin:
            presets[g] = HammersteinPreset(f'paper-b1x{g:g}', PAPER.k0_w_per_hz2, PAPER.model.a1,
                                           PAPER.model.b1 * g, PAPER.model.d)
            scen += [('input', 0.3, g), ('input', 0.8, g), ('none', 0.5, g)]
    pcs = {sc: PlantConfig(disturbance=sc[0], flow_velocity_m_s=sc[1]) for sc in scen}
    pid_iae = {}
    if kind == 'robust':
        for sc in scen:
            if sc[0] == 'input':
                tr = simulate(pcs[sc], *build('pid', plant_config=pcs[sc]), 80.0, 2000.0)
                pid_iae[sc] = M.iae(tr.time_s, tr.true_c, 80.0)
    _, commander = build('ladrc', 'robust', PlantConfig())

    def run(x):
        cfg = _search_config(kind, dead_time_handling, x, model, search_predictor)
        out = {}
        for sc in scen:
            pre = presets.get(sc[2]) if len(sc) > 2 else None
            tr = simulate(pcs[sc], Ladrc(cfg), commander, 80.0, duration_s, preset=pre)
            out[sc] = (continuous_settling_time_s(tr.time_s, tr.true_c, 80.0),
                       M.overshoot_pct(tr.true_c, 80.0),
                       M.iae(tr.time_s, tr.true_c, 80.0) / pid_iae[sc] if sc in pid_iae else 0.0)
        return out

    def objective(x):
        try:
            r = run(x)
        except ValueError:
            return 1e4
        return _search_cost(kind, r, presets)

    bounds = _search_bounds(kind, dead_time_handling, search_predictor)
    res = differential_evolution(objective, bounds, seed=seed, maxiter=maxiter, popsize=popsize,
                                 tol=1e-8, polish=False, disp=verbose)
    x, fun, nfev = res.x, float(res.fun), int(res.nfev)
    if polish_evaluations:
        from scipy.optimize import minimize
        steps = np.array([hi - lo for lo, hi in bounds]) * 0.02
        simplex = [x] + [x + np.eye(len(x))[i] * steps[i] for i in range(len(x))]
        nm = minimize(objective, x, method='Nelder-Mead',
                      options=dict(maxfev=polish_evaluations, xatol=1e-5, fatol=1e-4,
                                   initial_simplex=simplex))
        nfev += int(nm.nfev)
        if nm.fun < fun:
            x, fun = nm.x, float(nm.fun)
    cfg = _search_config(kind, dead_time_handling, x, model, search_predictor)
    return cfg, {'x': [float(v) for v in x], 'objective': fun, 'evaluations': nfev,
                 'seed': seed}


__all__ = ['search_ladrc', 'continuous_settling_time_s', 'ROBUST_SEARCH_FLOWS']
