"""Tuning from an identified model: the LADRC search and the PID search, scored
with the one objective (:mod:`skintrace_control.commissioning_objective`) beside
the baselines (:mod:`skintrace_control.baseline_controllers`); pure numpy/scipy.
The names of both modules that callers take from here (the objective,
:func:`simulate_model`, the baselines' configs and controllers) are re-exported.

The searched structures have two degrees of freedom: the setpoint prefilter
(:mod:`skintrace_control.setpoint_filter`, lead and time constant) or the model
reference shapes the reference path, the feedback (LADRC: omega_c, omega_o, b0;
PID: kp, Ti, Td) is searched with it, the same differential-evolution budget for
both (:data:`SEARCH_BUDGET`).

Baselines from the same model: :func:`simc_pi` (Skogestad's SIMC PI,
tau_c = theta), :func:`smith_pi` (a PI around a Smith predictor, IMC-tuned:
kc = tau / (K lambda), Ti = tau, lambda = theta), and :func:`tune_pid` (a PID
searched with the same objective and the same budget as :func:`tune_ladrc`).
"""

import math
import time

import numpy as np

from .baseline_controllers import (PrefilteredConfig, ReferencedConfig,  # noqa: F401
                                   SmithPiConfig, SmithPredictorPi, controller_from_config,
                                   simc_pi, smith_pi)
from .commissioning_objective import (commissioning_objective, floor_s,  # noqa: F401
                                      horizon_samples, simulate_model, undershoot_pct)
from .ladrc import LadrcConfig
from .pid import PidConfig
from .tuning import simc_pid

# --- searches ------------------------------------------------------------------------
#: The differential-evolution budget of both searches (LADRC and PID).
SEARCH_BUDGET = dict(popsize=8, maxiter=20, polish_evaluations=60, tol=1e-6)


def _prefilter_of(x, h):
    """(setpoint_lead, setpoint_filter_s) from x[3:5] = (log10 lead, log10 T / h); no
    prefilter (1, 0) when x has only the feedback's 3 entries (or 6: the model reference)."""
    if len(x) != 5:
        return 1.0, 0.0
    return 10 ** x[3], 10 ** x[4] * h


#: m of the model reference's check (:mod:`skintrace_control.model_reference`): the plan
#: is checked 2 samples after the first response is due (3 samples of response: a fit
#: over 0.1-0.5 K of noise; 1 sample scored J 3.18 against 3.10 on the paper plant's
#: identified model, noise-free)
REFERENCE_CHECK_SAMPLES = 2
#: the commissioned plan's band around the holding power (``reference_peak_ratio``): at
#: most twice the holding power. Without it, the search's plan on a slow pipe with power to
#: spare is a pulse train (full power for one sample, then little), best on the identified
#: first-order model but at the mercy of dynamics within a sample that the model does not
#: hold (D(z), the hold). Measured in-process on d10-slow-high's true plant (D(z) at the
#: input, noise 0.5 K), same feedback and lags (1.3 s, 0.8 s): no band 14.5 % overshoot,
#: perturbed truth up to 16 %; 2: 0.4 %, perturbed at most 6.3 % (3: 1.2 % / 9.3 %; the
#: lags bounded to >= h / 2 instead: 0.4 % / 9.1 %, but 3.33 floors instead of 2.67 on
#: d2-fast-low, where no band binds)
REFERENCE_PEAK_RATIO = 2.0


def _reference_of(x, h):
    """(tau1_s, tau2_s, partial_fraction) from x[3:6] = (log10 tau1 / h, log10 tau2 / h,
    partial fraction)."""
    return 10 ** x[3] * h, 10 ** x[4] * h, float(x[5])


def ladrc_from_vector(x, model, power_min_w, power_max_w):
    """x = (log10 omega_c h, log10 omega_o / omega_c, log10 b0 h / b1[, log10 lead,
    log10 T / h | log10 tau1 / h, log10 tau2 / h, partial fraction]) -> LadrcConfig.

    Order 1 with the Smith predictor on the identified model (the structure the
    controller node builds from ``tuning: fast`` on a model file). With 5 entries
    the setpoint prefilter (``setpoint_lead``, ``setpoint_filter_s``) shapes the
    reference path; with 6 entries (what :func:`tune_ladrc` searches) the model
    reference (``reference_tau1_s``, ``reference_tau2_s``,
    ``reference_partial_fraction``, ``reference_check_samples`` =
    :data:`REFERENCE_CHECK_SAMPLES`): the law acts on the deviation from the planned
    trajectory and the planned power is fed forward. The delayed-input ESO was
    tried first: on the paper plant its best point in the same budget scored J = 117
    against 17 for the Smith structure (an earlier form of the objective), because a
    plant one sample *faster* than the model (d - 1 in the box) sets it oscillating.
    """
    h = model.sample_period_s
    wc = 10 ** x[0] / h
    lead, tf = _prefilter_of(x, h)
    ref = {}
    if len(x) == 6:
        t1, t2, frac = _reference_of(x, h)
        ref = dict(reference_tau1_s=t1, reference_tau2_s=t2, reference_partial_fraction=frac,
                   reference_check_samples=REFERENCE_CHECK_SAMPLES,
                   reference_peak_ratio=REFERENCE_PEAK_RATIO)
    return LadrcConfig(order=1, omega_c=wc, omega_o=wc * 10 ** x[1],
                       b0=10 ** x[2] * model.b1 / h, sample_period_s=h,
                       dead_time_handling='smith', delay_samples=int(model.d), model=model,
                       power_min_w=power_min_w, power_max_w=power_max_w,
                       setpoint_lead=lead, setpoint_filter_s=tf, name='ladrc-commissioned',
                       **ref)


#: bounds of the prefilter entries: lead 0.3 .. 10, T = h / 3 .. 30 h
PREFILTER_BOUNDS = [(-0.5, 1.0), (-0.5, 1.5)]
#: bounds of the model reference's entries: tau1, tau2 = h / 30 .. 10 h, partial 0.5 .. 1
REFERENCE_BOUNDS = [(-1.5, 1.0), (-1.5, 1.0), (0.5, 1.0)]
FEEDBACK_BOUNDS = [(-2.0, math.log10(30.0)), (math.log10(0.1), math.log10(30.0)),
                   (math.log10(0.3), 2.0)]
#: the 2-DOF LADRC of the setpoint prefilter (the commissioned structure before the model
#: reference; kept as a baseline structure)
PREFILTER_LADRC_BOUNDS = FEEDBACK_BOUNDS + PREFILTER_BOUNDS
LADRC_BOUNDS = FEEDBACK_BOUNDS + REFERENCE_BOUNDS


def pid_from_vector(x, model, power_min_w, power_max_w):
    """x = (log10 kp K, log10 Ti / h, Td / h[, prefilter (2) | model reference (3)]) ->
    PidConfig (D on the measurement), behind the same setpoint prefilter (5 entries) or
    the same model reference (6 entries, :class:`ReferencedConfig`) as the LADRC."""
    h = model.sample_period_s
    kp = 10 ** x[0] / model.gain_k_per_w
    cfg = PidConfig(kp=kp, ti_s=10 ** x[1] * h, td_s=max(0.0, x[2]) * h, sample_period_s=h,
                    power_min_w=power_min_w, power_max_w=power_max_w, name='pid-searched')
    if len(x) == 6:
        t1, t2, frac = _reference_of(x, h)
        return ReferencedConfig(cfg, model, t1, t2, frac, REFERENCE_CHECK_SAMPLES,
                                REFERENCE_PEAK_RATIO)
    if len(x) < 5:
        return cfg
    lead, tf = _prefilter_of(x, h)
    return PrefilteredConfig(cfg, lead, tf)


PID_FEEDBACK_BOUNDS = [(-2.0, 1.0), (math.log10(0.3), 2.0), (0.0, 3.0)]
PREFILTER_PID_BOUNDS = PID_FEEDBACK_BOUNDS + PREFILTER_BOUNDS
PID_BOUNDS = PID_FEEDBACK_BOUNDS + REFERENCE_BOUNDS


def _search(from_vector, bounds, model, rise_k, pmin, pmax, seed, budget, seeds_x=()):
    from scipy.optimize import differential_evolution, minimize
    b = dict(SEARCH_BUDGET, **(budget or {}))
    nfev = [0]

    lo_b = np.array([lo for lo, _ in bounds])
    hi_b = np.array([hi for _, hi in bounds])

    def obj(x):
        nfev[0] += 1
        x = np.clip(x, lo_b, hi_b)       # the polish may step outside
        try:
            cfg = from_vector(x, model, pmin, pmax)
        except ValueError:
            return 1e6
        return commissioning_objective(lambda: controller_from_config(cfg), model, rise_k,
                                       pmin, pmax)

    init = 'latinhypercube'
    if seeds_x:
        rng = np.random.default_rng(seed)
        n_pop = b['popsize'] * len(bounds)
        lo = np.array([lo for lo, _ in bounds])
        hi = np.array([hi for _, hi in bounds])
        pop = lo + rng.random((n_pop, len(bounds))) * (hi - lo)
        for i, xs in enumerate(seeds_x[:n_pop]):
            pop[i] = np.clip(xs, lo, hi)
        init = pop
    res = differential_evolution(obj, bounds, seed=seed, maxiter=b['maxiter'],
                                 popsize=b['popsize'], tol=b['tol'], polish=False, init=init)
    x, fun = res.x, float(res.fun)
    if b['polish_evaluations']:
        nm = minimize(obj, x, method='Nelder-Mead',
                      options=dict(maxfev=b['polish_evaluations'], xatol=1e-4, fatol=1e-4))
        if nm.fun < fun:
            x, fun = np.clip(nm.x, lo_b, hi_b), float(nm.fun)
    return from_vector(x, model, pmin, pmax), {'x': [float(v) for v in x], 'objective': fun,
                                                'evaluations': nfev[0], 'seed': seed}


#: start points of the model reference's entries (log10 tau1 / h, log10 tau2 / h,
#: partial fraction): the best points of the first searches on the paper plant's
#: identified model (check after 2 and after 1 sample) and a slow, plain plan
REFERENCE_STARTS = ((-1.006, -1.235, 0.528), (-0.055, -0.905, 0.567), (0.3, 0.3, 0.8))


def tune_ladrc(model, rise_k, power_min_w, power_max_w, seed=0, budget=None, structure='reference'):
    """Search an order-1 Smith-predictor LADRC for ``model`` with the objective.

    ``structure``: 'reference' (the model reference, 6 entries: what the commissioning
    uses) or 'prefilter' (the setpoint prefilter, 5 entries: the structure before).
    Returns (LadrcConfig, info dict with ``objective``, ``evaluations``, ``x``, ``seconds``).
    """
    t0 = time.perf_counter()
    # start points: the named robust and fast tunings applied to this model (and their
    # feedback with the reference's start points)
    if structure == 'prefilter':
        starts = [(math.log10(4.214), math.log10(37.9 / 4.214), math.log10(4.214), 0.0, 0.0),
                  (-0.034, 1.058, 0.717, 0.0, 0.0), (0.29, 0.91, 0.79, -0.49, 0.79)]
        bounds = PREFILTER_LADRC_BOUNDS
    else:
        starts = [(0.432, 1.141, 1.284) + REFERENCE_STARTS[0],
                  (0.893, 0.223, 1.7) + REFERENCE_STARTS[1],
                  (math.log10(4.214), math.log10(37.9 / 4.214), math.log10(4.214))
                  + REFERENCE_STARTS[2]]
        bounds = LADRC_BOUNDS
    cfg, info = _search(ladrc_from_vector, bounds, model, rise_k, power_min_w,
                        power_max_w, seed, budget, seeds_x=starts)
    info['seconds'] = time.perf_counter() - t0
    return cfg, info


def tune_pid(model, rise_k, power_min_w, power_max_w, seed=0, budget=None,
             structure='reference'):
    """Search a PID (D on the measurement) with the same objective, budget and
    ``structure`` (:func:`tune_ladrc`; the same reference start points, the SIMC
    gains as the feedback's start)."""
    t0 = time.perf_counter()
    simc = simc_pid(model)
    h = model.sample_period_s
    fb = (math.log10(max(simc.kp * model.gain_k_per_w, 1e-2)),
          math.log10(max(simc.ti_s or h, 0.3 * h) / h), 0.0)
    if structure == 'prefilter':
        starts, bounds = [fb + (0.0, 0.0)], PREFILTER_PID_BOUNDS
    else:
        starts, bounds = [fb + r for r in REFERENCE_STARTS], PID_BOUNDS
    cfg, info = _search(pid_from_vector, bounds, model, rise_k, power_min_w, power_max_w,
                        seed, budget, seeds_x=starts)
    info['seconds'] = time.perf_counter() - t0
    return cfg, info


def _scored(entries, model, rise_k, power_min_w, power_max_w):
    out = {}
    for name, cfg, info in entries:
        j, det = commissioning_objective(lambda: controller_from_config(cfg), model, rise_k,
                                         power_min_w, power_max_w, details=True)
        out[name] = {'config': cfg, 'objective': j, 'details': det, 'search': info}
    return out


def commissioned_ladrc(model, rise_k, power_min_w, power_max_w, seed=0, budget=None):
    """{'ladrc': {...}}: the searched LADRC scored with the objective (as in :func:`compare`)."""
    lad, li = tune_ladrc(model, rise_k, power_min_w, power_max_w, seed, budget)
    return _scored([('ladrc', lad, li)], model, rise_k, power_min_w, power_max_w)


def baselines(model, rise_k, power_min_w, power_max_w, seed=0, budget=None):
    """The three baselines scored with the objective (the PID searched with the same budget
    and prefilter); independent of the LADRC search, so it can run beside it."""
    pid, pi_ = tune_pid(model, rise_k, power_min_w, power_max_w, seed, budget)
    return _scored([('pid_searched', pid, pi_),
                    ('pi_simc', simc_pi(model, power_min_w, power_max_w), {}),
                    ('pi_smith_imc', smith_pi(model, power_min_w, power_max_w), {})],
                   model, rise_k, power_min_w, power_max_w)


def compare(model, rise_k, power_min_w, power_max_w, seed=0, budget=None):
    """The commissioned LADRC and the three baselines, each scored with the objective.

    Returns {name: {'config': cfg, 'objective': J, 'details': dict, ...}}.
    """
    out = commissioned_ladrc(model, rise_k, power_min_w, power_max_w, seed, budget)
    out.update(baselines(model, rise_k, power_min_w, power_max_w, seed, budget))
    return out


__all__ = ['floor_s', 'undershoot_pct', 'horizon_samples',
           'simulate_model', 'commissioning_objective', 'SmithPiConfig', 'SmithPredictorPi',
           'simc_pi', 'smith_pi', 'tune_ladrc', 'tune_pid', 'compare', 'baselines',
           'commissioned_ladrc', 'controller_from_config',
           'ladrc_from_vector', 'pid_from_vector', 'SEARCH_BUDGET',
           'PrefilteredConfig', 'ReferencedConfig']
