"""Summaries used by ``skintrace em``, ``skintrace design`` and the docs.

:func:`power_comparison` (k0 f^2 against Eq. 16 against ``I^2 R_ac(f)``) and
:func:`em_summary` (everything ``skintrace em`` reports; its keys are a contract).
"""

import math

from .circuit import HeatTracingCircuit
from .conductors import thick_wall_resistance_ohm, wire_ac_resistance_ratio
from .line_data import (CABLE_CONDUCTIVITY_S_PER_M, CABLE_RADIUS_M, LINE_LENGTH_M,
                        PAPER_CURRENT_A, PIPE_CONDUCTIVITY_S_PER_M, PIPE_INNER_RADIUS_M,
                        PIPE_OUTER_RADIUS_M, PIPE_RELATIVE_PERMEABILITY)
from .nonlinearity import PAPER_K0_W_PER_HZ2
from .paper_equations import (check_reading, eq13_14_impedance_ohm, flux_coefficients,
                              k0_eq16, kelvin_argument, skin_depth_m, total_flux_wb)
from .validation import require_nonnegative, require_positive


def power_comparison(frequency_hz, current_a=PAPER_CURRENT_A, circuit=None,
                     bessel_argument='paper', k0_w_per_hz2=PAPER_K0_W_PER_HZ2):
    """Heating power at ``frequency_hz`` by the three routes, side by side.

    Returns a dict with ``paper_k0_power_w`` (``k0 f^2``, k0 = 0.67),
    ``k0_eq16`` and ``eq16_power_w`` (Eq. 16 literally, ``k0_eq16 f^2``),
    ``physical_power_w`` (``I^2 R_ac(f)``, tube + cable) and
    ``physical_k0_equivalent`` (``physical_power_w / f^2``) [W, W/Hz^2].
    """
    f = require_positive('frequency_hz', frequency_hz)
    c = HeatTracingCircuit() if circuit is None else circuit
    i = require_nonnegative('current_a', current_a)
    delta = skin_depth_m(f, c.pipe_conductivity_s_per_m, c.pipe_relative_permeability)
    m, n = flux_coefficients(c.pipe_inner_radius_m / delta, bessel_argument)
    k0 = k0_eq16(c.pipe_conductivity_s_per_m, c.pipe_relative_permeability,
                 c.pipe_inner_radius_m, m, n, c.length_m, i)
    p_phys = i * i * c.resistance_ohm(f)
    return {'frequency_hz': f, 'current_a': i,
            'paper_k0_w_per_hz2': k0_w_per_hz2, 'paper_k0_power_w': k0_w_per_hz2 * f * f,
            'k0_eq16': k0, 'eq16_power_w': k0 * f * f,
            'physical_power_w': p_phys, 'physical_k0_equivalent': p_phys / (f * f)}


def em_summary(frequency_hz, relative_permeability=PIPE_RELATIVE_PERMEABILITY,
               conductivity_s_per_m=PIPE_CONDUCTIVITY_S_PER_M, radius_m=PIPE_INNER_RADIUS_M,
               current_a=PAPER_CURRENT_A, length_m=LINE_LENGTH_M,
               wall_thickness_m=PIPE_OUTER_RADIUS_M - PIPE_INNER_RADIUS_M,
               cable_radius_m=CABLE_RADIUS_M,
               cable_conductivity_s_per_m=CABLE_CONDUCTIVITY_S_PER_M,
               bessel_argument='paper'):
    """Everything ``skintrace em`` reports, as a plain dict (JSON keys are a contract).

    Parameters
    ----------
    frequency_hz : float > 0
        f [Hz].
    relative_permeability, conductivity_s_per_m : float > 0
        Pipe steel mur [-] and sigma [S/m].
    radius_m : float > 0
        Pipe radius r_d of Eqs. 5-16, also the bore radius of the physical model [m].
    current_a : float >= 0
        Loop current [A rms].
    length_m : float > 0
        Line length [m].
    wall_thickness_m : float > 0
        Pipe wall [m] (physical model only).
    cable_radius_m, cable_conductivity_s_per_m : float > 0
        Copper cable (physical model only).
    bessel_argument : {'paper', 'exact'}
        Reading of Eq. 10 for M, N and everything derived from them.
    """
    f = require_positive('frequency_hz', frequency_hz)
    mur = require_positive('relative_permeability', relative_permeability)
    sigma = require_positive('conductivity_s_per_m', conductivity_s_per_m)
    rd = require_positive('radius_m', radius_m)
    i = require_nonnegative('current_a', current_a)
    length = require_positive('length_m', length_m)
    wall = require_positive('wall_thickness_m', wall_thickness_m)
    check_reading(bessel_argument)
    circuit = HeatTracingCircuit(
        pipe_inner_radius_m=rd, pipe_outer_radius_m=rd + wall, pipe_conductivity_s_per_m=sigma,
        pipe_relative_permeability=mur, cable_radius_m=cable_radius_m,
        cable_conductivity_s_per_m=cable_conductivity_s_per_m, length_m=length)
    delta = skin_depth_m(f, sigma, mur)
    kr = rd / delta
    m, n = flux_coefficients(kr, bessel_argument)
    m_ex, n_ex = flux_coefficients(kr, 'exact')
    r13, x14 = eq13_14_impedance_ohm(f, rd, mur, m, n, length)
    h0 = i / (2 * math.pi * rd)
    comp = power_comparison(f, i, circuit, bessel_argument)
    op = circuit.operating_point(f, current_a=i)
    r_thick = thick_wall_resistance_ohm(f, rd, sigma, mur, length)
    zc = circuit.cable_impedance_ohm(f)
    return {
        'frequency_hz': f,
        'bessel_argument': bessel_argument,
        'skin_depth_m': delta,
        'kr': kr,
        'kelvin_argument': kelvin_argument(rd, delta, bessel_argument),
        'M': m,
        'N': n,
        'M_exact': m_ex,
        'N_exact': n_ex,
        'surface_field_a_per_m': h0,
        'flux_wb_abs': abs(total_flux_wb(h0, rd, mur, m, n)),
        'resistance_ohm_eq13': r13,
        'reactance_ohm_eq14': x14,
        'resistance_ohm_per_m_eq13': r13 / length,
        'k0_eq16': comp['k0_eq16'],
        'power_w_eq16': comp['eq16_power_w'],
        'power_w_paper_k0': comp['paper_k0_power_w'],
        'wire_ac_resistance_ratio': wire_ac_resistance_ratio(f, rd, sigma, mur),
        'pipe_resistance_ohm': r_thick,
        'pipe_resistance_ohm_tube': circuit.pipe_impedance_ohm(f).real,
        'cable_skin_depth_m': skin_depth_m(f, cable_conductivity_s_per_m, 1.0),
        'cable_resistance_ohm': zc.real,
        'power_w': comp['physical_power_w'],
        'power_w_thick_wall': i * i * (r_thick + zc.real),
        'k0_physical_equivalent': comp['physical_k0_equivalent'],
        'current_a': i,
        'length_m': length,
        'supply_voltage_v': op.supply_voltage_v,
        'power_factor': op.power_factor,
        'loop_reactance_ohm': op.reactance_ohm,
    }


__all__ = ['power_comparison', 'em_summary']
