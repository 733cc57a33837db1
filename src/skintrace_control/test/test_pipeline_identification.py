"""The line's outlet step response through the existing identification: an FOPDT,
compared with the exact transport solution and with the paper's Table 2."""

import math

import numpy as np
import pytest

from skintrace_control.identification.identify import identify
from skintrace_plant.presets import PAPER, get_preset
from skintrace_plant.simulator import PlantConfig, PlantSimulator

H_S = 60.0      # the line's time scales are hours: 60 s samples, delays up to 30 min


def _identify_at(velocity_m_s):
    pre = get_preset('pipeline')
    n = 400
    f = np.full(n, 196.0)
    f[50:], f[200:] = 230.0, 170.0
    sim = PlantSimulator(PlantConfig(preset='pipeline', sample_period_s=H_S,
                                     flow_velocity_m_s=velocity_m_s, initial_rise_k=76.0))
    for _ in range(int(40000 / H_S)):       # settle at 196 Hz
        sim.step(196.0)
    y = [sim.measurement()]
    for fk in f[:-1]:
        sim.step(fk)
        y.append(sim.measurement())
    # the rise is counted from the outlet with the heating off: at flow the warm inlet
    # oil gives the outlet an offset the Hammerstein form (y = 0 at P = 0) has no term for
    base = pre.line.zero_power_outlet_c(velocity_m_s, pre.ambient_c)
    r = identify(f, np.array(y), k0=0.67, method='lsq', window=n - 1, start=0, warmup=0,
                 d_range=(0, 30), ambient_c=base, sample_period_s=H_S,
                 a1_bounds=(-0.999, -0.001), y_init=y[0] - base,
                 nominal_velocity_m_s=velocity_m_s)
    return r, pre


@pytest.mark.parametrize('velocity_m_s', [0.5, 0.25])
def test_identified_fopdt_matches_the_transport_solution(velocity_m_s):
    r, pre = _identify_at(velocity_m_s)
    gain = r.b1 / (1.0 + r.a1)
    tau = -H_S / math.log(-r.a1)
    dead = r.d * H_S
    line = pre.line
    # the exact steady gain of even heating at this flow, by hand:
    # (1 - exp(-t_front / tau_lumped)) / (K pi D L)
    exact = -math.expm1(-line.front_time_s(velocity_m_s) / line.lumped_time_constant_s) / (
        1.74 * math.pi * 0.062 * 1000.0)
    assert gain == pytest.approx(exact, rel=0.01)
    # tau + L of an FOPDT fitted to a ramp that ends at the front time lies near
    # the two-point fit's (Smith's method on the exact response)
    k2, tau2, dead2 = line.fopdt_s(velocity_m_s)
    assert tau + dead == pytest.approx(tau2 + dead2, rel=0.25)
    assert dead > 0
    # the fit is good: residual well under the 20 K of the excitation
    assert r.rmse < 1.0
    # against the paper's model (Table 2 / the paper preset): 7 x (0.5 m/s) less gain,
    # 200 x longer time constant (docs/models.md explains both)
    paper = PAPER.discrete_model(0.5, 10.0)
    assert paper.gain_k_per_w / gain > 3.0
    assert tau / paper.time_constant_s > 100.0


def test_the_identified_row_of_docs_models_md():
    """docs/models.md's identified FOPDT at 0.5 m/s (lsq is deterministic): 4.031e-4 K/W,
    tau 1318 s, dead time 420 s, rmse 0.23 K; the two-point fit 4.032e-4 K/W, 1700 s."""
    r, pre = _identify_at(0.5)
    assert r.b1 / (1.0 + r.a1) == pytest.approx(4.031e-4, abs=5e-8)
    assert -H_S / math.log(-r.a1) == pytest.approx(1318.0, abs=1.0)
    assert r.d * H_S == 420.0
    assert r.rmse == pytest.approx(0.23, abs=0.01)
    k2, tau2, _ = pre.line.fopdt_s(0.5)
    assert k2 == pytest.approx(4.032e-4, abs=5e-8) and tau2 == pytest.approx(1700.0, abs=1.0)
