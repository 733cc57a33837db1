"""Controller tuning from an identified discrete FOPDT model.

:func:`simc_pid`: Skogestad's SIMC rules (S. Skogestad, "Simple analytic rules
for model reduction and PID controller tuning", J. Process Control 13 (2003)
291-309) for ``K e^{-theta s} / (tau s + 1)``::

    kc    = tau / (K (tau_c + theta))
    tau_I = min(tau, 4 (tau_c + theta))
    tau_D = 0                                   (first-order model: PI)

with the default ``tau_c = theta`` ("tight control, good robustness"). The
effective delay of the sampled loop is ``theta = d h + h / 2``: the model's
dead time plus half a sample for the zero-order hold, as SIMC recommends for
digital control.

:func:`propose_ladrc`: an LADRC for the same model,
built from the named tunings of :mod:`skintrace_control.ladrc_tunings`
(:mod:`skintrace_control.tuning_search` re-runs the search behind them).
"""

from .ladrc_tunings import TUNINGS
from .pid import PidConfig


def effective_delay_s(model):
    """SIMC's effective delay of the sampled loop, ``d h + h / 2`` [s]."""
    return model.dead_time_s + 0.5 * model.sample_period_s


def simc_pid(model, tau_c_s=None, **overrides):
    """SIMC PI for ``model`` (a DiscreteFOPDT); returns a :class:`PidConfig`.

    Parameters
    ----------
    model : DiscreteFOPDT
    tau_c_s : float > 0, optional
        Desired closed-loop time constant [s]; default theta.
    overrides : dict
        Other PidConfig fields (limits, name, ...).
    """
    k = model.gain_k_per_w
    tau = model.time_constant_s
    theta = effective_delay_s(model)
    tc = theta if tau_c_s is None else float(tau_c_s)
    if not tc > 0:
        raise ValueError(f'tau_c_s must be > 0, got {tau_c_s!r}')
    kc = tau / (k * (tc + theta)) if tau > 0 else 0.0
    ti = min(tau, 4.0 * (tc + theta))
    if tau > 0:
        cfg = dict(kp=kc, ti_s=ti, kd=0.0)
    else:  # a1 = 0: a pure delay, SIMC gives integral control ki = 1 / (K (tc + theta))
        cfg = dict(kp=0.0, ki=1.0 / (k * (tc + theta)), kd=0.0)
    cfg.update(sample_period_s=model.sample_period_s, name='pid-simc')
    cfg.update(overrides)
    return PidConfig(**cfg)


def propose_ladrc(model, tuning='robust', dead_time_handling=None, **overrides):
    """An LADRC for an identified ``model`` (DiscreteFOPDT): a named tuning applied to it.

    b0 = b0_factor * b1 / h and the delay d come from ``model`` (and, for the
    Smith predictor, the predictor model); the bandwidths are the searched
    constants of :mod:`skintrace_control.ladrc` ('fast' scales them with h).
    They were searched on the paper plant (d = 6, h = 10 s); for a model with a
    very different delay or period, re-run the search (docs/control.md).
    """
    if tuning not in TUNINGS:
        raise ValueError(f'tuning must be one of {", ".join(TUNINGS)}, got {tuning!r}')
    return TUNINGS[tuning](model, dead_time_handling=dead_time_handling, **overrides)


__all__ = ['simc_pid', 'propose_ladrc', 'effective_delay_s']
