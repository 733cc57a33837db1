"""simulate/build: the per-sample order, determinism, steady state, factory errors."""

import math

import numpy as np
import pytest

from skintrace_plant.simulator import PlantConfig, PlantSimulator
from skintrace_control.closed_loop import COLUMNS, build, design_model, simulate


@pytest.mark.parametrize('controller', ['ladrc', 'ladrc-paper', 'pid'])
def test_simulate_is_the_documented_loop(controller):
    """Re-run the five documented calls by hand: identical numbers (bit for bit)."""
    pc = PlantConfig(disturbance='output_noise', noise_std_c=0.3, seed=7)
    ctl, cmd = build(controller, 'robust', pc)
    tr = simulate(pc, ctl, cmd, 80.0, 300.0)
    ctl2, cmd2 = build(controller, 'robust', pc)
    sim = PlantSimulator(pc)
    ys, fs = [], []
    for k in range(30):
        y = sim.measurement()
        out = ctl2.update(y, 80.0)
        c = cmd2.command(out.power_w)
        ctl2.set_applied_power(c.expected_power_w)
        sim.step(c.frequency_hz)
        ys.append(y)
        fs.append(c.frequency_hz)
    assert np.array_equal(tr.measured_c, ys)
    assert np.array_equal(tr.frequency_hz, fs)


def test_deterministic_and_complete():
    pc = PlantConfig(disturbance='input', noise_std_c=0.2, seed=3, flow_velocity_m_s=0.8)
    runs = [simulate(pc, *build('ladrc', 'robust', pc), 80.0, 500.0) for _ in range(2)]
    for c in COLUMNS:
        a, b = getattr(runs[0], c), getattr(runs[1], c)
        assert a.shape == (50,)
        assert np.array_equal(a, b), c
    assert runs[0].observer_states.shape == (50, 2)
    assert np.array_equal(runs[0].time_s, np.arange(50) * 10.0)


def test_pid_trajectory_has_no_observer_states():
    pc = PlantConfig()
    tr = simulate(pc, *build('pid', plant_config=pc), 80.0, 100.0)
    assert tr.observer_states.shape == (10, 0)
    assert np.all(np.isnan(tr.total_disturbance))


def test_applied_power_is_the_commanded_frequency_power():
    pc = PlantConfig()
    tr = simulate(pc, *build('ladrc', 'fast', pc, slew_rate_hz_per_s=2.0), 80.0, 600.0)
    assert np.allclose(tr.applied_power_w, 0.67 * tr.frequency_hz ** 2, rtol=1e-12)
    assert np.max(np.diff(tr.frequency_hz)) <= 20.0 + 1e-9
    assert tr.command_limited[0]


def test_steady_state_199_8_hz_at_80_c():
    # docs/paper.md: 80 C on G(z) needs 26.76 kW = 0.67 f^2 -> f = 199.8 Hz
    pc = PlantConfig()
    tr = simulate(pc, *build('ladrc', 'robust', pc), 80.0, 2000.0)
    m = tr.metrics()
    assert m['final_frequency_hz'] == pytest.approx(199.83, abs=0.02)
    assert m['steady_state_frequency_hz'] == pytest.approx(199.83, abs=0.05)
    assert m['final_temperature_c'] == pytest.approx(80.0, abs=1e-3)


def test_paper_printed_inverse_delivers_1_49x_and_the_loop_runs_away():
    """docs/paper.md, C1 made concrete: f = 1.49 sqrt(P) delivers 0.67 * 1.49^2 = 1.487 times
    the request. The controller is told the true applied power (the contract), so its
    cancellation of the disturbance estimate over-compensates by 49 %: the loop runs to the
    limit instead of settling (the 'model' inverse settles: test_steady_state_199_8_hz_at_80_c)."""
    pc = PlantConfig()
    tr = simulate(pc, *build('ladrc', 'robust', pc, inverse='paper_printed'), 80.0, 2000.0)
    k = 1   # an unclipped sample
    assert tr.applied_power_w[k] / tr.power_request_w[k] == pytest.approx(1.49 ** 2 * 0.67, rel=1e-9)
    assert tr.metrics()['settling_time_s'] is None
    assert tr.true_c[-1] > 100.0


def test_setpoint_schedule():
    pc = PlantConfig()
    tr = simulate(pc, *build('ladrc', 'robust', pc), 80.0, 2000.0, setpoint_schedule=[(1000.0, 60.0)])
    assert tr.setpoint_c[99] == 80.0 and tr.setpoint_c[100] == 60.0
    assert tr.true_c[-1] == pytest.approx(60.0, abs=0.01)
    tr2 = simulate(pc, *build('ladrc', 'robust', pc), 80.0, 2000.0,
                   setpoint_schedule=lambda t: 80.0 if t < 1000.0 else 60.0)
    assert np.array_equal(tr.true_c, tr2.true_c)


@pytest.mark.parametrize('controller,tuning,match', [('mpc', 'robust', 'controller'),
                                                     ('ladrc', 'slow', 'tuning')])
def test_build_errors(controller, tuning, match):
    with pytest.raises(ValueError, match=match):
        build(controller, tuning, PlantConfig())


def test_missing_preset_is_a_clear_error():
    with pytest.raises(ValueError, match='preset'):
        build('ladrc', 'robust', PlantConfig(preset='no-such-plant'))


def test_design_model_is_nominal_whatever_the_flow():
    assert design_model(PlantConfig(flow_velocity_m_s=0.8)) == design_model(PlantConfig())
    m = design_model(PlantConfig())
    assert (m.a1, m.b1, m.d) == (pytest.approx(-0.2308), pytest.approx(0.0023), 6)


def test_csv(tmp_path):
    pc = PlantConfig()
    tr = simulate(pc, *build('ladrc', 'robust', pc), 80.0, 100.0)
    p = tmp_path / 'run.csv'
    tr.to_csv(p)
    lines = p.read_text().splitlines()
    assert lines[0].split(',')[:3] == ['time_s', 'measured_c', 'true_c']
    assert len(lines) == 11
    assert not math.isnan(float(lines[-1].split(',')[6]))
