"""The commissioning objective: how every searched controller is scored on an
identified model (pure numpy).

Everything works in the power domain: the commander inverts the identified
static curve, so between the controller's request P and the temperature rise
y the identified plant is linear, ``y(k+1) = -a1 y(k) + b1 P(k-d)``, with the
request limited to ``[power_min_w, power_max_w]``. The real controller classes
(:class:`~skintrace_control.ladrc.Ladrc`, :class:`~skintrace_control.pid.Pid`,
:class:`SmithPredictorPi`) run against that plant.

:func:`commissioning_objective` is the one objective every searched
controller is scored with (LADRC and PID, same budget):

- the setpoint step (rise ``rise_k`` from rest) on the box around the model:
  static gain x 0.8, 1, 1.25 and d - 1, d, d + 1 (9 plants; a box gain at
  which the setpoint is out of reach even at the largest power is left out);
- a load disturbance on the nominal model: once settled, the power reaching
  the pipe drops by 25 % of the holding power (more heat carried away).

With ``floor = (d + 1) h`` (the earliest a step can settle), ``ts`` the 2 %
settling time (the issue's band; the last crossing interpolated between
samples so that the search has a slope), ``os`` the overshoot and ``dip`` the
undershoot (largest fall back below the highest temperature reached after
the temperature first reached 90 % of the step), both in % of the step, and
the box scored by its worst case (weights and limits in
:data:`OBJECTIVE_WEIGHTS`)::

    J = ts_nom / floor + 0.5 IAE_load / (dP K floor)
        + 0.5 max(0, os_nom - 2) + 0.5 max(0, dip_nom - 1)
        + 5 max(0, max_box os - 8) + 5 max(0, max_box ts / floor - 5)
        + 0.5 max(0, max_box dip - 2)

i.e. the nominal settling time in floors, subject to the perturbed-truth
targets (overshoot <= 10 %, settling <= 6 floors) with a margin. The searched
structures have two degrees of freedom: the setpoint prefilter
(:mod:`skintrace_control.setpoint_filter`, lead and time constant) shapes the
reference path, the feedback (LADRC: omega_c, omega_o, b0; PID: kp, Ti, Td)
is searched with it.
"""

import math

import numpy as np

from .tuning_search import continuous_settling_time_s

GAIN_BOX = (0.8, 1.0, 1.25)
DELAY_BOX = (-1, 0, 1)
#: load disturbance of the objective, as a fraction of the holding power
LOAD_FRACTION = 0.25
#: Weights and limits of :func:`commissioning_objective` (module doc): the box limits sit
#: inside the targets (perturbed truth: overshoot <= 10 %, settling <= 6 floors) by a margin
#: for what the identified model does not hold (D(z), noise, the static curve's error)
OBJECTIVE_WEIGHTS = dict(load_iae=0.5, nominal_overshoot=0.5, nominal_overshoot_pct=2.0,
                         nominal_dip=0.5, nominal_dip_pct=1.0, box=5.0, box_overshoot_pct=8.0,
                         box_settling_floors=5.0, box_dip=0.5, box_dip_pct=2.0)


def floor_s(model):
    """The earliest a setpoint step can settle, ``(d + 1) h`` [s]."""
    return (int(model.d) + 1) * model.sample_period_s


def undershoot_pct(y, setpoint, initial):
    """The dip: after the temperature first reached 90 % of the step, the largest
    fall below the highest value reached so far, in % of the step (0 if none)."""
    y = np.asarray(y, dtype=float)
    span = float(setpoint) - float(initial)
    if span == 0:
        return 0.0
    z = (y - initial) / span
    hit = np.flatnonzero(z >= 0.9)
    if hit.size == 0:
        return 0.0
    z = z[hit[0]:]
    run_max = np.maximum.accumulate(np.minimum(z, 1.0))
    return float(max(0.0, np.max(run_max - z)) * 100.0)


def simulate_model(controller, model, rise_k, n, power_min_w, power_max_w, gain=1.0, d_shift=0,
                   load_at=None, load_w=0.0):
    """Closed loop of ``controller`` on the (perturbed) linear model, from rest.

    Returns (y [K rise], applied power [W]) over n samples; the load (added
    to the power reaching the pipe) acts from sample ``load_at`` on.
    """
    a = -model.a1
    b = model.b1 * gain
    d = max(0, int(model.d) + int(d_shift))
    buf = [0.0] * d
    y = 0.0
    ys = np.empty(n)
    ps = np.empty(n)
    controller.reset(0.0, 0.0)
    lo, hi = float(power_min_w), float(power_max_w)
    for k in range(n):
        ys[k] = y
        p = controller.update(y, rise_k).power_w
        p = lo if p < lo else (hi if p > hi else p)
        controller.set_applied_power(p)
        ps[k] = p
        pe = p + (load_w if load_at is not None and k >= load_at else 0.0)
        if d:
            buf.append(pe)
            pe = buf.pop(0)
        y = a * y + b * pe
    return ys, ps


def horizon_samples(model):
    """Samples of one setpoint-step run of the objective."""
    tau = model.time_constant_s / model.sample_period_s
    return int(max(40, math.ceil(8 * (model.d + 1) + 8 * tau)))


def scenario_metrics(y, rise_k, h, t0=0):
    t = (np.arange(y.size)) * h
    ts = continuous_settling_time_s(t, y, rise_k, initial=0.0)
    os_ = max(0.0, (float(np.max(y)) - rise_k) / rise_k * 100.0)
    return {'settling_time_s': ts, 'overshoot_pct': os_,
            'undershoot_pct': undershoot_pct(y, rise_k, 0.0),
            'iae': float(np.sum(np.abs(rise_k - y)) * h)}


def commissioning_objective(make_controller, model, rise_k, power_min_w, power_max_w,
                            details=False):
    """The objective (module doc) of the controller ``make_controller()`` builds.

    Parameters
    ----------
    make_controller : callable () -> controller
        A fresh controller per run (Ladrc, Pid, SmithPredictorPi, Prefiltered).
    model : DiscreteFOPDT
        Identified linear part (power in W, rise in K).
    rise_k : float > 0
        Setpoint step above the rest temperature [K].
    power_min_w, power_max_w : float
        Request limits [W].
    details : bool
        Also return the per-scenario metrics.

    Returns
    -------
    float, or (float, dict)
    """
    h = model.sample_period_s
    fl = floor_s(model)
    n = horizon_samples(model)
    k_gain = model.gain_k_per_w
    p_hold = rise_k / k_gain
    dp = LOAD_FRACTION * p_hold
    # the load run: the nominal step (its first n samples: the load acts from sample n on,
    # so they are the nominal box run, sample for sample), then the load
    y_load, _ = simulate_model(make_controller(), model, rise_k, 2 * n, power_min_w,
                               power_max_w, load_at=n, load_w=-dp)
    load_iae = float(np.sum(np.abs(rise_k - y_load[n:])) * h)
    box = {}
    for g in GAIN_BOX:
        if g * model.gain_k_per_w * power_max_w < 1.02 * rise_k and g != 1.0:
            continue   # that plant cannot reach the setpoint at all: nothing to tune for
        for ds in DELAY_BOX:
            if model.d + ds < 0:
                continue
            if g == 1.0 and ds == 0:
                y = y_load[:n]
            else:
                y, _ = simulate_model(make_controller(), model, rise_k, n, power_min_w,
                                      power_max_w, gain=g, d_shift=ds)
            box[(g, ds)] = scenario_metrics(y, rise_k, h)
    nom = box[(1.0, 0)]
    ts_box = max(m['settling_time_s'] for m in box.values())
    os_box = max(m['overshoot_pct'] for m in box.values())
    dip_box = max(m['undershoot_pct'] for m in box.values())
    w = OBJECTIVE_WEIGHTS
    j = (nom['settling_time_s'] / fl
         + w['load_iae'] * load_iae / (dp * k_gain * fl)
         + w['nominal_overshoot'] * max(0.0, nom['overshoot_pct'] - w['nominal_overshoot_pct'])
         + w['nominal_dip'] * max(0.0, nom['undershoot_pct'] - w['nominal_dip_pct'])
         + w['box'] * max(0.0, os_box - w['box_overshoot_pct'])
         + w['box'] * max(0.0, ts_box / fl - w['box_settling_floors'])
         + w['box_dip'] * max(0.0, dip_box - w['box_dip_pct']))
    if not math.isfinite(j):
        j = 1e6
    if not details:
        return j
    return j, {'nominal': nom, 'box': {f'gain x{g:g}, d{ds:+d}': m for (g, ds), m in box.items()},
               'worst_settling_time_s': ts_box, 'worst_overshoot_pct': os_box,
               'worst_undershoot_pct': dip_box, 'load_iae': load_iae, 'load_power_w': dp,
               'floor_s': fl, 'objective': j}
