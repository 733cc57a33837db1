"""Textbook skin-effect physics of round conductors and of a tube (exact Bessel solutions).

:func:`dc_resistance_ohm_per_m`, :func:`solid_conductor_impedance_ohm_per_m`,
:func:`wire_resistance_ratio` (the handbook Rac/Rdc against x),
:func:`wire_ac_resistance_ratio`, :func:`asymptotic_resistance_ratio`, the pipe
wall (:func:`thick_wall_resistance_ohm`, :func:`tube_impedance_ohm_per_m`) and
the coaxial gap (:func:`external_inductance_h_per_m`).

Geometry: the copper cable (radius a) runs concentric inside the steel pipe
(bore r_in, outer r_out); the cable current returns through the wall, so the
current in the wall flows on its *inner* surface. The thick-wall pipe
resistance is ``rho L / (2 pi r_in delta)``; :func:`tube_impedance_ohm_per_m`
is the exact solution for a wall of any thickness (docs/paper.md).
"""

import math

import numpy as np
from scipy import special

from .line_data import MU0_H_PER_M
from .paper_equations import SQRT_J, skin_depth_m
from .validation import (as_float_array, require_nonnegative, require_positive,
                         scalar_or_array)


def propagation_constant(frequency_hz, conductivity_s_per_m, relative_permeability):
    """``c = sqrt(j omega mu sigma) = (1 + j) / delta`` [1/m]."""
    delta = skin_depth_m(frequency_hz, conductivity_s_per_m, relative_permeability)
    return (1 + 1j) / delta


def dc_resistance_ohm_per_m(radius_m, conductivity_s_per_m):
    """DC resistance of a solid round conductor, ``1 / (pi r^2 sigma)`` [ohm/m]."""
    r = require_positive('radius_m', radius_m)
    sigma = require_positive('conductivity_s_per_m', conductivity_s_per_m)
    return 1.0 / (math.pi * r * r * sigma)


def solid_conductor_impedance_ohm_per_m(frequency_hz, radius_m, conductivity_s_per_m,
                                        relative_permeability=1.0):
    """Internal impedance of a solid round conductor (exact Bessel solution).

    ``Z = c / (2 pi r sigma) I0(c r) / I1(c r)`` with ``c = (1 + j) / delta``;
    the DC resistance at f = 0.

    Parameters
    ----------
    frequency_hz : float >= 0
        f [Hz].
    radius_m : float > 0
        Conductor radius r [m].
    conductivity_s_per_m : float > 0
        sigma [S/m].
    relative_permeability : float > 0
        mur [-].

    Returns
    -------
    complex
        ``R + jX`` per metre [ohm/m] (X is the internal reactance only).
    """
    f = require_nonnegative('frequency_hz', frequency_hz)
    r = require_positive('radius_m', radius_m)
    sigma = require_positive('conductivity_s_per_m', conductivity_s_per_m)
    mur = require_positive('relative_permeability', relative_permeability)
    rdc = 1.0 / (math.pi * r * r * sigma)
    if f == 0.0:
        return complex(rdc)
    c = propagation_constant(f, sigma, mur)
    z = c * r
    if abs(z) < 1e-3:   # series: Z/Rdc = 1 + x^4/192 + j x^2/8, x = r sqrt(omega mu sigma)
        x2 = 2.0 * (r * c.real) ** 2
        return complex(rdc * (1 + x2 * x2 / 192.0), rdc * x2 / 8.0)
    return complex(c / (2 * math.pi * r * sigma) * special.ive(0, z) / special.ive(1, z))


def wire_resistance_ratio(x):
    """``Rac / Rdc`` of a solid round wire versus the handbook parameter x.

    Parameters
    ----------
    x : float or array_like >= 0
        ``x = r sqrt(omega mu sigma) = sqrt(2) r / delta`` (the "x" of the
        classic Rac/Rdc tables, e.g. Terman, Radio Engineers' Handbook, 1943).

    Returns
    -------
    float or ndarray
        ``Re[(q/2) I0(q) / I1(q)]`` with ``q = x sqrt(j)``; 1 at x = 0.
    """
    x = as_float_array('x', x, 0.0)
    xs = np.where(x < 1e-3, 1.0, x)   # avoid 0/0; small x by series below
    q = xs * SQRT_J
    ratio = (q / 2 * special.ive(0, q) / special.ive(1, q)).real
    ratio = np.where(x < 1e-3, 1.0 + x ** 4 / 192.0, ratio)
    return scalar_or_array(ratio)


def wire_ac_resistance_ratio(frequency_hz, radius_m, conductivity_s_per_m,
                             relative_permeability=1.0):
    """``Rac / Rdc`` of a solid round conductor of that radius and material."""
    z = solid_conductor_impedance_ohm_per_m(frequency_hz, radius_m, conductivity_s_per_m,
                                            relative_permeability)
    return z.real / dc_resistance_ohm_per_m(radius_m, conductivity_s_per_m)


def asymptotic_resistance_ratio(radius_over_skin_depth):
    """Large-``r/delta`` limit of ``Rac / Rdc``: ``r / (2 delta) + 1/4``."""
    a = as_float_array('radius_over_skin_depth', radius_over_skin_depth, 0.0)
    return scalar_or_array(a / 2.0 + 0.25)


# --- the pipe wall ------------------------------------------------------------
def thick_wall_resistance_ohm(frequency_hz, inner_radius_m, conductivity_s_per_m,
                              relative_permeability, length_m=1.0):
    """Thick-wall pipe resistance ``rho L / (2 pi r_in delta)`` [ohm].

    Valid for ``delta << wall`` with the current on the inner surface
    (returning through the cable inside). The internal reactance of the wall
    in the same limit equals this resistance.

    Parameters
    ----------
    frequency_hz : float > 0
        f [Hz].
    inner_radius_m : float > 0
        Pipe bore radius r_in [m].
    conductivity_s_per_m : float > 0
        sigma = 1/rho of the steel [S/m].
    relative_permeability : float > 0
        mur of the steel [-].
    length_m : float > 0
        L [m]; 1 gives ohm per metre.

    Examples
    --------
    >>> round(thick_wall_resistance_ohm(200, 0.0265, 6.29e6, 760, 1000.0), 3)
    1.855
    """
    require_positive('frequency_hz', frequency_hz)
    ri = require_positive('inner_radius_m', inner_radius_m)
    sigma = require_positive('conductivity_s_per_m', conductivity_s_per_m)
    length = require_positive('length_m', length_m)
    delta = skin_depth_m(frequency_hz, sigma, relative_permeability)
    return length / (sigma * 2.0 * math.pi * ri * delta)


def tube_impedance_ohm_per_m(frequency_hz, inner_radius_m, outer_radius_m,
                             conductivity_s_per_m, relative_permeability):
    """Exact internal impedance of a tube with its current on the inner surface.

    The wall ``r_in <= r <= r_out`` carries the return current of a conductor
    inside it (``H(r_in) = I / (2 pi r_in)``, ``H(r_out) = 0``). With
    ``c = (1 + j)/delta``, ``a = c r_in``, ``b = c r_out``::

        Z = c / (2 pi r_in sigma) [I0(a) K1(b) + I1(b) K0(a)] / [I1(b) K1(a) - I1(a) K1(b)]

    It tends to ``(1 + j) / (2 pi r_in sigma delta)`` (the thick-wall value)
    for ``delta << r_out - r_in`` and to ``1 / (pi sigma (r_out^2 - r_in^2))``
    at f = 0.

    Parameters
    ----------
    frequency_hz : float >= 0
        f [Hz].
    inner_radius_m, outer_radius_m : float > 0, inner < outer
        Bore and outer radius of the pipe [m].
    conductivity_s_per_m : float > 0
        sigma [S/m].
    relative_permeability : float > 0
        mur [-].

    Returns
    -------
    complex
        ``R + jX`` per metre [ohm/m] (internal reactance of the wall only).
    """
    f = require_nonnegative('frequency_hz', frequency_hz)
    ri = require_positive('inner_radius_m', inner_radius_m)
    ro = require_positive('outer_radius_m', outer_radius_m)
    if ro <= ri:
        raise ValueError(f'outer_radius_m ({ro:g}) must be larger than inner_radius_m ({ri:g})')
    sigma = require_positive('conductivity_s_per_m', conductivity_s_per_m)
    mur = require_positive('relative_permeability', relative_permeability)
    rdc = 1.0 / (math.pi * sigma * (ro * ro - ri * ri))
    if f == 0.0:
        return complex(rdc)
    c = propagation_constant(f, sigma, mur)
    a, b = c * ri, c * ro
    if abs(b) < 1e-4:
        return complex(rdc)
    # ive(v, z) = I_v(z) exp(-Re z), kve(v, z) = K_v(z) exp(z); divide through by exp(Re b - a)
    e = np.exp((a.real + a) - (b.real + b))
    num = special.ive(0, a) * special.kve(1, b) * e + special.ive(1, b) * special.kve(0, a)
    den = special.ive(1, b) * special.kve(1, a) - special.ive(1, a) * special.kve(1, b) * e
    return complex(c / (2.0 * math.pi * ri * sigma) * num / den)


def external_inductance_h_per_m(pipe_inner_radius_m, cable_radius_m):
    """Inductance of the coaxial gap ``mu0 / (2 pi) ln(r_in / a)`` [H/m]."""
    ri = require_positive('pipe_inner_radius_m', pipe_inner_radius_m)
    a = require_positive('cable_radius_m', cable_radius_m)
    if a >= ri:
        raise ValueError(f'cable_radius_m ({a:g}) must be smaller than pipe_inner_radius_m ({ri:g})')
    return MU0_H_PER_M / (2.0 * math.pi) * math.log(ri / a)



__all__ = ['propagation_constant', 'dc_resistance_ohm_per_m',
           'solid_conductor_impedance_ohm_per_m', 'wire_resistance_ratio',
           'wire_ac_resistance_ratio', 'asymptotic_resistance_ratio', 'thick_wall_resistance_ohm',
           'tube_impedance_ohm_per_m', 'external_inductance_h_per_m']
