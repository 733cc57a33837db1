"""Heat balance of the heated pipe and its discrete first-order-plus-dead-time model.

Continuous model (paper Eqs. 17-21)::

    P = G C dT/dt + K pi D L T          ->   T(s)/P(s) = k1 e^{-t0 s} / (tau s + 1)
    k1 = 1 / (K pi D L),   tau = G C / (K pi D L)

T is the temperature rise above ambient (docs/paper.md, C7).

Flow dependence (the reading used here, docs/paper.md, C8): the paper
gives G = 0.94 "kg/s", which is the mass flow rho A v at v = 0.5 m/s, and tau =
6.82 s from the identified pole only comes out with G read as that mass flow
(taken over one second). So ``tau(v) = rho A v C / (K pi D L)`` [s], the gain k1
does not depend on flow, and a faster flow gives a slower, smaller-b1 discrete
model: a1 = -exp(-h/tau) moves towards -1, b1 = k1 (1 + a1) falls. This is one
consistent reading of Fig. 9, not a statement of the paper.

Discrete model (paper Eq. 29 form, zero-order hold)::

    y(k) = -a1 y(k-1) + b1 u(k-1-d)       G(z) = b1 z^-d / (z + a1)

so an input change is seen ``d + 1`` samples later.
"""

from dataclasses import dataclass
import math

import numpy as np

from .validation import require_finite, require_nonnegative, require_positive


@dataclass(frozen=True)
class DiscreteFOPDT:
    """Discrete first-order-plus-dead-time model ``y(k) = -a1 y(k-1) + b1 u(k-1-d)``.

    Parameters
    ----------
    a1 : float in (-1, 0]
        Denominator coefficient (minus the pole) [-].
    b1 : float > 0
        Input coefficient [K/W].
    d : int >= 0
        Dead time in whole samples (total input-output delay is d + 1).
    sample_period_s : float > 0
        Sample period h [s].
    """

    a1: float
    b1: float
    d: int
    sample_period_s: float

    def __post_init__(self):
        if not (-1.0 < float(self.a1) <= 0.0) or not math.isfinite(self.a1):
            raise ValueError(f'a1 must lie in (-1, 0] (stable, non-oscillating pole), got {self.a1!r}')
        require_positive('b1', self.b1)
        if int(self.d) != self.d or self.d < 0:
            raise ValueError(f'd must be a whole number of samples >= 0, got {self.d!r}')
        require_positive('sample_period_s', self.sample_period_s)

    @property
    def pole(self):
        """Discrete pole ``-a1`` [-]."""
        return -self.a1

    @property
    def gain_k_per_w(self):
        """Steady-state gain ``b1 / (1 + a1)`` [K/W]."""
        return self.b1 / (1.0 + self.a1)

    @property
    def time_constant_s(self):
        """Equivalent continuous time constant ``-h / ln(-a1)`` [s] (0 for a1 = 0)."""
        if self.a1 == 0.0:
            return 0.0
        return -self.sample_period_s / math.log(-self.a1)

    @property
    def dead_time_s(self):
        """Dead time ``d h`` [s] (not counting the one sample of the hold)."""
        return self.d * self.sample_period_s

    def describe(self):
        return {
            'a1': self.a1, 'b1': self.b1, 'd': int(self.d),
            'sample_period_s': self.sample_period_s,
            'gain_k_per_w': self.gain_k_per_w,
            'time_constant_s': self.time_constant_s,
            'dead_time_s': self.dead_time_s,
        }


def discretize_fopdt(gain_k_per_w, time_constant_s, dead_time_s, sample_period_s):
    """Zero-order-hold discretisation of ``K e^{-L s} / (tau s + 1)``.

    Parameters
    ----------
    gain_k_per_w : float > 0
        Static gain K [K/W].
    time_constant_s : float > 0
        Time constant tau [s].
    dead_time_s : float >= 0
        Dead time L [s]; must be a whole multiple of the sample period.
    sample_period_s : float > 0
        Sample period h [s].

    Returns
    -------
    DiscreteFOPDT
        With ``a1 = -exp(-h/tau)``, ``b1 = K (1 - exp(-h/tau))``, ``d = L/h``.
    """
    k = require_positive('gain_k_per_w', gain_k_per_w)
    tau = require_positive('time_constant_s', time_constant_s)
    dead = require_nonnegative('dead_time_s', dead_time_s)
    h = require_positive('sample_period_s', sample_period_s)
    d_float = dead / h
    d = int(round(d_float))
    if abs(d_float - d) > 1e-9 * max(1.0, d_float):
        raise ValueError(
            f'dead_time_s ({dead:g} s) must be a whole multiple of sample_period_s ({h:g} s)')
    # The exact ZOH of a first-order lag, in closed form (what
    # scipy.signal.cont2discrete(..., method='zoh') returns to rounding, see
    # test_thermal.py): importing scipy.signal for it cost every process ~1 s.
    pole = math.exp(-h / tau)
    return DiscreteFOPDT(a1=-pole, b1=-k * math.expm1(-h / tau), d=d, sample_period_s=h)


@dataclass(frozen=True)
class PipeThermal:
    """Heat-balance parameters of the heated pipe (paper Sec. 3 and Sec. 5 data).

    Parameters
    ----------
    heat_transfer_w_per_m2_k : float > 0
        Total heat transfer coefficient K, oil to seawater [W/(m^2 K)]; paper 1.74.
    outer_diameter_m : float > 0
        Pipe outer diameter D [m]; paper 0.062.
    inner_radius_m : float > 0
        Pipe bore radius [m]; paper 0.0265.
    length_m : float > 0
        Heated length L [m]; paper 1000.
    oil_density_kg_per_m3 : float > 0
        Oil density [kg/m^3]; 850 makes G = 0.94 kg/s at 0.5 m/s.
    oil_heat_capacity_j_per_kg_k : float > 0
        Oil specific heat C [J/(kg K)]; 2460 gives tau = 6.8 s at 0.5 m/s.
    dead_time_s : float >= 0
        Transport/measurement dead time t0 [s]; 60 s gives the paper's d = 6 at h = 10 s.
    """

    heat_transfer_w_per_m2_k: float = 1.74
    outer_diameter_m: float = 0.062
    inner_radius_m: float = 0.0265
    length_m: float = 1000.0
    oil_density_kg_per_m3: float = 850.0
    oil_heat_capacity_j_per_kg_k: float = 2460.0
    dead_time_s: float = 60.0

    def __post_init__(self):
        for name in ('heat_transfer_w_per_m2_k', 'outer_diameter_m', 'inner_radius_m',
                     'length_m', 'oil_density_kg_per_m3', 'oil_heat_capacity_j_per_kg_k'):
            require_positive(name, getattr(self, name))
        require_nonnegative('dead_time_s', self.dead_time_s)
        if self.inner_radius_m >= self.outer_diameter_m / 2:
            raise ValueError('inner_radius_m must be smaller than outer_diameter_m / 2')

    @property
    def loss_coefficient_w_per_k(self):
        """Heat loss per kelvin of rise, ``K pi D L`` [W/K] (Eq. 18)."""
        return self.heat_transfer_w_per_m2_k * math.pi * self.outer_diameter_m * self.length_m

    @property
    def gain_k_per_w(self):
        """Static gain ``k1 = 1 / (K pi D L)`` [K/W] (Eq. 20)."""
        return 1.0 / self.loss_coefficient_w_per_k

    def heat_loss_w_per_m(self, rise_k):
        """Heat loss per metre at a temperature rise ``rise_k`` above ambient [W/m]."""
        return self.heat_transfer_w_per_m2_k * math.pi * self.outer_diameter_m * float(rise_k)

    def heat_loss_w(self, rise_k):
        """Heat loss of the whole line ``K pi D L dT`` at a rise ``rise_k`` [W] (Eq. 18)."""
        return self.loss_coefficient_w_per_k * require_finite('rise_k', rise_k)

    def power_for_rise_w(self, rise_k):
        """Heating power that holds a rise ``rise_k`` [K] in steady state [W] (Eq. 19, dT/dt = 0)."""
        return self.heat_loss_w(rise_k)

    def steady_state_rise_k(self, power_w):
        """Steady-state rise ``k1 P`` above ambient for a constant power ``power_w`` [W] [K]."""
        return self.gain_k_per_w * require_finite('power_w', power_w)

    def heat_capacity_rate_w_per_k(self, velocity_m_s):
        """``G C`` of Eq. 17 [J/K], G read as the oil mass passing in one second (module doc)."""
        return self.mass_flow_kg_per_s(velocity_m_s) * self.oil_heat_capacity_j_per_kg_k

    def rise_rate_k_per_s(self, rise_k, power_w, velocity_m_s):
        """Eq. 19 solved for the rate: ``dT/dt = (P - K pi D L T) / (G C)`` [K/s].

        Parameters
        ----------
        rise_k : float
            Temperature rise above ambient T [K].
        power_w : float
            Heating power P acting now (after the dead time) [W].
        velocity_m_s : float > 0
            Oil velocity [m/s] (sets G).
        """
        t = require_finite('rise_k', rise_k)
        p = require_finite('power_w', power_w)
        return (p - self.loss_coefficient_w_per_k * t) / self.heat_capacity_rate_w_per_k(velocity_m_s)

    def mass_flow_kg_per_s(self, velocity_m_s):
        """Oil mass flow ``rho pi r^2 v`` [kg/s] at mean velocity ``velocity_m_s`` [m/s]."""
        v = require_positive('velocity_m_s', velocity_m_s)
        return self.oil_density_kg_per_m3 * math.pi * self.inner_radius_m ** 2 * v

    def time_constant_s(self, velocity_m_s):
        """``tau = G C / (K pi D L)`` with G the mass flow (the reading in the module doc) [s]."""
        return (self.mass_flow_kg_per_s(velocity_m_s) * self.oil_heat_capacity_j_per_kg_k
                / self.loss_coefficient_w_per_k)

    def discrete(self, velocity_m_s, sample_period_s):
        """ZOH discrete model at flow ``velocity_m_s`` [m/s] and period ``sample_period_s`` [s]."""
        return discretize_fopdt(self.gain_k_per_w, self.time_constant_s(velocity_m_s),
                                self.dead_time_s, sample_period_s)


def simulate_heat_balance(thermal, time_s, power_w, velocity_m_s, initial_rise_k=0.0):
    """Exact solution of the continuous heat balance (Eqs. 19-21) for a held power.

    ``G C dT/dt + K pi D L T = P(t - t0)`` with the power held constant from
    each ``time_s[k]`` to the next (zero-order hold) and zero before
    ``time_s[0]``. The solution is exact between breakpoints (the sample
    times and the sample times shifted by the dead time t0), so for a uniform
    grid of period h with ``t0 = d h`` it equals the ZOH model of
    :func:`discretize_fopdt` to rounding.

    Parameters
    ----------
    thermal : PipeThermal
        Heat-balance data (K, D, L, C, rho, t0).
    time_s : array_like, strictly increasing
        Sample times [s].
    power_w : array_like, same length as ``time_s``
        Power applied from each sample time on [W].
    velocity_m_s : float > 0
        Oil velocity [m/s] (constant over the run).
    initial_rise_k : float
        Rise above ambient at ``time_s[0]`` [K].

    Returns
    -------
    ndarray
        Rise above ambient T at each ``time_s`` [K].
    """
    t = np.asarray(time_s, dtype=float)
    p = np.asarray(power_w, dtype=float)
    if t.ndim != 1 or t.size == 0 or p.shape != t.shape:
        raise ValueError('time_s and power_w must be 1-D arrays of the same, non-zero length')
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(p))):
        raise ValueError('time_s and power_w must be finite')
    if np.any(np.diff(t) <= 0):
        raise ValueError('time_s must be strictly increasing')
    y = require_finite('initial_rise_k', initial_rise_k)
    tau = thermal.time_constant_s(velocity_m_s)
    k1 = thermal.gain_k_per_w
    t0 = thermal.dead_time_s
    shifted = t + t0
    edges = np.union1d(t, shifted[shifted < t[-1]])
    out = np.empty_like(t)
    out[0] = y
    j = 1
    for a, b in zip(edges[:-1], edges[1:]):
        idx = np.searchsorted(t, a - t0 + 1e-9 * max(1.0, abs(a)), side='right') - 1
        u = p[idx] if idx >= 0 else 0.0
        e = math.exp(-(b - a) / tau)
        y = e * y + k1 * (1.0 - e) * u
        while j < t.size and t[j] <= b + 1e-12 * max(1.0, abs(b)):
            out[j] = y
            j += 1
    return out
