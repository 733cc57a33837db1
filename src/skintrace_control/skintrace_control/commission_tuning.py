"""Tuning from an identified model: the commissioning objective, the LADRC
search and three baselines from the same model (pure numpy/scipy).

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

Baselines from the same model: :func:`simc_pi` (Skogestad's SIMC PI,
tau_c = theta), :func:`smith_pi` (a PI around a Smith predictor, IMC-tuned:
kc = tau / (K lambda), Ti = tau, lambda = theta), and :func:`tune_pid` (a PID
searched with the same objective and the same differential-evolution budget as
:func:`tune_ladrc`).
"""

from dataclasses import dataclass, replace
import math
import time

import numpy as np

from skintrace_plant.thermal import DiscreteFOPDT

from .control_output import make_output as _output
from .ladrc import Ladrc, LadrcConfig
from .model_reference import ModelReference
from .pid import Pid, PidConfig
from .setpoint_filter import SetpointFilter
from .tuning import simc_pid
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


# --- the Smith-predictor PI --------------------------------------------------------
@dataclass(frozen=True)
class SmithPiConfig:
    """PI around a Smith predictor; ``model`` is the predictor's plant model."""

    kp: float
    ti_s: float
    model: DiscreteFOPDT
    power_min_w: float = 0.0
    power_max_w: float = 1e9
    name: str = 'pi-smith-imc'

    @property
    def sample_period_s(self):
        return self.model.sample_period_s

    def describe(self):
        return {'kp': self.kp, 'ti_s': self.ti_s, 'model': self.model.describe(),
                'power_min_w': self.power_min_w, 'power_max_w': self.power_max_w,
                'name': self.name}


class SmithPredictorPi:
    """The industrial dead-time compensator: PI on ``y + ym(k) - ym(k-d)``.

    ``ym`` is the delay-free model driven by the applied power; the PI
    integrator tracks the applied power (back-calculation with gain 1 per
    sample) so it does not wind up at a limit. Same interface as Ladrc/Pid.
    """

    def __init__(self, config):
        self._config = config
        self.reset(0.0, 0.0)
        self._initialised = False

    @property
    def config(self):
        return self._config

    def reset(self, measurement_c, applied_power_w=0.0, setpoint_c=None, earlier_power_w=()):
        """Bumpless start; ``earlier_power_w`` [W] (oldest first) drives the model's
        history as in :class:`~skintrace_control.dead_time.SmithPredictor`."""
        from collections import deque
        m = self._config.model
        u = float(applied_power_w)
        earlier = [float(p) for p in earlier_power_w]
        self._ym = m.gain_k_per_w * (earlier[0] if earlier else u)
        self._hist = deque([self._ym] * (int(m.d) + 1), maxlen=int(m.d) + 1)
        for p in earlier:
            self._ym = -m.a1 * self._ym + m.b1 * p
            self._hist.append(self._ym)
        self._i = u
        self._u = u
        self._last = None          # (e, v) of the last update
        self._initialised = True

    def set_applied_power(self, applied_power_w):
        self._u = float(applied_power_w)

    def update(self, measurement_c, setpoint_c):
        c = self._config
        m = c.model
        y = float(measurement_c)
        if not self._initialised:
            self.reset(y, 0.0)
        if self._last is not None:
            e_last, v_last = self._last
            # integrator step of the last sample plus tracking of the applied power
            self._i += c.kp * m.sample_period_s / c.ti_s * e_last + (self._u - v_last)
        self._ym = -m.a1 * self._ym + m.b1 * self._u
        self._hist.append(self._ym)          # ym(k-d) ... ym(k)
        yp = y - self._hist[0] + self._ym
        e = float(setpoint_c) - yp
        v = c.kp * e + self._i
        p = min(max(v, c.power_min_w), c.power_max_w)
        self._last = (e, v)
        self._u = p
        return _output(p, v, p != v, c.kp * e, self._i, 0.0, 0.0, (), 0.0, yp)


# --- the setpoint prefilter for any controller ------------------------------------------
class _WrapsConfig:
    """What a configuration that wraps another (``inner``) passes through unchanged."""

    @property
    def sample_period_s(self):
        return self.inner.sample_period_s

    @property
    def name(self):
        return self.inner.name

    @property
    def power_min_w(self):
        return self.inner.power_min_w

    @property
    def power_max_w(self):
        return self.inner.power_max_w


@dataclass(frozen=True)
class PrefilteredConfig(_WrapsConfig):
    """A controller configuration (``inner``: PidConfig, ...) behind the setpoint prefilter
    :class:`~skintrace_control.setpoint_filter.SetpointFilter` (what ``setpoint_lead`` and
    ``setpoint_filter_s`` give the LADRC: the searched PID gets the same freedom)."""

    inner: object
    setpoint_lead: float = 1.0
    setpoint_filter_s: float = 0.0

    def describe(self):
        return dict(self.inner.describe(), setpoint_lead=self.setpoint_lead,
                    setpoint_filter_s=self.setpoint_filter_s)


class Prefiltered:
    """``controller`` fed the prefiltered setpoint; the filter starts at the measurement
    (at the setpoint after a reset with ``setpoint_c``), as in the LADRC."""

    def __init__(self, config):
        self._config = config
        self._inner = controller_from_config(config.inner)
        self._filter = SetpointFilter(config.setpoint_lead, config.setpoint_filter_s,
                                      config.sample_period_s)
        self._started = False

    @property
    def config(self):
        return self._config

    def reset(self, measurement_c, applied_power_w=0.0, setpoint_c=None, earlier_power_w=()):
        self._filter.reset(measurement_c if setpoint_c is None else setpoint_c)
        self._started = True
        return self._inner.reset(measurement_c, applied_power_w, setpoint_c=setpoint_c,
                                 earlier_power_w=earlier_power_w)

    def set_applied_power(self, applied_power_w):
        self._inner.set_applied_power(applied_power_w)

    def update(self, measurement_c, setpoint_c):
        if not self._started:
            self.reset(measurement_c, 0.0)
        return self._inner.update(measurement_c, self._filter.filter(setpoint_c))


# --- the model reference for any controller -------------------------------------------
@dataclass(frozen=True)
class ReferencedConfig(_WrapsConfig):
    """A controller configuration (``inner``: PidConfig) behind the model reference
    :class:`~skintrace_control.model_reference.ModelReference` (what ``reference_tau1_s``,
    ``reference_tau2_s``, ``reference_partial_fraction`` and ``reference_check_samples``
    give the LADRC: the searched PID gets the same planned trajectory and feedforward)."""

    inner: object
    model: DiscreteFOPDT
    tau1_s: float
    tau2_s: float
    partial_fraction: float = 1.0
    check_samples: int = 0
    peak_ratio: float = 0.0

    def describe(self):
        return dict(self.inner.describe(), reference_tau1_s=self.tau1_s,
                    reference_tau2_s=self.tau2_s,
                    reference_partial_fraction=self.partial_fraction,
                    reference_check_samples=self.check_samples,
                    reference_peak_ratio=self.peak_ratio)


class Referenced:
    """``controller`` on the deviation from the model reference's plan, plus its
    feedforward, as :class:`~skintrace_control.ladrc.Ladrc` does with ``reference_tau1_s``.

    The inner controller runs in a shifted power domain ``w = P - u_ff + offset`` (offset
    twice the power range, its own limits wide), so that only the real limits
    ``[power_min_w, power_max_w]`` on P act, through the applied power it is told.
    """

    def __init__(self, config):
        c = config
        self._config = c
        self._lo, self._hi = float(c.inner.power_min_w), float(c.inner.power_max_w)
        span = self._hi - self._lo
        self._off = 2.0 * span + abs(self._lo)
        self._inner = controller_from_config(replace(c.inner, power_min_w=0.0,
                                                     power_max_w=6.0 * span + 4.0 * abs(self._lo)))
        self._ref = ModelReference(c.model, c.tau1_s, c.tau2_s or c.tau1_s, c.partial_fraction,
                                   c.check_samples, self._lo, self._hi, c.peak_ratio)
        self._started = False

    @property
    def config(self):
        return self._config

    def reset(self, measurement_c, applied_power_w=0.0, setpoint_c=None, earlier_power_w=()):
        level = measurement_c if setpoint_c is None else setpoint_c
        self._ref.reset(level, applied_power_w)
        self._uff = 0.0
        self._u = float(applied_power_w)
        self._started = True
        return self._inner.reset(measurement_c, self._u + self._off,
                                 setpoint_c=setpoint_c,
                                 earlier_power_w=[p + self._off for p in earlier_power_w])

    def set_applied_power(self, applied_power_w):
        self._u = float(applied_power_w)
        self._inner.set_applied_power(self._u - self._uff + self._off)

    def update(self, measurement_c, setpoint_c):
        if not self._started:
            self.reset(measurement_c, 0.0)
        y_plan, u_ff = self._ref.step(measurement_c, setpoint_c, self._u)
        out = self._inner.update(float(measurement_c) - y_plan, self._ref.level_c)
        v = out.unlimited_power_w - self._off + u_ff
        lo, hi = self._lo, self._hi
        p = lo if v < lo else (hi if v > hi else v)
        self._uff = u_ff
        self._u = p
        self._inner.set_applied_power(p - u_ff + self._off)
        return _output(p, v, p != v, out.proportional_term_w, out.integral_term_w - self._off,
                           out.derivative_term_w, 0.0, (), 0.0, float('nan'))


def simc_pi(model, power_min_w, power_max_w):
    """SIMC PI (tau_c = theta) of the model, as a :class:`Pid`-ready PidConfig."""
    base = simc_pid(model)
    return replace(base, power_min_w=power_min_w, power_max_w=power_max_w, name='pi-simc')


def smith_pi(model, power_min_w, power_max_w, lambda_s=None):
    """IMC-tuned PI around a Smith predictor on the identified model.

    kc = tau / (K lambda), Ti = max(tau, h / 2), lambda = theta = d h + h / 2 by default.
    """
    k = model.gain_k_per_w
    tau = max(model.time_constant_s, 0.5 * model.sample_period_s)
    lam = lambda_s if lambda_s else model.dead_time_s + 0.5 * model.sample_period_s
    return SmithPiConfig(kp=tau / (k * lam), ti_s=tau, model=model, power_min_w=power_min_w,
                         power_max_w=power_max_w)


def controller_from_config(cfg):
    """Ladrc / Pid / SmithPredictorPi for a config object."""
    if isinstance(cfg, LadrcConfig):
        return Ladrc(cfg)
    if isinstance(cfg, PidConfig):
        return Pid(cfg)
    if isinstance(cfg, SmithPiConfig):
        return SmithPredictorPi(cfg)
    if isinstance(cfg, PrefilteredConfig):
        return Prefiltered(cfg)
    if isinstance(cfg, ReferencedConfig):
        return Referenced(cfg)
    raise ValueError(f'unknown controller configuration {type(cfg).__name__}')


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
    against 17 for the Smith structure (the objective of 2026-12-16 02:00), because a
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
#: the 2-DOF LADRC of the setpoint prefilter (the commissioned structure until 2026-12-16)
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


__all__ = ['GAIN_BOX', 'DELAY_BOX', 'LOAD_FRACTION', 'floor_s', 'undershoot_pct',
           'simulate_model', 'commissioning_objective', 'SmithPiConfig', 'SmithPredictorPi',
           'simc_pi', 'smith_pi', 'tune_ladrc', 'tune_pid', 'compare', 'baselines',
           'commissioned_ladrc', 'controller_from_config',
           'ladrc_from_vector', 'pid_from_vector', 'SEARCH_BUDGET', 'OBJECTIVE_WEIGHTS',
           'PrefilteredConfig', 'Prefiltered']
