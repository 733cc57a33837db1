"""Discrete linear ADRC (current discrete ESO + linear state feedback), orders 1 and 2.

Control law (paper Eqs. 41-42, written for both orders)::

    order 1:  P = (omega_c (r - z1) - z2) / b0
    order 2:  P = (omega_c^2 (r - z1) - 2 omega_c z2 - z3) / b0

with z the current estimate of the ESO in :mod:`skintrace_control.observer`.

Dead time (the paper's plant has d = 6 samples plus the hold, i.e. 70 s, against
a 6.8 s time constant) is handled by one of three strategies, named types in
:mod:`skintrace_control.dead_time` chosen by ``LadrcConfig.dead_time_handling``
(:class:`~skintrace_control.dead_time.DeadTimeHandling`):

``'none'``
    the ESO is fed u(k-1), the paper's structure.
``'delayed_input'``
    the ESO is fed the power applied ``delay_samples`` samples earlier,
    u(k-1-d), so that its model lines up in time with the measurement.
``'smith'``
    a Smith-type predictor around the ESO: a delay-free copy of the plant model
    ``ym(k) = -a1 ym(k-1) + b1 u(k-1)`` (``LadrcConfig.model``) and the same
    copy delayed by d samples give the prediction
    ``yp(k) = y(k) + ym(k) - ym(k-d)``, which the ESO observes instead of y.
    With a perfect model the ESO sees a plant without dead time; a model error
    (D(z), another flow) appears in ``y - ym(k-d)`` and the ESO's total
    disturbance absorbs it.

Windup: the ESO, the input delay line and the predictor model are always fed
the power that was actually applied (``set_applied_power``: the commander's
power after the frequency limits and the slew limit), never the request; if
``set_applied_power`` is not called for a sample, the controller's own limited
output is used.

Two degrees of freedom: an optional setpoint prefilter
(:class:`~skintrace_control.setpoint_filter.SetpointFilter`,
``setpoint_lead`` and ``setpoint_filter_s``) shapes the setpoint before the
law sees it, so that the reference response is tuned apart from the feedback;
off by default (the law sees the setpoint itself).

The configuration lives in :mod:`skintrace_control.ladrc_config`, the named
tunings in :mod:`skintrace_control.ladrc_tunings`; their public names are
re-exported here.

Units: temperatures in degC, power in W, time in s; ``b0`` in K/(W s^order)
(K/(W s) for order 1, K/(W s^2) for order 2), omega_c and omega_o in rad/s.
"""

import copy
import dataclasses

from .control_output import DEFAULT_POWER_MAX_W, ControlOutput, make_output
from .dead_time import DEAD_TIME_HANDLING, DeadTimeHandling, make_strategy
from .ladrc_config import RETUNABLE, LadrcConfig, finite
from .ladrc_tunings import (FAST_DEFAULT_HANDLING, LADRC_PAPER, ROBUST_DEFAULT_HANDLING, TUNINGS,
                            fast_tuning, nominal_model, robust_tuning)
from .model_reference import ModelReference
from .observer import CurrentDiscreteEso
from .setpoint_filter import SetpointFilter


class Ladrc:
    """Discrete LADRC with the current ESO; see the module doc.

    Parameters
    ----------
    config : LadrcConfig

    Examples
    --------
    >>> ctl = Ladrc(robust_tuning())
    >>> ctl.reset(20.0)
    >>> out = ctl.update(20.0, 20.0)
    >>> out.power_w
    0.0
    """

    def __init__(self, config):
        if not isinstance(config, LadrcConfig):
            raise ValueError(f'config must be a LadrcConfig, got {type(config).__name__}')
        self._eso = CurrentDiscreteEso(config.order, config.omega_o, config.b0,
                                       config.sample_period_s)
        self._apply(config)
        self._initialised = False
        self._u_applied = 0.0
        self._last_setpoint = None
        # the dead-time strategy (its delay lines) is fixed for the controller's life:
        # retune() cannot change dead_time_handling, delay_samples or the model
        self._dead_time = make_strategy(config)
        # the model reference (fixed for the controller's life, like the dead time)
        self._ref = (ModelReference(config.model, config.reference_tau1_s,
                                    config.reference_tau2_s or config.reference_tau1_s,
                                    config.reference_partial_fraction,
                                    config.reference_check_samples, config.power_min_w,
                                    config.power_max_w, config.reference_peak_ratio,
                                    config.reference_ambient_c)
                     if config.reference_tau1_s > 0 else None)
        self._u_off = 0.0     # the model reference's feedforward of the last update [W]

    def _apply(self, cfg):
        """Cache what update() needs from ``cfg`` (plain attributes are the fast path)."""
        self._config = cfg
        self._order = cfg.order
        self._kpb = cfg.kp / cfg.b0
        self._kdb = cfg.kd / cfg.b0
        self._inv_b0 = 1.0 / cfg.b0
        self._pmin = float(cfg.power_min_w)
        self._pmax = float(cfg.power_max_w)
        self._ramp = (None if cfg.ramp_limit_w_per_s is None
                      else cfg.ramp_limit_w_per_s * cfg.sample_period_s)
        # the setpoint prefilter (two degrees of freedom); its state survives a retune
        if getattr(self, '_sp_filter', None) is None:
            self._sp_filter = SetpointFilter(cfg.setpoint_lead, cfg.setpoint_filter_s,
                                             cfg.sample_period_s)
        else:
            was = self._sp_active
            self._sp_filter.set_parameters(cfg.setpoint_lead, cfg.setpoint_filter_s,
                                           cfg.sample_period_s)
            if not was and self._last_setpoint is not None:
                self._sp_filter.reset(self._last_setpoint)   # switched on: no step
        self._sp_active = self._sp_filter.active

    @property
    def config(self):
        return self._config

    @property
    def observer_states(self):
        return self._eso.state

    # --- state ---------------------------------------------------------------
    def reset(self, measurement_c, applied_power_w=0.0, setpoint_c=None, earlier_power_w=()):
        """Start bumplessly: the ESO at equilibrium at ``measurement_c`` with
        ``applied_power_w`` applied (f = -b0 P), the delay line and the
        predictor model filled as if that power had been applied for ever.

        ``earlier_power_w`` [W]: the powers applied over the intervals before the
        last one, oldest first (a converter's reports): the delay line and the
        predictor model are filled from them instead, so that a change of the
        heating still inside the dead time (a converter's 0 Hz while the
        controller was away) is expected, not taken for a disturbance.

        With ``setpoint_c`` given, the disturbance estimate is then chosen so
        that the next ``update(measurement_c, setpoint_c)`` returns
        ``applied_power_w`` (before limits): no proportional kick at a non-zero
        error, the bumpless return from a sensor failure or a trip.
        """
        y = finite('measurement_c', measurement_c)
        u = finite('applied_power_w', applied_power_w)
        earlier = [finite('earlier_power_w', p) for p in earlier_power_w]
        self._u_applied = u
        self._dead_time.reset(y, u, earlier)
        self._eso.initialise(*self._dead_time.eso_start(y, u))
        self._last_setpoint = None
        self._initialised = True
        # the prefilter starts at the setpoint after a bumpless restart, at the
        # measurement otherwise (a start away from the setpoint is a shaped step)
        self._sp_filter.reset(y if setpoint_c is None else finite('setpoint_c', setpoint_c))
        # so does the model reference's plan (at rest there, with the power applied)
        self._u_off = 0.0
        if self._ref is not None:
            # a start without a setpoint is a fresh one (a bumpless restart gives it)
            self._ref.reset(y if setpoint_c is None else float(setpoint_c), u,
                            fresh=setpoint_c is None)
        if setpoint_c is not None:
            self._match_next_output(y, finite('setpoint_c', setpoint_c), u)

    def _match_next_output(self, y, r, u_target):
        """Set f so that ``update(y, r)`` returns ``u_target`` [W] before limits.

        The update is affine in the disturbance estimate, so two trial updates
        on copies give it exactly.
        """
        z = list(self._eso.state)

        def trial(f):
            c = copy.deepcopy(self)
            c._eso.set_state(z[:-1] + [f])
            return c.update(y, r).unlimited_power_w

        a, b = trial(0.0), trial(1.0)
        if a == b:
            return
        z[-1] = (a - u_target) / (a - b)
        self._eso.set_state(z)

    def set_applied_power(self, applied_power_w):
        """The power actually applied over the sample of the last update [W]."""
        p = float(applied_power_w)
        if p - p != 0.0:   # NaN or inf
            raise ValueError(f'applied_power_w must be finite, got {applied_power_w!r}')
        self._u_applied = p

    def update(self, measurement_c, setpoint_c):
        """One sample: ESO update with y(k), then the law for setpoint r(k)."""
        y = float(measurement_c)
        r = float(setpoint_c)
        if y - y != 0.0 or r - r != 0.0:   # NaN or inf
            raise ValueError(f'measurement_c and setpoint_c must be finite, got {measurement_c!r}, '
                             f'{setpoint_c!r}')
        if not self._initialised:
            self.reset(y, 0.0)
        if self._sp_active:
            r = self._sp_filter.filter(r)
        u_prev = self._u_applied
        ref = self._ref
        y_plan = u_ff = 0.0
        if ref is not None:
            # the law acts on the deviation from the plan: y - ym against the level at
            # the reset, with the power it added itself (the applied power minus the
            # feedforward of that sample)
            y_plan, u_ff = ref.step(y, r, u_prev)
            y = y - y_plan
            r = ref.level_c
            u_prev = u_prev - self._u_off
        y_eso, u_eso = self._dead_time.eso_inputs(y, u_prev)
        z = self._eso.update(y_eso, u_eso)
        if self._order == 1:
            z1, f = z
            p_term = self._kpb * (r - z1)
            d_term = 0.0
        else:
            z1, z2, f = z
            p_term = self._kpb * (r - z1)
            d_term = -self._kdb * z2
        dist_term = -f * self._inv_b0
        u = p_term + d_term + dist_term + u_ff
        lim = self._pmin if u < self._pmin else (self._pmax if u > self._pmax else u)
        ramp = self._ramp
        if ramp is not None:
            u_last = self._u_applied
            lim = min(max(lim, u_last - ramp), u_last + ramp)
        self._last_setpoint = r
        self._u_applied = lim     # until set_applied_power says otherwise
        self._u_off = u_ff
        return make_output(lim, u, lim != u, p_term, 0.0, d_term, dist_term, z, f,
                           z1 + y_plan)

    # --- run-time changes ------------------------------------------------------
    def _next_eso_input(self):
        """The input the ESO's next prediction will use (as far as it is known now)."""
        return self._dead_time.next_eso_input(self._u_applied - self._u_off)

    def _output_if_predicted(self, z, u_next, r):
        """Next sample's unlimited output if y(k+1) equals the ESO's prediction (e = 0)."""
        cfg = self._config
        h = cfg.sample_period_s
        if self._order == 1:
            z1, f = z
            z1n = z1 + h * (f + cfg.b0 * u_next)
            return self._kpb * (r - z1n) - f * self._inv_b0
        z1, z2, f = z
        a = f + cfg.b0 * u_next
        z1n = z1 + h * z2 + 0.5 * h * h * a
        z2n = z2 + h * a
        return self._kpb * (r - z1n) - self._kdb * z2n - f * self._inv_b0

    def retune(self, **changes):
        """Change omega_c, omega_o, b0 or the power limits at run time, bumplessly.

        The new configuration is validated first (ValueError with the reason;
        the old configuration is kept). Then the disturbance estimate f is
        re-chosen so that, if the next measurement is what the ESO predicts,
        the new controller's next output equals the old controller's next
        output: at steady state the output does not move at all, in a transient
        it differs from the untouched controller's only through the new
        observer gains acting on the prediction error. z1 (and z2) are kept.
        """
        bad = sorted(set(changes) - set(RETUNABLE))
        if bad:
            raise ValueError(f'cannot retune {", ".join(bad)} at run time (only '
                             f'{", ".join(RETUNABLE)}); build a new controller')
        new = dataclasses.replace(self._config, **changes)   # validates, raises ValueError
        z = list(self._eso.state)
        started = self._initialised and self._last_setpoint is not None
        if started:
            r = self._last_setpoint
            u_next = self._next_eso_input()
            u_old = self._output_if_predicted(z, u_next, r)
        self._eso.set_parameters(new.omega_o, new.b0)
        self._apply(new)
        if self._ref is not None:
            self._ref.set_power_limits(new.power_min_w, new.power_max_w)
        if started:
            # the predicted output is affine in f: u(f) = u(0) - slope f
            z0 = z[:-1] + [0.0]
            z1 = z[:-1] + [1.0]
            base = self._output_if_predicted(z0, u_next, r)
            slope = base - self._output_if_predicted(z1, u_next, r)
            z[-1] = (base - u_old) / slope
            self._eso.set_state(z)


__all__ = ['LadrcConfig', 'ControlOutput', 'Ladrc', 'LADRC_PAPER', 'robust_tuning',
           'fast_tuning', 'TUNINGS', 'nominal_model', 'DEFAULT_POWER_MAX_W',
           'DEAD_TIME_HANDLING', 'DeadTimeHandling', 'RETUNABLE', 'ROBUST_DEFAULT_HANDLING',
           'FAST_DEFAULT_HANDLING']
