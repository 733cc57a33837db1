"""The commissioning parameter file is written from the nodes' parameter schemas
(pure: no ROS graph). The oracle is the schema itself: every controller parameter
the tuned configuration carries is in the file with the schema's type, and a
configuration the node would refuse is never written."""

from dataclasses import replace

import pytest

from skintrace_bringup.commission_io import params_doc
from skintrace_control import commission_tuning as ct
from skintrace_control.commander_params import FREQUENCY_COMMANDER
from skintrace_control.controller_params import LADRC_CONTROLLER
from skintrace_plant.presets import PAPER

PMAX_W = 0.67 * 300.0 ** 2


def _config():
    return ct.ladrc_from_vector([0.717, 0.937, 1.386, -1.2, -0.784, 0.436], PAPER.model,
                                0.0, PMAX_W)


def test_every_tuned_parameter_is_written_with_its_schema_type():
    cfg = _config()
    doc = params_doc(cfg, '/m/model.yaml', 80.0, 300.0, 10.0, ambient_c=21.5)
    ctl = doc['/**/ladrc_controller']['ros__parameters']
    types = {'int': int, 'float': float, 'str': str, 'bool': bool}
    tuned = [n for n in LADRC_CONTROLLER.names('ladrc') if getattr(cfg, n, None) is not None]
    assert {'omega_c', 'omega_o', 'b0', 'delay_samples', 'dead_time_handling',
            'reference_tau1_s', 'power_max_w'} <= set(tuned)
    for name in tuned:
        spec = LADRC_CONTROLLER.spec(name, 'ladrc')
        assert type(ctl[name]) is types[spec.kind], (name, ctl[name])
    for name in ('omega_c', 'omega_o', 'b0', 'reference_tau2_s', 'reference_partial_fraction'):
        assert ctl[name] == pytest.approx(getattr(cfg, name)), name
    assert ctl['reference_ambient_c'] == 21.5 and ctl['plant_preset'] == '/m/model.yaml'
    assert not LADRC_CONTROLLER.check(ctl, 'ladrc')
    cmd = doc['/**/frequency_commander']['ros__parameters']
    assert not FREQUENCY_COMMANDER.check(cmd) and cmd['inverse'] == 'model'
    assert ctl['use_sim_time'] is True and cmd['use_sim_time'] is True


def test_a_configuration_the_controller_would_refuse_is_not_written():
    bad = replace(_config(), omega_c=250.0)     # the schema's range ends at 100 rad/s
    with pytest.raises(ValueError, match=r'ladrc_controller: omega_c must lie in'):
        params_doc(bad, '/m/model.yaml', 80.0, 300.0, 10.0)


def test_the_file_names_no_tuning_and_embeds_the_model(tmp_path):
    """No `tuning` a commissioned value would override; with the model inline
    (model_inline), the file built back by simulate's loader (the node's rules) anywhere
    has the searched structure and the model's delay."""
    import argparse
    import yaml
    from skintrace_bringup.cli.simulate import controller_from_params
    from skintrace_plant.presets import model_inline
    from skintrace_plant.simulator import PlantConfig
    cfg = _config()
    doc = params_doc(cfg, model_inline(PAPER), 80.0, 300.0, 10.0)
    ctl = doc['/**/ladrc_controller']['ros__parameters']
    assert 'tuning' not in ctl and ctl['plant_preset'].startswith('{')
    path = tmp_path / 'elsewhere' / 'params.yaml'
    path.parent.mkdir()
    path.write_text(yaml.safe_dump(doc))
    got, _ = controller_from_params(str(path), PlantConfig(),
                                    argparse.Namespace(inverse='model', slew_hz_per_s=None))
    for key in ('dead_time_handling', 'delay_samples', 'omega_c', 'reference_tau1_s'):
        assert getattr(got.config, key) == getattr(cfg, key), key
    assert got.config.model.d == PAPER.model.d == 6
