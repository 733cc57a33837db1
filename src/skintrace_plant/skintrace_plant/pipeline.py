"""Distributed thermal model of the heated line: finite volumes along its length.

Pure numpy. The line of length L is cut into ``n`` equal segments of length
``dx``; each holds one temperature T_i, the oil and the steel wall of that
segment together (the heat is generated in the inner skin of the wall, in
contact with the oil, and the wall-oil coupling is fast against the hours of
a shutdown). Per metre of line::

    (c_oil + c_wall) dT/dt = q - U (T - T_sea) - m_dot c_p dT/dx

- ``c_oil = rho_oil A_bore c_p``, ``c_wall = rho_steel A_wall c_steel`` [J/(m K)];
- ``q = P / L`` [W/m]: the skin-effect heating is the loop current squared
  times the resistance per metre, and the current is the same all along the
  series loop, so the delivered power P is spread evenly;
- ``U = K pi D`` [W/(m K)], the paper's overall coefficient on the outer
  diameter (the lumped models use the same ``K pi D L``);
- ``m_dot = rho_oil A_bore v`` [kg/s]; the oil entering at x = 0 has the
  inlet temperature, the oil leaving at x = L the outlet segment's.

Because the wall is heated along with the oil, a thermal front moves at
``v c_oil / (c_oil + c_wall)``, slower than the oil. At v = 0 every segment
is the lumped body ``C dT/dt = q - U (T - T_sea)`` with the time constant
``tau = (c_oil + c_wall) / U``.

Each sample of length h is integrated in sub-steps of Courant number <= 1:
an upwind advection step with van Leer's limiter (second order on smooth
profiles, no overshoot at a front, exact transport at Courant number 1), then the
heating and loss over the sub-step solved exactly (the exponential of the
lumped equation), so zero flow gives ``exp(-t / tau)`` to rounding. The
energy that enters (heating), leaves through the insulation and is carried
across the ends is accumulated flux by flux and checked against the change
of the stored heat (:meth:`PipelineState.energy_balance_error_pct`).
"""

from dataclasses import dataclass
import math

import numpy as np

from .validation import require_finite, require_nonnegative, require_positive

#: Steel density [kg/m^3] (carbon steel, textbook value; the paper gives none).
STEEL_DENSITY_KG_PER_M3 = 7850.0
#: Steel specific heat [J/(kg K)] (carbon steel near 20-80 C, textbook value).
STEEL_HEAT_CAPACITY_J_PER_KG_K = 460.0

#: Named sensor positions; a number in metres from the inlet is accepted too.
SENSOR_NAMES = ('inlet', 'midpoint', 'outlet', 'coldest')


@dataclass(frozen=True)
class PipelineLine:
    """Data of the line (defaults: the paper's pipe, docs/models.md says where each comes from).

    Parameters
    ----------
    length_m : float > 0
        Heated length L [m]; paper 1000.
    segments : int >= 1
        Number of finite volumes.
    heat_transfer_w_per_m2_k : float > 0
        Overall coefficient K, oil to seawater, on the outer diameter [W/(m^2 K)]; paper 1.74.
    outer_diameter_m, inner_radius_m : float > 0
        Pipe outer diameter and bore radius [m]; paper 62 x 4.5 mm.
    oil_density_kg_per_m3, oil_heat_capacity_j_per_kg_k : float > 0
        Oil rho and c_p; 850 kg/m^3 gives the paper's G = 0.94 kg/s at 0.5 m/s.
    wall_density_kg_per_m3, wall_heat_capacity_j_per_kg_k : float >= 0
        Steel rho and c [J/(kg K)].
    inlet_temperature_c : float
        Temperature of the oil entering the heated length [degC]; paper 80.
    loss_sections : tuple of (start_m, end_m, factor)
        Stretches whose loss coefficient is ``factor`` times K (a free span, a
        shallow burial, gas at a high point): a segment whose centre lies in
        ``[start_m, end_m)`` takes the factor; default none (the paper's even line).
    """

    length_m: float = 1000.0
    segments: int = 100
    heat_transfer_w_per_m2_k: float = 1.74
    outer_diameter_m: float = 0.062
    inner_radius_m: float = 0.0265
    oil_density_kg_per_m3: float = 850.0
    oil_heat_capacity_j_per_kg_k: float = 2460.0
    wall_density_kg_per_m3: float = STEEL_DENSITY_KG_PER_M3
    wall_heat_capacity_j_per_kg_k: float = STEEL_HEAT_CAPACITY_J_PER_KG_K
    inlet_temperature_c: float = 80.0
    loss_sections: tuple = ()

    def __post_init__(self):
        for name in ('length_m', 'heat_transfer_w_per_m2_k', 'outer_diameter_m',
                     'inner_radius_m', 'oil_density_kg_per_m3', 'oil_heat_capacity_j_per_kg_k'):
            require_positive(name, getattr(self, name))
        require_nonnegative('wall_density_kg_per_m3', self.wall_density_kg_per_m3)
        require_nonnegative('wall_heat_capacity_j_per_kg_k', self.wall_heat_capacity_j_per_kg_k)
        require_finite('inlet_temperature_c', self.inlet_temperature_c)
        if int(self.segments) != self.segments or self.segments < 1:
            raise ValueError(f'segments must be a whole number >= 1, got {self.segments!r}')
        if self.inner_radius_m >= self.outer_diameter_m / 2:
            raise ValueError('inner_radius_m must be smaller than outer_diameter_m / 2')
        sections = []
        for item in self.loss_sections:
            try:
                a, b, f = (float(x) for x in item)
            except (TypeError, ValueError):
                raise ValueError(f'loss_sections entries are (start_m, end_m, factor), got '
                                 f'{item!r}') from None
            if not (0.0 <= a < b <= self.length_m) or not (math.isfinite(f) and f > 0):
                raise ValueError(f'loss section {item!r}: needs 0 <= start_m < end_m <= '
                                 f'length_m ({self.length_m:g}) and a factor > 0')
            sections.append((a, b, f))
        object.__setattr__(self, 'loss_sections', tuple(sections))

    def segment_loss_w_per_m_k(self):
        """``U_i`` of every segment [W/(m K)]: ``K pi D`` times its section's factor."""
        x = (np.arange(int(self.segments)) + 0.5) * self.segment_length_m
        u = np.full(x.size, self.loss_w_per_m_k)
        for a, b, f in self.loss_sections:
            u[(x >= a) & (x < b)] = self.loss_w_per_m_k * f
        return u

    @property
    def fastest_cooling_time_constant_s(self):
        """Zero-flow cooling time constant of the segment that cools fastest [s]."""
        return self.capacity_j_per_m_k / float(np.max(self.segment_loss_w_per_m_k()))

    @property
    def segment_length_m(self):
        return self.length_m / self.segments

    @property
    def bore_area_m2(self):
        return math.pi * self.inner_radius_m ** 2

    @property
    def oil_capacity_j_per_m_k(self):
        """``rho_oil A_bore c_p`` [J/(m K)]."""
        return self.oil_density_kg_per_m3 * self.bore_area_m2 * self.oil_heat_capacity_j_per_kg_k

    @property
    def wall_capacity_j_per_m_k(self):
        """``rho_steel A_wall c_steel`` [J/(m K)]."""
        area = math.pi * ((self.outer_diameter_m / 2) ** 2 - self.inner_radius_m ** 2)
        return self.wall_density_kg_per_m3 * area * self.wall_heat_capacity_j_per_kg_k

    @property
    def capacity_j_per_m_k(self):
        """Oil plus wall [J/(m K)]."""
        return self.oil_capacity_j_per_m_k + self.wall_capacity_j_per_m_k

    @property
    def loss_w_per_m_k(self):
        """``U = K pi D`` [W/(m K)]."""
        return self.heat_transfer_w_per_m2_k * math.pi * self.outer_diameter_m

    @property
    def lumped_time_constant_s(self):
        """Zero-flow cooling time constant ``(c_oil + c_wall) / U`` of the even line [s]
        (the outlet models below are the even line's; see loss_sections)."""
        return self.capacity_j_per_m_k / self.loss_w_per_m_k

    def mass_flow_kg_per_s(self, velocity_m_s):
        return self.oil_density_kg_per_m3 * self.bore_area_m2 * float(velocity_m_s)

    def transit_time_s(self, velocity_m_s):
        """Oil residence time ``L / v`` [s] (inf at v = 0)."""
        v = float(velocity_m_s)
        return math.inf if v <= 0 else self.length_m / v

    def front_time_s(self, velocity_m_s):
        """Time a thermal front takes over the line, ``L / (v c_oil / C)`` [s] (inf at 0)."""
        return self.transit_time_s(velocity_m_s) * self.capacity_j_per_m_k / self.oil_capacity_j_per_m_k

    def steady_gain_k_per_w(self, velocity_m_s):
        """Outlet rise per watt of evenly spread heating, exact PDE, steady state [K/W]."""
        tf, tl = self.front_time_s(velocity_m_s), self.lumped_time_constant_s
        return -math.expm1(-tf / tl) / (self.loss_w_per_m_k * self.length_m)

    def zero_power_outlet_c(self, velocity_m_s, ambient_c):
        """Steady outlet temperature with the heating off [degC] (the inlet's heat, cooled
        over one front time; ambient at v = 0)."""
        tf = self.front_time_s(velocity_m_s)
        return float(ambient_c) + (self.inlet_temperature_c - float(ambient_c)) * math.exp(
            -tf / self.lumped_time_constant_s)

    def outlet_step_response_k_per_w(self, velocity_m_s, time_s):
        """Outlet rise per watt after a power step at t = 0 from equilibrium (exact PDE) [K/W].

        Every parcel reaching the outlet at t has been heated for ``min(t, t_front)``.
        """
        t = np.minimum(np.asarray(time_s, dtype=float), self.front_time_s(velocity_m_s))
        return -np.expm1(-t / self.lumped_time_constant_s) / (self.loss_w_per_m_k * self.length_m)

    def fopdt_s(self, velocity_m_s):
        """First-order-plus-dead-time fit of the outlet step response (two-point method).

        Returns (gain_k_per_w, time_constant_s, dead_time_s): from the times the
        exact response reaches 28.3 % and 63.2 % of its final value,
        ``tau = 1.5 (t63 - t28)``, ``L = t63 - tau`` (Smith's method). At v = 0:
        the lumped body, ``L = 0``.
        """
        tl = self.lumped_time_constant_s
        tf = self.front_time_s(velocity_m_s)
        k = self.steady_gain_k_per_w(velocity_m_s)
        if not math.isfinite(tf):
            return k, tl, 0.0
        end = -math.expm1(-tf / tl)

        def t_at(frac):
            return -tl * math.log1p(-frac * end)
        t28, t63 = t_at(0.283), t_at(0.632)
        tau = 1.5 * (t63 - t28)
        return k, tau, max(0.0, t63 - tau)


def _face_values_c(T, inlet_c, courant):
    """Temperatures carried across the n + 1 faces over one sub-step [degC].

    Upwind with van Leer's flux limiter (second order where the profile is
    smooth, no new extrema at a front; Courant number <= 1): the face value
    is ``T_up + (1 - c)/2 phi(r) (T_down - T_up)``, ``r`` the ratio of the
    upstream to the local gradient. The inlet face carries the inlet
    temperature, the outlet face the last segment's (zero gradient outside).
    """
    ext = np.empty(T.size + 3)
    ext[:2] = inlet_c
    ext[2:-1] = T
    ext[-1] = T[-1]
    up, upup, down = ext[1:-1], ext[:-2], ext[2:]
    d_local = down - up
    d_up = up - upup
    with np.errstate(divide='ignore', invalid='ignore'):
        r = np.where(d_local != 0.0, d_up / np.where(d_local != 0.0, d_local, 1.0), 0.0)
    phi = (r + np.abs(r)) / (1.0 + np.abs(r))
    return up + 0.5 * (1.0 - courant) * phi * d_local


class PipelineState:
    """Temperatures along the line and the energy book; advanced by :meth:`step`.

    Parameters
    ----------
    line : PipelineLine
    ambient_c : float
        Seawater temperature [degC].
    initial_c : float or array_like
        Initial temperature of every segment (or per segment) [degC].
    """

    def __init__(self, line, ambient_c, initial_c):
        self.line = line
        self.ambient_c = require_finite('ambient_c', ambient_c)
        n = int(line.segments)
        t0 = np.broadcast_to(np.asarray(initial_c, dtype=float), (n,)).copy()
        if not np.all(np.isfinite(t0)):
            raise ValueError('initial_c must be finite')
        self.temperatures_c = t0
        self.positions_m = (np.arange(n) + 0.5) * line.segment_length_m
        self._cap_j_per_k = line.capacity_j_per_m_k * line.segment_length_m   # per segment
        self._u = line.segment_loss_w_per_m_k()
        self._initial_stored_j = self.stored_j()
        self.heating_j = 0.0
        self.lost_j = 0.0
        self.carried_out_j = 0.0     # out at x = L minus in at x = 0, relative to ambient
        self.time_s = 0.0

    # --- read-outs -----------------------------------------------------------
    def stored_j(self):
        """Heat stored above ambient [J]."""
        return float(self._cap_j_per_k * np.sum(self.temperatures_c - self.ambient_c))

    def sensor_c(self, position):
        """Temperature at a named position or at ``position`` metres from the inlet [degC]."""
        T = self.temperatures_c
        if position == 'outlet':
            return float(T[-1])
        if position == 'inlet':
            return float(T[0])
        if position == 'coldest':
            return float(T.min())
        if position == 'midpoint':
            position = 0.5 * self.line.length_m
        x = float(position)
        if not 0.0 <= x <= self.line.length_m:
            raise ValueError(f'sensor position {position!r} is outside the line '
                             f'(0 .. {self.line.length_m:g} m)')
        return float(np.interp(x, self.positions_m, T))

    def energy_balance_error_pct(self):
        """``100 |in - (stored change + lost + carried out)| / max(in, |terms|)`` [%]."""
        stored = self.stored_j() - self._initial_stored_j
        resid = self.heating_j - (stored + self.lost_j + self.carried_out_j)
        scale = max(abs(self.heating_j), abs(stored), abs(self.lost_j), abs(self.carried_out_j))
        return 0.0 if scale == 0.0 else 100.0 * abs(resid) / scale

    # --- the step -------------------------------------------------------------
    def step(self, power_w, velocity_m_s, dt_s):
        """Hold ``power_w`` [W] and ``velocity_m_s`` [m/s] over ``dt_s`` [s]."""
        line = self.line
        p = require_nonnegative('power_w', power_w)
        v = require_nonnegative('velocity_m_s', velocity_m_s)
        dt = require_positive('dt_s', dt_s)
        cap = line.capacity_j_per_m_k
        u = self._u
        dx = line.segment_length_m
        q = p / line.length_m
        # front speed v c_oil / C: Courant number of the sample
        courant = v * line.oil_capacity_j_per_m_k / cap * dt / dx
        n_sub = max(1, int(math.ceil(courant - 1e-12)))
        h = dt / n_sub
        c = courant / n_sub
        tau = cap / u
        decay = np.exp(-h / tau)
        rise_eq = q / u                      # steady rise of a heated, stagnant segment
        T = self.temperatures_c
        ta = self.ambient_c
        rate_oil = line.mass_flow_kg_per_s(v) * line.oil_heat_capacity_j_per_kg_k   # W/K
        t_in = line.inlet_temperature_c
        for _ in range(n_sub):
            if c > 0.0:
                flux = _face_values_c(T, t_in, c)       # n + 1 faces, inlet first
                T -= c * np.diff(flux)
                # exactly what the step moved across the ends
                self.carried_out_j += rate_oil * h * (flux[-1] - flux[0])
            excess = T - ta - rise_eq
            # the loss U dx (T - ta) integrated exactly over the sub-step
            self.lost_j += dx * float(np.sum(u * (rise_eq * h + tau * (1.0 - decay) * excess)))
            T[:] = ta + rise_eq + excess * decay
            self.heating_j += q * dx * h * T.size
        self.time_s += dt
        return self


__all__ = ['PipelineLine', 'PipelineState', 'SENSOR_NAMES', 'STEEL_DENSITY_KG_PER_M3',
           'STEEL_HEAT_CAPACITY_J_PER_KG_K']
