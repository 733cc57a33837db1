"""A parameter file as the in-process loop it describes (skintrace_bringup.scenario)."""

import os

import numpy as np
import pytest

from skintrace_bringup.scenario import load_scenario, node_parameters
from skintrace_control.closed_loop import build, simulate
from skintrace_plant.simulator import PlantConfig

TOP = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
PAPER_YAML = os.path.join(TOP, 'config', 'paper.yaml')


def test_paper_yaml_is_the_paper_scenario():
    # config/paper.yaml: paper plant, D(z) at the input, 0.5 m/s, h 10 s, LADRC robust, 80 C
    sc = load_scenario(PAPER_YAML)
    assert sc.plant.preset == 'paper' and sc.plant.disturbance == 'input'
    assert (sc.plant.sample_period_s, sc.plant.flow_velocity_m_s, sc.plant.f_max_hz) == (
        10.0, 0.5, 300.0)
    assert (sc.controller_type, sc.tuning, sc.setpoint_c, sc.inverse) == (
        'ladrc', 'robust', 80.0, 'model')
    assert sc.slew_rate_hz_per_s is None


def test_scenario_simulates_like_the_hand_built_loop():
    # the loop that demo and tests/test_graph.py built by hand before: identical samples
    pc = PlantConfig(disturbance='input')
    ctl, cmd = build('ladrc', 'robust', pc)
    ref = simulate(pc, ctl, cmd, 80.0, 2000.0)
    got = load_scenario(PAPER_YAML).simulate(2000.0)
    np.testing.assert_array_equal(got.measured_c, ref.measured_c)
    np.testing.assert_array_equal(got.frequency_hz, ref.frequency_hz)


def test_wildcard_and_specific_keys():
    doc = {'/**': {'ros__parameters': {'sample_period_s': 5.0}},
           '/**/pipe_plant': {'ros__parameters': {'noise_std_c': 0.2}},
           'pipe_plant': {'ros__parameters': {'noise_std_c': 0.3}},
           '/**/ladrc_controller': {'ros__parameters': {'setpoint_c': 70.0}}}
    assert node_parameters(doc, 'pipe_plant') == {'sample_period_s': 5.0, 'noise_std_c': 0.3}
    assert node_parameters(doc, 'ladrc_controller') == {'sample_period_s': 5.0,
                                                        'setpoint_c': 70.0}
    assert node_parameters(doc, 'frequency_commander') == {'sample_period_s': 5.0}


def test_from_node_parameters_maps_the_node_names():
    pc = PlantConfig.from_node_parameters({
        'preset': 'paper', 'noise_seed': 7, 'noise_std_c': 0.1, 'velocity_step_times_s': [0.0, 500.0],
        'velocity_step_values_m_s': [0.0, 0.8], 'sensor_delay_samples': 2})
    assert (pc.seed, pc.noise_std_c, pc.sensor_delay_samples) == (7, 0.1, 2)
    assert pc.velocity_steps == ((500.0, 0.8),)   # a value <= 0 is an unused entry
    assert pc.flow_velocity_m_s == 0.5             # the preset's nominal velocity


@pytest.mark.parametrize('text,match', [('[1, 2]', 'not a ROS parameter file'),
                                        ("pipe_plant: {ros__parameters: {disturbance: wind}}",
                                         'disturbance')])
def test_bad_files_are_clear_errors(tmp_path, text, match):
    p = tmp_path / 'p.yaml'
    p.write_text(text)
    with pytest.raises(ValueError, match=match):
        load_scenario(str(p))
