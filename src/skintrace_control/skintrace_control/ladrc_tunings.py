"""Named LADRC tunings: the paper's controller as printed and the searched sets.

:data:`LADRC_PAPER` (Sec. 5 literally), :func:`robust_tuning`,
:func:`fast_tuning` and :data:`TUNINGS` (name -> factory). The searched numbers
are constants here, each with the :func:`skintrace_control.tuning_search.search_ladrc`
call that reproduces it; ``src/skintrace_bringup/test/test_control_targets.py``
fails when one of them no longer meets the control targets.
"""

from skintrace_plant.presets import PAPER
from skintrace_plant.thermal import discretize_fopdt

from .dead_time import DeadTimeHandling
from .ladrc_config import LadrcConfig

# --- presets -------------------------------------------------------------------

#: The paper's controller, Sec. 5, taken literally: order 2, omega_c 0.35 rad/s,
#: omega_o 0.7 rad/s (beta = exp(-7) = 0.00091; the paper rounds to 0.001),
#: b0 = 0.0023 (the discrete b1 used as a continuous gain), h = 10 s, no dead-time
#: handling. On the paper's own plant it does not settle (docs/paper.md, "Control").
LADRC_PAPER = LadrcConfig(order=2, omega_c=0.35, omega_o=0.7, b0=0.0023, sample_period_s=10.0,
                          dead_time_handling='none', name='ladrc-paper')


def nominal_model():
    """The paper plant's discrete model at the nominal 0.5 m/s and h = 10 s."""
    return PAPER.discrete_model(PAPER.nominal_velocity_m_s, PAPER.nominal_sample_period_s)


# --- named tunings ---------------------------------------------------------------
#
# All are order-1 LADRCs with b0 = b0_factor * b1 / h (the delay-free model's
# first step y(k+1) - y(k) ~ b1 u(k), read as h b0 u(k)). The numbers are the
# output of skintrace_control.tuning_search.search_ladrc (differential evolution plus a
# Nelder-Mead polish over closed-loop simulations on the paper plant, f in
# 0..300 Hz, 80 C setpoint; objective and bounds in its docstring), copied in
# full; the call that reproduces each set is given with it.
#
# 'robust': the worst 2 % settling time over D(z) at the input at 0.3, 0.4, ...,
#   0.8 m/s, with penalties for overshoot, IAE against the SIMC PID and for the
#   nominal plant (settling > 350 s, overshoot > 1 %) and the no-D(z) flows.
# 'fast': the settling time on the nominal plant only (no D(z), 0.5 m/s).
#
# Each dead-time handling has its own set; the default handling of each tuning
# is the one that measured best on its objective (docs/control.md).

#: robust, delayed-input ESO (the default robust tuning):
#: search_ladrc('robust', 'delayed_input', seed=11, popsize=15, maxiter=40) -> objective 178.2
ROBUST_DELAYED_INPUT = dict(omega_c=0.6616833321920398, omega_o=0.1761404268921328,
                            b0_factor=13.489410526884814)
#: robust, Smith predictor; its predictor model is the design model with the DC gain
#: times ``model_gain_factor`` and the time constant times ``model_tau_factor`` (searched
#: too: the D(z) plant has 1.5 x the gain and a slower step):
#: search_ladrc('robust', 'smith', seed=12, popsize=15, maxiter=40) -> objective 194.4
ROBUST_SMITH = dict(omega_c=0.34172256079202296, omega_o=0.26047534028569747,
                    b0_factor=8.827539397484925, model_gain_factor=1.6161798520883046,
                    model_tau_factor=1.9137635739749599)
#: fast, Smith predictor (the default fast tuning), scaled with h. omega_c h = b0 h / b1
#: makes the first power step 80 K / b1 (dead-beat on the model), omega_o h = 38 puts the
#: ESO poles at ~0 (a dead-beat observer): search_ladrc('fast', 'smith', seed=13) -> 69.8
FAST_SMITH = dict(omega_c_h=4.213956736810817, omega_o_h=37.898281560065165,
                  b0_factor=4.21395673610139)
#: fast, delayed-input ESO: search_ladrc('fast', 'delayed_input', seed=14) -> 85.7
FAST_DELAYED_INPUT = dict(omega_c_h=3.28404410005498, omega_o_h=116.72619912358333,
                          b0_factor=4.22700907337995)

ROBUST_DEFAULT_HANDLING = DeadTimeHandling.DELAYED_INPUT.value
FAST_DEFAULT_HANDLING = DeadTimeHandling.SMITH.value


def _handling(value):
    """The DeadTimeHandling member of ``value``; ValueError naming the tunings' choices."""
    try:
        return DeadTimeHandling(value)
    except ValueError:
        raise ValueError(f"no tuning for dead_time_handling {value!r}: choose 'delayed_input' "
                         "or 'smith'") from None


def _scaled_model(m, gain_factor, tau_factor):
    if gain_factor == 1.0 and tau_factor == 1.0:
        return m
    return discretize_fopdt(m.gain_k_per_w * gain_factor, m.time_constant_s * tau_factor,
                            m.dead_time_s, m.sample_period_s)


def _tuned(m, name, handling, omega_c, omega_o, b0_factor, predictor_model, overrides):
    cfg = dict(order=1, omega_c=omega_c, omega_o=omega_o,
               b0=b0_factor * m.b1 / m.sample_period_s, sample_period_s=m.sample_period_s,
               dead_time_handling=handling.value, delay_samples=int(m.d),
               model=predictor_model if handling is DeadTimeHandling.SMITH else None, name=name)
    cfg.update(overrides)
    return LadrcConfig(**cfg)


def robust_tuning(model=None, dead_time_handling=None, **overrides):
    """'robust': one setting for every flow (0.3-0.8 m/s), with and without D(z).

    Parameters
    ----------
    model : DiscreteFOPDT, optional
        Design model (default :func:`nominal_model`); b0 and the delay come from it.
    dead_time_handling : {'delayed_input', 'smith'}, optional
        Which searched set; default ``ROBUST_DEFAULT_HANDLING``.
    overrides : dict
        Any LadrcConfig field (limits, ...).
    """
    m = model if model is not None else nominal_model()
    handling = _handling(dead_time_handling or ROBUST_DEFAULT_HANDLING)
    if handling is DeadTimeHandling.DELAYED_INPUT:
        p = ROBUST_DELAYED_INPUT
        return _tuned(m, 'ladrc-robust', handling, p['omega_c'], p['omega_o'], p['b0_factor'],
                      None, overrides)
    if handling is DeadTimeHandling.SMITH:
        p = ROBUST_SMITH
        pm = _scaled_model(m, p['model_gain_factor'], p['model_tau_factor'])
        return _tuned(m, 'ladrc-robust-smith', handling, p['omega_c'], p['omega_o'],
                      p['b0_factor'], pm, overrides)
    raise ValueError(f"no robust tuning for dead_time_handling {handling.value!r}: choose "
                     "'delayed_input' or 'smith' (the ESO without dead-time handling does not "
                     "meet the targets; see docs/control.md)")


def fast_tuning(model=None, dead_time_handling=None, **overrides):
    """'fast': tuned for the nominal plant (no D(z), 0.5 m/s) only; see ``FAST_SMITH``."""
    m = model if model is not None else nominal_model()
    handling = _handling(dead_time_handling or FAST_DEFAULT_HANDLING)
    h = m.sample_period_s
    if handling is DeadTimeHandling.SMITH:
        p = FAST_SMITH
    elif handling is DeadTimeHandling.DELAYED_INPUT:
        p = FAST_DELAYED_INPUT
    else:
        raise ValueError(f"no fast tuning for dead_time_handling {handling.value!r}: choose "
                         "'smith' or 'delayed_input'")
    return _tuned(m, 'ladrc-fast' if handling is DeadTimeHandling.SMITH else f'ladrc-fast-{handling.value}', handling,
                  p['omega_c_h'] / h, p['omega_o_h'] / h, p['b0_factor'], m, overrides)


TUNINGS = {'robust': robust_tuning, 'fast': fast_tuning}


__all__ = ['LADRC_PAPER', 'nominal_model', 'ROBUST_DELAYED_INPUT', 'ROBUST_SMITH', 'FAST_SMITH',
           'FAST_DELAYED_INPUT', 'ROBUST_DEFAULT_HANDLING', 'FAST_DEFAULT_HANDLING',
           'robust_tuning', 'fast_tuning', 'TUNINGS']
