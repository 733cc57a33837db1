"""The distributed line model against what is known of it (fast, pure numpy)."""

import math

import numpy as np
import pytest

from skintrace_plant.pipeline import PipelineLine, PipelineState
from skintrace_plant.presets import get_preset
from skintrace_plant.simulator import PlantConfig, PlantSimulator

# The paper's pipe by hand: oil 850 kg/m^3 x 2460 J/(kg K) in a 26.5 mm bore, steel
# 7850 kg/m^3 x 460 J/(kg K) in the 62 x 4.5 mm wall, K = 1.74 W/(m^2 K) on D = 62 mm.
C_OIL = 850.0 * math.pi * 0.0265 ** 2 * 2460.0
C_WALL = 7850.0 * math.pi * (0.031 ** 2 - 0.0265 ** 2) * 460.0
U = 1.74 * math.pi * 0.062
TAU_S = (C_OIL + C_WALL) / U


def test_the_numbers_by_hand():
    line = PipelineLine()
    assert line.lumped_time_constant_s == pytest.approx(TAU_S, rel=1e-12)
    assert TAU_S == pytest.approx(22272.0, abs=1.0)            # 6.2 h
    assert line.mass_flow_kg_per_s(0.5) == pytest.approx(0.94, abs=0.005)   # the paper's G
    assert line.transit_time_s(0.5) == 2000.0


def test_zero_flow_no_heating_cools_as_the_lumped_body():
    line = PipelineLine()
    st = PipelineState(line, 4.0, 80.0)
    h = 60.0
    for k in range(1, int(3 * TAU_S / h) + 1):
        st.step(0.0, 0.0, h)
        expected = 4.0 + 76.0 * math.exp(-k * h / TAU_S)
        # every segment, every sample: within 1 % of the rise
        assert np.all(np.abs(st.temperatures_c - expected) <= 0.01 * (expected - 4.0))
    assert st.sensor_c('coldest') == pytest.approx(4.0 + 76.0 * math.exp(-3.0), rel=1e-3)


def test_energy_balance_closes_through_flow_changes_and_heating():
    st = PipelineState(PipelineLine(), 4.0, 30.0)
    rng = np.random.default_rng(4)
    for k in range(3000):
        v = [0.5, 0.0, 0.2, 1.3][(k // 400) % 4]
        st.step(float(rng.uniform(0.0, 60e3)), v, 10.0)
    assert st.heating_j > 0 and st.lost_j > 0 and st.carried_out_j != 0
    assert st.energy_balance_error_pct() < 0.1
    # flux by flux the balance closes at rounding level (docs/models.md: 1.3e-13 %); a
    # flux left out or counted twice over a sub-step is far above this
    assert st.energy_balance_error_pct() < 1e-9


def test_energy_balance_is_in_the_simulate_json():
    from skintrace_control.closed_loop import build, simulate
    pc = PlantConfig(preset='pipeline', flow_velocity_m_s=0.5, velocity_steps=((3000.0, 0.0),))
    ctl, cmd = build('ladrc', 'robust', pc)
    tr = simulate(pc, ctl, cmd, 60.0, 6000.0)
    assert tr.meta['line']['energy_balance_error_pct'] < 0.1
    assert tr.line_temperatures_c.shape == (600, 100)


def _outlet_run(segments, n=600, h=10.0):
    line = PipelineLine(segments=segments)
    st = PipelineState(line, 4.0, 4.0)      # a cold line, warm oil from the inlet, heating on
    out = []
    for k in range(n):
        st.step(30e3 if k < 300 else 10e3, 0.5, h)
        out.append(st.sensor_c('outlet'))
    return np.array(out)


def test_grid_refinement_halving_dx_moves_the_outlet_little():
    """The sharpest case: a cold line filled by 80 C oil, a front travelling to the
    outlet. A front is a discontinuity, smeared over a few segments by any grid,
    so the stated tolerances are: halving dx (10 m -> 5 m) moves the outlet by
    < 0.5 K on average over the run, the front's arrival (the outlet through
    42 C) by < 1 %, and the outlet after it has passed by < 0.05 K; and the
    next halving moves it less (the model converges)."""
    coarse, fine, finer = _outlet_run(100), _outlet_run(200), _outlet_run(400)

    def arrival(x):
        return int(np.argmax(x > 42.0))
    assert np.mean(np.abs(fine - coarse)) < 0.5
    assert abs(arrival(fine) - arrival(coarse)) <= 0.01 * arrival(fine)
    assert abs(fine[-1] - coarse[-1]) < 0.05
    assert np.mean(np.abs(finer - fine)) < np.mean(np.abs(fine - coarse))


def test_outlet_step_follows_the_exact_transport_solution():
    pre = get_preset('pipeline')
    sim = PlantSimulator(PlantConfig(preset='pipeline', flow_velocity_m_s=0.5, initial_rise_k=76.0))
    for _ in range(2000):
        sim.step(196.0)
    y0, dp = sim.measurement(), 0.67 * (230.0 ** 2 - 196.0 ** 2)
    got = []
    for _ in range(600):
        sim.step(230.0)
        got.append(sim.measurement() - y0)
    exact = pre.line.outlet_step_response_k_per_w(0.5, (np.arange(600) + 1) * 10.0) * dp
    assert np.max(np.abs(np.array(got) - exact)) < 0.05 * exact[-1]
    assert got[-1] == pytest.approx(exact[-1], rel=0.005)


def test_zero_flow_is_a_property_of_the_plant():
    PlantSimulator(PlantConfig(preset='pipeline', flow_velocity_m_s=0.0)).step(100.0)
    with pytest.raises(ValueError, match='flow_velocity_m_s must be > 0'):
        PlantSimulator(PlantConfig(preset='paper', flow_velocity_m_s=0.0))
    with pytest.raises(ValueError, match='flow_velocity_m_s must be > 0'):
        PlantSimulator(PlantConfig(preset='paper', velocity_steps=((100.0, 0.0),)))
    sim = PlantSimulator(PlantConfig(preset='paper'))
    with pytest.raises(ValueError, match='flow_velocity_m_s must be > 0'):
        sim.set_flow_velocity(0.0)
    assert sim.flow_velocity_m_s == 0.5


def test_sensors_at_named_positions():
    st = PipelineState(PipelineLine(), 4.0, np.linspace(80.0, 40.0, 100))
    assert st.sensor_c('inlet') == 80.0 and st.sensor_c('outlet') == 40.0
    assert st.sensor_c('coldest') == 40.0
    assert st.sensor_c('midpoint') == pytest.approx(60.0, rel=1e-12)
    assert st.sensor_c(250.0) == pytest.approx(80.0 - 40.0 * 24.5 / 99.0, rel=1e-12)
    with pytest.raises(ValueError, match='outside the line'):
        st.sensor_c(1200.0)


def test_a_stretch_with_more_loss_cools_faster_and_is_the_coldest():
    line = PipelineLine(loss_sections=((600.0, 700.0, 2.0),))
    assert line.fastest_cooling_time_constant_s == pytest.approx(TAU_S / 2.0, rel=1e-12)
    st = PipelineState(line, 4.0, 80.0)
    h = 60.0
    for k in range(1, int(TAU_S / h) + 1):
        st.step(0.0, 0.0, h)
    t = int(TAU_S / h) * h
    assert st.sensor_c(650.0) == pytest.approx(4.0 + 76.0 * math.exp(-2.0 * t / TAU_S), rel=0.01)
    assert st.sensor_c('outlet') == pytest.approx(4.0 + 76.0 * math.exp(-t / TAU_S), rel=0.01)
    assert st.sensor_c('coldest') == st.sensor_c(650.0)
    assert st.energy_balance_error_pct() < 0.1
    with pytest.raises(ValueError, match='loss section'):
        PipelineLine(loss_sections=((600.0, 1200.0, 2.0),))


def test_pipeline_model_file(tmp_path):
    path = tmp_path / 'span.yaml'
    path.write_text('model:\n  type: pipeline\n  loss_sections: [[600, 700, 2.0]]\n'
                    '  inlet_temperature_c: 70\n')
    pre = get_preset(str(path))
    assert pre.supports_zero_flow and pre.line.inlet_temperature_c == 70.0
    assert pre.line.loss_sections == ((600.0, 700.0, 2.0),)
    path.write_text('model:\n  type: pipeline\n  lenght_m: 900\n')
    with pytest.raises(ValueError, match='unknown keys lenght_m'):
        get_preset(str(path))
