"""The plant step function: bit-exact paper model, D(z) readings, noise, flow steps.

docs/paper.md: G(z) = 0.0023 z^-6 /
(z - 0.2308), i.e. y(k) = 0.2308 y(k-1) + 0.0023 P(k-7), P = 0.67 f^2 (Eqs.
28-29); D(z) = 1 + 0.5 z^-1 read at the input (steady gain x1.5) or as the
colouring of white output noise (lag-1 autocorrelation 0.5 / (1 + 0.5^2) = 0.4),
C5.
"""


import numpy as np
import pytest

from skintrace_plant.presets import PAPER, get_preset  # noqa: E402
from skintrace_plant.simulator import PlantConfig, PlantSimulator, make_simulator  # noqa: E402


def reference_paper(freqs):
    """y(k) = 0.2308 y(k-1) + 0.0023 P(k-7), written out independently of the simulator."""
    p = [0.67 * f * f for f in freqs]
    y = [0.0]
    for k in range(1, len(freqs) + 1):
        y.append(0.2308 * y[k - 1] + 0.0023 * (p[k - 7] if k - 7 >= 0 else 0.0))
    return np.array(y[1:])


def test_paper_preset_bit_exact_against_difference_equation():
    rng = np.random.default_rng(2024)
    freqs = list(rng.uniform(0.0, 300.0, 120)) + [0.0, 300.0, 199.8, 12.5] * 5
    sim = PlantSimulator(PlantConfig(preset='paper'))
    assert sim.measurement() == 0.0
    _, meas = sim.run_open_loop(freqs)
    ref = reference_paper(freqs)
    assert np.array_equal(meas, ref)                  # bit for bit
    assert sim.true_temperature_c() == ref[-1]


def test_first_response_after_seven_samples():
    sim = PlantSimulator(PlantConfig())
    out = [sim.step(200.0) and sim.measurement() for _ in range(8)]
    assert out[:6] == [0.0] * 6
    assert out[6] == pytest.approx(0.0023 * 0.67 * 200.0 ** 2, rel=1e-14)   # 61.64 K


def test_step_record_and_clipping():
    sim = PlantSimulator(PlantConfig())
    rec = sim.step(400.0)
    assert rec.clipped and rec.frequency_hz == 300.0 and rec.commanded_frequency_hz == 400.0
    assert rec.power_w == pytest.approx(0.67 * 300.0 ** 2)
    rec = sim.step(-3.0)
    assert rec.clipped and rec.frequency_hz == 0.0 and rec.power_w == 0.0
    assert rec.step == 1 and rec.time_s == 10.0
    with pytest.raises(ValueError, match='NaN'):
        sim.step(float('nan'))


def _steady(disturbance, f=150.0, n=200):
    sim = PlantSimulator(PlantConfig(disturbance=disturbance))
    for _ in range(n):
        sim.step(f)
    return sim.true_temperature_c()


def test_input_disturbance_raises_steady_state_by_1_5():
    assert _steady('input') / _steady('none') == pytest.approx(1.5, rel=1e-12)


def test_input_disturbance_effective_power():
    sim = PlantSimulator(PlantConfig(disturbance='input'))
    r0 = sim.step(100.0)
    r1 = sim.step(200.0)
    assert r0.effective_power_w == r0.power_w                     # P(-1) = 0
    assert r1.effective_power_w == pytest.approx(r1.power_w + 0.5 * r0.power_w, rel=1e-14)


def _noise(disturbance, seed=7, n=20000, std=1.0):
    sim = PlantSimulator(PlantConfig(disturbance=disturbance, noise_std_c=std, seed=seed))
    _, meas = sim.run_open_loop([0.0] * n)        # f = 0: the output is the noise alone
    return meas


def _lag1(x):
    return float(np.corrcoef(x[:-1], x[1:])[0, 1])


def test_output_noise_lag1_autocorrelation_0_4():
    x = _noise('output_noise')
    # standard error of a lag-1 estimate ~ 1/sqrt(n) = 0.007; tolerance 0.03
    assert _lag1(x) == pytest.approx(0.4, abs=0.03)
    assert float(np.corrcoef(x[:-2], x[2:])[0, 1]) == pytest.approx(0.0, abs=0.03)
    assert np.var(x) == pytest.approx(1.25, rel=0.05)            # 1 + 0.5^2


def test_white_noise_has_no_lag1_correlation():
    x = _noise('none')
    assert _lag1(x) == pytest.approx(0.0, abs=0.03)
    assert np.std(x) == pytest.approx(1.0, rel=0.05)


def test_seeds_reproducible_and_distinct():
    a = _noise('output_noise', seed=1, n=200, std=0.3)
    b = _noise('output_noise', seed=1, n=200, std=0.3)
    c = _noise('output_noise', seed=2, n=200, std=0.3)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_flow_step_changes_a1_b1_mid_run():
    freqs = [150.0] * 30
    sim = PlantSimulator(PlantConfig(velocity_steps=((100.0, 0.8),)))
    m05, m08 = PAPER.discrete_model(0.5, 10.0), PAPER.discrete_model(0.8, 10.0)
    assert m08.a1 < m05.a1 and m08.b1 < m05.b1
    recs, meas = sim.run_open_loop(freqs)
    assert [r.flow_velocity_m_s for r in recs[9:11]] == [0.5, 0.8]   # from t_k = 100 s on
    assert sim.model == m08
    y, ref = 0.0, []
    for k, f in enumerate(freqs):
        m = m05 if k < 10 else m08
        y = -m.a1 * y + m.b1 * (0.67 * freqs[k - 6] * freqs[k - 6] if k >= 6 else 0.0)
        ref.append(y)
    np.testing.assert_allclose(meas, ref, rtol=1e-13)


def test_set_flow_velocity_and_errors():
    sim = PlantSimulator(PlantConfig())
    sim.set_flow_velocity(0.3)
    assert sim.flow_velocity_m_s == 0.3 and sim.model == PAPER.discrete_model(0.3, 10.0)
    with pytest.raises(ValueError, match='flow_velocity_m_s'):
        sim.set_flow_velocity(0.0)


def test_sensor_delay():
    sim = PlantSimulator(PlantConfig(sensor_delay_samples=2))
    true, meas = [], []
    for _ in range(15):
        sim.step(200.0)
        true.append(sim.true_temperature_c())
        meas.append(sim.measurement())
    assert meas[2:] == true[:-2]


def test_physical_preset_runs_from_ambient_to_80c():
    sim = make_simulator(preset='physical')
    assert sim.ambient_c == 4.0 and sim.measurement() == 4.0
    nl = get_preset('physical').nonlinearity(300.0)
    f = nl.frequency_hz(76.0 / sim.model.gain_k_per_w)
    for _ in range(60):
        sim.step(f)
    assert sim.true_temperature_c() == pytest.approx(80.0, abs=1e-6)
    sim2 = make_simulator(preset='physical')
    for _ in range(60):
        sim2.step(0.0)
    # at f = 0 the fixed 100 A still dissipates the DC power: 22.6 K above ambient
    assert sim2.true_temperature_c() - 4.0 == pytest.approx(22.6, abs=0.05)


def test_ambient_override_and_initial_rise():
    sim = PlantSimulator(PlantConfig(ambient_c=10.0, initial_rise_k=5.0))
    assert sim.measurement() == 15.0


@pytest.mark.parametrize('kwargs, name', [
    (dict(sample_period_s=0.0), 'sample_period_s'),
    (dict(flow_velocity_m_s=-0.5), 'flow_velocity_m_s'),
    (dict(noise_std_c=-1.0), 'noise_std_c'),
    (dict(f_max_hz=float('nan')), 'f_max_hz'),
    (dict(disturbance='colored'), 'disturbance'),
    (dict(sensor_delay_samples=1.5), 'sensor_delay_samples'),
    (dict(ambient_c=float('inf')), 'ambient_c'),
    (dict(velocity_steps=((-1.0, 0.5),)), 'time_s'),
    (dict(velocity_steps=((10.0, 0.0),)), 'velocity_m_s'),
])
def test_invalid_config_names_the_input(kwargs, name):
    with pytest.raises(ValueError, match=name):
        PlantConfig(**kwargs)


def test_unknown_preset():
    with pytest.raises(ValueError, match='unknown plant preset'):
        PlantSimulator(PlantConfig(preset='nope'))


def test_resume_with_the_powers_in_flight_continues_the_pipe_exactly():
    """A plant restarted beside a live loop (the fault campaign's plant kills): resumed
    from the temperature and the reported powers of the intervals before, it goes on
    as the pipe that was not restarted, bit for bit (D(z) at the input included); from
    one power for every interval in flight (resume_power_w alone) it does not when that
    history was not constant (a 0 Hz gap still in flight, seen: the resumed pipe cooled
    at once and the loop, told otherwise, overshot by 16.8 K)."""
    import random
    from skintrace_plant.simulator import PlantConfig, PlantSimulator
    pc = PlantConfig(disturbance='input')
    ref = PlantSimulator(pc)
    rng = random.Random(3)
    freqs = [rng.choice([0.0, 150.0, 163.0, 200.0]) for _ in range(60)]
    powers = [ref.step(f).power_w for f in freqs[:40]]
    t40 = ref.true_temperature_c()
    resumed = PlantSimulator(pc)
    resumed.resume(40, t40, powers[-1], powers)
    constant = PlantSimulator(pc)
    constant.resume(40, t40, powers[-1])
    a = [ref.step(f).true_temperature_c for f in freqs[40:]]
    b = [resumed.step(f).true_temperature_c for f in freqs[40:]]
    c = [constant.step(f).true_temperature_c for f in freqs[40:]]
    assert b == a
    assert max(abs(x - y) for x, y in zip(a, c)) > 1.0


def test_transmitter_resolution_rounds_the_reading():
    """resolution_c = 0.1 K: every reading is the unquantised one (same seed) rounded
    to the nearest 0.1 K; 0 leaves it alone; a negative resolution is refused."""
    raw = PlantSimulator(PlantConfig(noise_std_c=0.3, seed=4))
    q = PlantSimulator(PlantConfig(noise_std_c=0.3, seed=4, resolution_c=0.1))
    for k in range(30):
        r, m = raw.measurement(), q.measurement()
        assert abs(m - round(r * 10) / 10) < 1e-9 and abs(m - r) <= 0.05 + 1e-9
        raw.step(150.0)
        q.step(150.0)
    with pytest.raises(ValueError, match='resolution_c'):
        PlantConfig(resolution_c=-0.1)
    assert PlantConfig.from_node_parameters({'resolution_c': 0.1}).resolution_c == 0.1
