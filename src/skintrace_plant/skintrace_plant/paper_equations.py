"""The paper's skin-effect equations as printed (Eqs. 3, 5, 9-10, 13-14, 16).

:func:`skin_depth_m` (Eq. 3), :func:`kelvin_argument`, :func:`kelvin_functions`,
:func:`flux_coefficients` (M, N of Eq. 10), :func:`eq5_magnetic_field_a_per_m`
(Eq. 5), :func:`total_flux_wb` (Eq. 9), :func:`eq13_14_impedance_ohm`
(Eqs. 13-14) and :func:`k0_eq16` (Eq. 16).

Readings chosen (docs/paper.md, "Electromagnetics")
----------------------------------------------------
Bessel argument
    Eq. 4 sets ``x = k r sqrt(2j)`` with ``k = 1/delta``, so the exact
    argument of ber/bei is ``sqrt(2) r / delta``; Eqs. 6-10 write
    ``ber(k r)``, dropping the ``sqrt(2)``. Every function that depends on it
    takes ``bessel_argument='paper' | 'exact'``. M, N, Eqs. 13-14 and Eq. 16
    default to ``'paper'`` (Eq. 10 exactly as printed, argument ``k r``).
    ``'exact'`` is the exact flux integral of Eq. 5,
    ``M + jN = 2 I1(q) / (q I0(q))`` with ``q = (1 + j) r / delta``, written
    in Kelvin functions of ``u = sqrt(2) r / delta``. Beyond the argument,
    the printed Eq. 10 also differs from the exact result in its Kelvin-function
    combination (Eq. 7 swaps the integrals ``int x ber x dx = x bei' x`` and
    ``int x bei x dx = -x ber' x``, and Eq. 10's M has the opposite sign of
    the ``bei' bei`` term to a rationalised Eq. 8); ``'paper'`` keeps all of
    that as printed. With the paper reading N oscillates with frequency; with
    the exact reading ``M ~ delta/r``, ``N ~ -delta/r`` for ``r >> delta``.
Units of Eqs. 13-14
    ``R = 2.22 f mu r2 M`` is dimensionally already ohm and carries no
    length. It is read here as ohm **per metre** of line and multiplied by the
    line length (the only reading in which the length enters, as for every
    other resistance of the line); the value per metre is returned as well.
Eq. 16
    ``k0 = 1/8 pi sigma mu^2 r_d^2 (M^2 + N^2) L |I|^2`` is computed literally
    (``mu = mu0 mur``, SI units). With the paper's pipe at 200 Hz, 100 A and
    1000 m it gives about 18 W/Hz^2, not the identified 0.67 W/Hz^2;
    :func:`skintrace_plant.em_summary.power_comparison` puts it next to
    ``P = I^2 R_ac(f)``.
Eq. 5
    Printed for H with ``I0``; the exact circumferential H of a round
    conductor follows ``I1`` (``I0`` is the profile of the axial current
    density). :func:`eq5_magnetic_field_a_per_m` evaluates Eq. 5 as printed;
    :meth:`skintrace_plant.circuit.HeatTracingCircuit.field_profile` uses the
    exact fields.
"""

import math

import numpy as np
from scipy import special

from .line_data import MU0_H_PER_M
from .validation import (as_float_array, require_finite, require_nonnegative, require_positive,
                         scalar_or_array)

BESSEL_ARGUMENTS = ('paper', 'exact')

SQRT_J = np.exp(0.25j * np.pi)   # sqrt(j) = e^{j pi/4}
#: Above this Kelvin-function argument the scaled complex Bessel form is used
#: (ber, bei grow like exp(u / sqrt(2)) and overflow near u = 1000).
KELVIN_DIRECT_MAX = 300.0


def check_reading(bessel_argument):
    if bessel_argument not in BESSEL_ARGUMENTS:
        raise ValueError(f'bessel_argument must be one of {BESSEL_ARGUMENTS}, '
                         f'got {bessel_argument!r}')
    return bessel_argument



# --- Eq. 3 ----------------------------------------------------------------------
def skin_depth_m(frequency_hz, conductivity_s_per_m, relative_permeability=1.0):
    """Skin depth ``delta = 1 / sqrt(pi f mu0 mur sigma)`` (paper Eq. 3).

    Parameters
    ----------
    frequency_hz : float or array_like >= 0
        Supply frequency f [Hz]; 0 gives ``inf`` (DC).
    conductivity_s_per_m : float > 0
        Electrical conductivity sigma [S/m].
    relative_permeability : float > 0
        Relative permeability mur [-].

    Returns
    -------
    float or ndarray
        Skin depth [m].

    Examples
    --------
    >>> round(skin_depth_m(200.0, 6.29e6, 760.0) * 1e3, 3)   # the paper's steel
    0.515
    """
    f = as_float_array('frequency_hz', frequency_hz, 0.0)
    sigma = require_positive('conductivity_s_per_m', conductivity_s_per_m)
    mur = require_positive('relative_permeability', relative_permeability)
    with np.errstate(divide='ignore'):
        delta = 1.0 / np.sqrt(math.pi * f * MU0_H_PER_M * mur * sigma)
    return scalar_or_array(delta)


def kelvin_argument(radius_m, skin_depth_m, bessel_argument='paper'):
    """Argument of ber/bei at ``radius_m``: ``k r`` (paper) or ``sqrt(2) k r`` (exact).

    Parameters
    ----------
    radius_m : float or array_like >= 0
        Radius r [m].
    skin_depth_m : float > 0
        Skin depth delta = 1/k [m].
    bessel_argument : {'paper', 'exact'}
        ``'paper'``: ``r / delta`` as in Eqs. 6-10; ``'exact'``:
        ``sqrt(2) r / delta``, the modulus of Eq. 4's ``x = k r sqrt(2j)``.
    """
    r = as_float_array('radius_m', radius_m, 0.0)
    delta = require_positive('skin_depth_m', skin_depth_m)
    scale = 1.0 if check_reading(bessel_argument) == 'paper' else math.sqrt(2.0)
    return scalar_or_array(scale * r / delta)


# --- Kelvin functions -------------------------------------------------------
def kelvin_functions(u):
    """``(ber, bei, ber', bei')`` of ``u``, up to a common positive factor.

    For ``u <= 300`` these are scipy.special ``ber, bei, berp, beip`` exactly.
    Above, all four are scaled by ``exp(-u / sqrt(2))`` (from
    ``ber u + j bei u = I0(u sqrt(j))`` and ``ber' u + j bei' u =
    sqrt(j) I1(u sqrt(j))`` with scipy.special.ive), which leaves every ratio
    used here (Eq. 10, Eq. 5) unchanged and avoids overflow.

    Parameters
    ----------
    u : float or array_like >= 0
        Argument [-].
    """
    u = as_float_array('u', u, 0.0)
    direct = u <= KELVIN_DIRECT_MAX
    out = [np.empty_like(u) for _ in range(4)]
    if np.any(direct):
        ud = u[direct] if u.ndim else u
        vals = (special.ber(ud), special.bei(ud), special.berp(ud), special.beip(ud))
        for o, v in zip(out, vals):
            if u.ndim:
                o[direct] = v
            else:
                o[...] = v
    if np.any(~direct):
        us = u[~direct] if u.ndim else u
        z = us * SQRT_J
        i0 = special.ive(0, z)
        i1 = SQRT_J * special.ive(1, z)
        vals = (i0.real, i0.imag, i1.real, i1.imag)
        for o, v in zip(out, vals):
            if u.ndim:
                o[~direct] = v
            else:
                o[...] = v
    return tuple(scalar_or_array(o) for o in out)


# --- Eq. 10 ---------------------------------------------------------------------
def flux_coefficients(kr, bessel_argument='paper'):
    """M and N of Eqs. 9-10 at ``k r_d = r_d / delta``.

    Parameters
    ----------
    kr : float or array_like > 0
        ``k r_d = r_d / delta``, the paper's ``k r`` at the conductor radius [-].
    bessel_argument : {'paper', 'exact'}
        ``'paper'`` (default): Eq. 10 exactly as printed, at argument ``u = k r``::

            M =  2/u (ber' ber + bei' bei) / (ber^2 + bei^2)
            N = -2/u (ber' bei + bei' ber) / (ber^2 + bei^2)

        ``'exact'``: the exact flux integral of Eq. 5,
        ``M + jN = 2 I1(q) / (q I0(q))``, ``q = (1 + j) k r``, i.e. at
        ``u = sqrt(2) k r``::

            M =  2/u (ber bei' - bei ber') / (ber^2 + bei^2)
            N = -2/u (ber ber' + bei bei') / (ber^2 + bei^2)

    Returns
    -------
    M, N : float or ndarray
        Dimensionless flux coefficients.

    Examples
    --------
    >>> m, n = flux_coefficients(51.484)          # the paper's pipe at 200 Hz
    >>> round(m, 4), round(n, 4)
    (0.0271, 0.0204)
    """
    kr = as_float_array('kr', kr, 0.0, strict=True)
    if check_reading(bessel_argument) == 'paper':
        u = kr
        b, i, bp, ip = kelvin_functions(u)
        den = b * b + i * i
        m = 2.0 / u * (bp * b + ip * i) / den
        n = -2.0 / u * (bp * i + ip * b) / den
    else:
        u = math.sqrt(2.0) * kr
        b, i, bp, ip = kelvin_functions(u)
        den = b * b + i * i
        m = 2.0 / u * (b * ip - i * bp) / den
        n = -2.0 / u * (b * bp + i * ip) / den
    return scalar_or_array(m), scalar_or_array(n)


# --- Eq. 5 ----------------------------------------------------------------------
def eq5_magnetic_field_a_per_m(r_m, radius_m, skin_depth_m, surface_field_a_per_m=1.0,
                               bessel_argument='exact'):
    """Eq. 5 as printed: ``H(r) = H0 I0(k r sqrt(2j)) / I0(k r_d sqrt(2j))``.

    Parameters
    ----------
    r_m : float or array_like, 0 <= r <= radius_m
        Radii where H is wanted [m].
    radius_m : float > 0
        Conductor radius r_d [m].
    skin_depth_m : float > 0
        Skin depth delta = 1/k [m].
    surface_field_a_per_m : float
        H0, the field at ``r = r_d`` [A/m] (``I / (2 pi r_d)`` for a current I).
    bessel_argument : {'exact', 'paper'}
        ``'exact'`` (default, Eq. 5 as printed): ``I0((1 + j) r / delta)``;
        ``'paper'``: ``ber(k r) + j bei(k r)`` as Eq. 6 writes it.

    Returns
    -------
    complex or ndarray of complex
        Phasor H(r) [A/m]; ``abs()`` gives |H|, ``mu0 mur abs()`` gives |B| [T].

    Notes
    -----
    The exact circumferential field of a round conductor is
    ``H0 I1(q r) / I1(q r_d)``; ``I0`` is the profile of the axial current
    density. Eq. 5 is kept as printed (see the module notes).
    """
    rd = require_positive('radius_m', radius_m)
    r = as_float_array('r_m', r_m, 0.0)
    if np.any(r > rd * (1 + 1e-12)):
        raise ValueError(f'r_m must lie in [0, radius_m = {rd:g}], got {r_m!r}')
    delta = require_positive('skin_depth_m', skin_depth_m)
    h0 = require_finite('surface_field_a_per_m', surface_field_a_per_m)
    q = ((1 + 1j) if check_reading(bessel_argument) == 'exact' else SQRT_J) / delta
    ratio = (special.ive(0, q * r) / special.ive(0, q * rd)
             * np.exp(q.real * (r - rd)))
    h = h0 * ratio
    return complex(h) if np.ndim(h) == 0 else h


# --- Eq. 9 ----------------------------------------------------------------------
def total_flux_wb(surface_field_a_per_m, radius_m, relative_permeability, m, n):
    """Eq. 9: ``phi = mu H0 pi r_d^2 (M + jN)`` [Wb], with ``mu = mu0 mur``.

    Parameters
    ----------
    surface_field_a_per_m : float
        H0 [A/m].
    radius_m : float > 0
        r_d [m].
    relative_permeability : float > 0
        mur [-].
    m, n : float
        M and N of :func:`flux_coefficients`.
    """
    h0 = require_finite('surface_field_a_per_m', surface_field_a_per_m)
    rd = require_positive('radius_m', radius_m)
    mur = require_positive('relative_permeability', relative_permeability)
    mu = MU0_H_PER_M * mur
    return mu * h0 * math.pi * rd * rd * complex(require_finite('M', m), require_finite('N', n))


# --- Eqs. 13-14 -----------------------------------------------------------------
def eq13_14_impedance_ohm(frequency_hz, radius_m, relative_permeability, m, n, length_m=1.0):
    """Eqs. 13-14: ``R = 2.22 f mu r2 M``, ``X = 2.22 f mu r2 N`` times the length.

    Parameters
    ----------
    frequency_hz : float > 0
        f [Hz].
    radius_m : float > 0
        r2, the pipe radius [m] (the r_d of Eq. 10).
    relative_permeability : float > 0
        mur of the pipe [-]; ``mu = mu0 mur``.
    m, n : float
        M and N of Eq. 10.
    length_m : float > 0
        Line length [m]. The printed expressions carry no length (they are
        dimensionally ohm); they are read as ohm per metre of line and
        multiplied by ``length_m`` (module notes). ``length_m=1`` gives the
        printed value.

    Returns
    -------
    resistance_ohm, reactance_ohm : float
    """
    f = require_positive('frequency_hz', frequency_hz)
    r2 = require_positive('radius_m', radius_m)
    mur = require_positive('relative_permeability', relative_permeability)
    length = require_positive('length_m', length_m)
    scale = 2.22 * f * MU0_H_PER_M * mur * r2 * length
    return scale * require_finite('M', m), scale * require_finite('N', n)


# --- Eq. 16 ---------------------------------------------------------------------
def k0_eq16(conductivity_s_per_m, relative_permeability, radius_m, m, n, length_m, current_a):
    """Eq. 16 literally: ``k0 = 1/8 pi sigma mu^2 r_d^2 (M^2 + N^2) L |I|^2`` [W/Hz^2].

    Parameters
    ----------
    conductivity_s_per_m : float > 0
        sigma of the pipe [S/m].
    relative_permeability : float > 0
        mur of the pipe [-]; ``mu = mu0 mur``.
    radius_m : float > 0
        r_d [m].
    m, n : float
        M and N of Eq. 10 (they depend on the frequency, so this "constant" does too).
    length_m : float > 0
        L [m].
    current_a : float >= 0
        |I| [A rms].

    Notes
    -----
    With the paper's numbers (200 Hz, 100 A, 1000 m, paper reading of M, N)
    this is about 18 W/Hz^2, 27 times the identified k0 = 0.67 W/Hz^2
    (docs/paper.md, C2).
    """
    sigma = require_positive('conductivity_s_per_m', conductivity_s_per_m)
    mur = require_positive('relative_permeability', relative_permeability)
    rd = require_positive('radius_m', radius_m)
    length = require_positive('length_m', length_m)
    current = require_nonnegative('current_a', current_a)
    mu = MU0_H_PER_M * mur
    m = require_finite('M', m)
    n = require_finite('N', n)
    return math.pi * sigma * mu * mu * rd * rd * (m * m + n * n) * length * current * current / 8.0



__all__ = ['BESSEL_ARGUMENTS', 'check_reading', 'skin_depth_m', 'kelvin_argument',
           'kelvin_functions', 'flux_coefficients', 'eq5_magnetic_field_a_per_m', 'total_flux_wb',
           'eq13_14_impedance_ohm', 'k0_eq16']
