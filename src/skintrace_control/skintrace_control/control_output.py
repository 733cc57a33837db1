"""What one controller update returns, shared by the LADRC and the PID.

:class:`ControlOutput` is a frozen dataclass; :func:`make_output` builds one
without the per-field ``object.__setattr__`` of the generated ``__init__``
(same object, 2-3 times cheaper: most of the cost of one LADRC update).
:data:`DEFAULT_POWER_MAX_W` is the default upper power limit of both.
"""

from dataclasses import dataclass

#: Highest power of the paper's converter: k0 f_max^2 = 0.67 * 300^2 [W].
DEFAULT_POWER_MAX_W = 0.67 * 300.0 ** 2


@dataclass(frozen=True)
class ControlOutput:
    """What one controller update produced.

    ``power_w`` is the limited request; ``unlimited_power_w`` the law before
    limits; the terms (in W) add up to ``unlimited_power_w``. For the LADRC,
    ``proportional_term_w = kp (r - z1) / b0``, ``derivative_term_w =
    -kd z2 / b0`` (order 2), ``disturbance_term_w = -f / b0`` and
    ``integral_term_w = 0`` (the disturbance term plays the integrator's
    part); ``observer_states`` is xhat(k), ``total_disturbance`` its last state
    f [K/s^order] and ``predicted_c`` the z1 the law acts on (with 'smith' the
    predicted delay-free output).
    """

    power_w: float
    unlimited_power_w: float
    limited: bool
    proportional_term_w: float
    integral_term_w: float
    derivative_term_w: float
    disturbance_term_w: float
    observer_states: tuple
    total_disturbance: float
    predicted_c: float


_new = object.__new__


def make_output(power_w, unlimited_power_w, limited, proportional_term_w, integral_term_w,
            derivative_term_w, disturbance_term_w, observer_states, total_disturbance,
            predicted_c):
    """Build a ControlOutput without the frozen dataclass's per-field object.__setattr__.

    The result is the same object the generated __init__ makes (same fields,
    equality, repr, hash, still frozen); it is 2-3 times cheaper, which is most
    of the cost of one controller update.
    """
    o = _new(ControlOutput)
    o.__dict__.update(power_w=power_w, unlimited_power_w=unlimited_power_w, limited=limited,
                      proportional_term_w=proportional_term_w, integral_term_w=integral_term_w,
                      derivative_term_w=derivative_term_w, disturbance_term_w=disturbance_term_w,
                      observer_states=observer_states, total_disturbance=total_disturbance,
                      predicted_c=predicted_c)
    return o


__all__ = ['ControlOutput', 'make_output', 'DEFAULT_POWER_MAX_W']
