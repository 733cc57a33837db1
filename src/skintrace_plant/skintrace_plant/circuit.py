"""The Fig. 3 equivalent circuit: cable and pipe wall in series, at one frequency.

:class:`HeatTracingCircuit` (impedances, operating point, field profile) and
:class:`OperatingPoint` (the supply quantities it returns).
"""

from dataclasses import asdict, dataclass
import math

import numpy as np
from scipy import special

from .conductors import (external_inductance_h_per_m, propagation_constant,
                         solid_conductor_impedance_ohm_per_m, thick_wall_resistance_ohm,
                         tube_impedance_ohm_per_m)
from .line_data import (CABLE_CONDUCTIVITY_S_PER_M, CABLE_RADIUS_M, CABLE_RELATIVE_PERMEABILITY,
                        LINE_LENGTH_M, MU0_H_PER_M, PAPER_CURRENT_A, PIPE_CONDUCTIVITY_S_PER_M,
                        PIPE_INNER_RADIUS_M, PIPE_OUTER_RADIUS_M, PIPE_RELATIVE_PERMEABILITY)
from .validation import as_float_array, require_nonnegative, require_positive

PIPE_MODELS = ('tube', 'thick_wall')


@dataclass(frozen=True)
class OperatingPoint:
    """Supply quantities of the series cable-pipe loop at one frequency.

    All quantities are rms phasor magnitudes; ``power_w`` is the heat
    generated in the line (pipe plus cable).
    """

    frequency_hz: float
    current_a: float
    supply_voltage_v: float
    resistance_ohm: float
    reactance_ohm: float
    impedance_ohm: float
    power_factor: float
    power_w: float
    reactive_power_var: float
    apparent_power_va: float
    pipe_power_w: float
    cable_power_w: float

    def describe(self):
        return asdict(self)


@dataclass(frozen=True)
class HeatTracingCircuit:
    """The cable-in-pipe loop of Fig. 3: cable and pipe wall in series.

    ``Z = R_pipe + R_cable + j (X_pipe + X_cable + X_ext)`` where X_pipe and
    X_cable are internal reactances and ``X_ext = omega mu0/(2 pi) ln(r_in/a)``
    is the coaxial gap (optional). Distributed capacitance, the stainless
    braid and the semiconductor sheath are neglected.

    Parameters
    ----------
    pipe_inner_radius_m, pipe_outer_radius_m : float > 0
        Pipe bore and outer radius [m]; paper 0.0265 and 0.031.
    pipe_conductivity_s_per_m : float > 0
        Steel conductivity [S/m]; paper 6.29e6.
    pipe_relative_permeability : float > 0
        Steel relative permeability [-]; paper 760.
    cable_radius_m : float > 0
        Copper conductor radius [m]; paper 0.0031.
    cable_conductivity_s_per_m : float > 0
        [S/m]; paper 58e6.
    cable_relative_permeability : float > 0
        [-]; paper 1.
    length_m : float > 0
        Heated length [m]; paper 1000.
    include_external_inductance : bool
        Add the coaxial gap inductance to the reactance (default True).
    pipe_model : {'tube', 'thick_wall'}
        ``'tube'`` (default): :func:`tube_impedance_ohm_per_m`, valid at any
        frequency including DC; ``'thick_wall'``: ``(1 + j) rho/(2 pi r_in delta)``,
        valid for ``delta << wall`` only (f > 0).
    """

    pipe_inner_radius_m: float = PIPE_INNER_RADIUS_M
    pipe_outer_radius_m: float = PIPE_OUTER_RADIUS_M
    pipe_conductivity_s_per_m: float = PIPE_CONDUCTIVITY_S_PER_M
    pipe_relative_permeability: float = PIPE_RELATIVE_PERMEABILITY
    cable_radius_m: float = CABLE_RADIUS_M
    cable_conductivity_s_per_m: float = CABLE_CONDUCTIVITY_S_PER_M
    cable_relative_permeability: float = CABLE_RELATIVE_PERMEABILITY
    length_m: float = LINE_LENGTH_M
    include_external_inductance: bool = True
    pipe_model: str = 'tube'

    def __post_init__(self):
        for name in ('pipe_inner_radius_m', 'pipe_outer_radius_m', 'pipe_conductivity_s_per_m',
                     'pipe_relative_permeability', 'cable_radius_m',
                     'cable_conductivity_s_per_m', 'cable_relative_permeability', 'length_m'):
            require_positive(name, getattr(self, name))
        if self.pipe_outer_radius_m <= self.pipe_inner_radius_m:
            raise ValueError('pipe_outer_radius_m must be larger than pipe_inner_radius_m')
        if self.cable_radius_m >= self.pipe_inner_radius_m:
            raise ValueError('cable_radius_m must be smaller than pipe_inner_radius_m')
        if self.pipe_model not in PIPE_MODELS:
            raise ValueError(f'pipe_model must be one of {PIPE_MODELS}, got {self.pipe_model!r}')

    # impedances of the whole length [ohm]
    def pipe_impedance_ohm(self, frequency_hz):
        """Internal impedance of the pipe wall over the length [ohm]."""
        if self.pipe_model == 'thick_wall':
            r = thick_wall_resistance_ohm(frequency_hz, self.pipe_inner_radius_m,
                                          self.pipe_conductivity_s_per_m,
                                          self.pipe_relative_permeability, self.length_m)
            return complex(r, r)
        return self.length_m * tube_impedance_ohm_per_m(
            frequency_hz, self.pipe_inner_radius_m, self.pipe_outer_radius_m,
            self.pipe_conductivity_s_per_m, self.pipe_relative_permeability)

    def cable_impedance_ohm(self, frequency_hz):
        """Internal impedance of the copper cable over the length [ohm]."""
        return self.length_m * solid_conductor_impedance_ohm_per_m(
            frequency_hz, self.cable_radius_m, self.cable_conductivity_s_per_m,
            self.cable_relative_permeability)

    def external_reactance_ohm(self, frequency_hz):
        """``omega L_ext`` of the coaxial gap over the length [ohm] (0 if excluded)."""
        f = require_nonnegative('frequency_hz', frequency_hz)
        if not self.include_external_inductance:
            return 0.0
        return (2 * math.pi * f * self.length_m
                * external_inductance_h_per_m(self.pipe_inner_radius_m, self.cable_radius_m))

    def impedance_ohm(self, frequency_hz):
        """Loop impedance ``R + jX`` [ohm]."""
        return (self.pipe_impedance_ohm(frequency_hz) + self.cable_impedance_ohm(frequency_hz)
                + 1j * self.external_reactance_ohm(frequency_hz))

    def resistance_ohm(self, frequency_hz):
        """Loop resistance (pipe + cable) [ohm]; the DC resistance at f = 0."""
        return (self.pipe_impedance_ohm(frequency_hz).real
                + self.cable_impedance_ohm(frequency_hz).real)

    def operating_point(self, frequency_hz, current_a=None, voltage_v=None):
        """Supply voltage, current, power factor and power at ``frequency_hz``.

        Parameters
        ----------
        frequency_hz : float >= 0
            f [Hz].
        current_a : float >= 0, optional
            Loop current [A rms]. Give exactly one of current and voltage.
        voltage_v : float >= 0, optional
            Supply voltage at the feed end [V rms].

        Returns
        -------
        OperatingPoint
        """
        if (current_a is None) == (voltage_v is None):
            raise ValueError('give exactly one of current_a and voltage_v')
        f = require_nonnegative('frequency_hz', frequency_hz)
        zp = self.pipe_impedance_ohm(f)
        zc = self.cable_impedance_ohm(f)
        z = zp + zc + 1j * self.external_reactance_ohm(f)
        if current_a is not None:
            i = require_nonnegative('current_a', current_a)
            v = i * abs(z)
        else:
            v = require_nonnegative('voltage_v', voltage_v)
            i = v / abs(z)
        p = i * i * z.real
        q = i * i * z.imag
        return OperatingPoint(
            frequency_hz=f, current_a=i, supply_voltage_v=v, resistance_ohm=z.real,
            reactance_ohm=z.imag, impedance_ohm=abs(z), power_factor=z.real / abs(z),
            power_w=p, reactive_power_var=q, apparent_power_va=v * i,
            pipe_power_w=i * i * zp.real, cable_power_w=i * i * zc.real)

    def field_profile(self, r_m, frequency_hz, current_a=PAPER_CURRENT_A):
        """|H| and |B| along a radius of the loop (like the paper's Fig. 2).

        Cable (``r <= a``): ``H = I/(2 pi a) I1(c r)/I1(c a)``; oil gap:
        ``I / (2 pi r)``; pipe wall: the exact tube solution with
        ``H(r_in) = I/(2 pi r_in)``, ``H(r_out) = 0``; outside: 0 (the two
        currents cancel). ``B = mu0 mur |H|`` with the local mur.

        Parameters
        ----------
        r_m : array_like >= 0
            Radii from the axis [m].
        frequency_hz : float >= 0
            f [Hz].
        current_a : float >= 0
            Loop current [A rms].

        Returns
        -------
        h_a_per_m, b_t : ndarray
            |H| [A/m] and |B| [T] (rms).
        """
        r = np.atleast_1d(as_float_array('r_m', r_m, 0.0))
        f = require_nonnegative('frequency_hz', frequency_hz)
        i = require_nonnegative('current_a', current_a)
        a, ri, ro = self.cable_radius_m, self.pipe_inner_radius_m, self.pipe_outer_radius_m
        h = np.zeros(r.shape, dtype=complex)
        mur = np.ones(r.shape)
        cab = r <= a
        gap = (r > a) & (r < ri)
        wall = (r >= ri) & (r <= ro)
        h[gap] = i / (2 * math.pi * r[gap])
        mur[cab] = self.cable_relative_permeability
        mur[wall] = self.pipe_relative_permeability
        if f == 0.0:
            h[cab] = i * r[cab] / (2 * math.pi * a * a)
            rw = r[wall]
            h[wall] = i / (2 * math.pi * rw) * (ro * ro - rw * rw) / (ro * ro - ri * ri)
        else:
            cc = propagation_constant(f, self.cable_conductivity_s_per_m,
                                       self.cable_relative_permeability)
            rc = r[cab]
            h[cab] = (i / (2 * math.pi * a) * special.ive(1, cc * rc) / special.ive(1, cc * a)
                      * np.exp(cc.real * (rc - a)))
            cp = propagation_constant(f, self.pipe_conductivity_s_per_m,
                                       self.pipe_relative_permeability)
            rw = r[wall]

            def shape(x):   # [I1(cx)K1(c ro) - K1(cx)I1(c ro)] / exp(Re(c) ro - c ri)
                t1 = (special.ive(1, cp * x) * special.kve(1, cp * ro)
                      * np.exp(cp.real * (x - ro) + cp * (ri - ro)))
                t2 = special.kve(1, cp * x) * special.ive(1, cp * ro) * np.exp(-cp * (x - ri))
                return t1 - t2

            h[wall] = i / (2 * math.pi * ri) * shape(rw) / shape(ri)
        return np.abs(h), MU0_H_PER_M * mur * np.abs(h)

    def describe(self):
        return asdict(self)



__all__ = ['PIPE_MODELS', 'OperatingPoint', 'HeatTracingCircuit']
