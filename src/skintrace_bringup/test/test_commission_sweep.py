"""Measurement quality against a commissioned controller, the fast part of the sweep
(``make bench-commission`` runs all of it): three plants, each commissioned in-process
at its own noise (:func:`skintrace_bringup.commission_sweep.commission_inprocess`: the
experiment, identification and tuning of ``skintrace commission``), then its parameter
file on the true plant at noise 0, 0.05, 0.1, 0.3, 0.5 K and with a 0.1 K transmitter.
Every level: overshoot <= 5 % and settling <= 4 floors (d + 1) h of the true plant, no
safe mode. About 20 s of tuning per plant on a quiet core."""

import pytest

from skintrace_bringup import commission_sweep as cs

pytestmark = pytest.mark.slow


_DONE = {}


def _commission(plant, tmp_path_factory):
    """One in-process commissioning per plant for the whole module."""
    if plant.name not in _DONE:
        _DONE[plant.name] = cs.commission_inprocess(
            plant, str(tmp_path_factory.mktemp(plant.name)))
    return _DONE[plant.name]


@pytest.fixture(scope='module', params=cs.GATE_PLANTS, ids=lambda p: p.name)
def commissioned(request, tmp_path_factory):
    return request.param, _commission(request.param, tmp_path_factory)


def test_six_measurement_levels(commissioned):
    plant, com = commissioned
    rows = cs.sweep(com['params_file'], plant, com['preset'])
    assert [r['label'] for r in rows] == [lv[0] for lv in cs.MEASUREMENT_LEVELS]
    assert len(rows) == 6
    bad = [f"{r['label']}: settling {r['settling_time_s']} s ({r['settling_floors']:.2f} "
           f"floors), overshoot {r['overshoot_pct']:.2f} %, modes {r['modes']}"
           for r in rows if not r['pass_'] or r['modes'] != ['run']]
    assert not bad, f'{plant.name} (identified {com["identified"]}): ' + '; '.join(bad)
    clean, noisy = rows[0], rows[2]
    # the easy case is not the bad one: clean data settles within a sample of 0.1 K noise
    assert clean['settling_time_s'] <= noisy['settling_time_s'] + 10.0


def test_the_gate_sees_a_controller_that_fails_on_clean_data(tmp_path_factory, monkeypatch):
    """The sweep can fail: with the flatline check blind to the dead time (the loop tells
    it d = 0), the d = 13 plant's clean reading (0.000 C for 13 samples after the heating
    stepped) is taken for a stuck sensor and the step ends in safe mode and a restart."""
    plant = cs.LONG_DELAY_PLANT
    com = _commission(plant, tmp_path_factory)
    from skintrace_control import supervised_loop
    monkeypatch.setattr(supervised_loop.SupervisedLoop, '_delay', lambda self: 0)
    r = cs.run_level(com['params_file'], plant, com['preset'], 0.0)
    assert 'safe_hold' in r['modes']   # what test_six_measurement_levels refuses


def test_generated_plants_are_fixed_and_in_range():
    a, b = cs.generated_plants(), cs.generated_plants()
    assert a == b and len(a) == 20 and len({p.name for p in a}) == 20
    assert cs.generated_plants(seed=1) != a
    for p in a:
        assert 2 <= p.d <= 14 and -0.92 <= p.a1 <= -0.02 and 0.6 <= p.gain_x <= 2.5
        assert 0.1 <= p.noise_c <= 0.5 and p.disturbance in ('none', 'input')
        # reachable: the holding power of the rise (x1.5 with D(z)) within 0.77 of f_max's
        gain_k_per_w = p.b1 / (1 + p.a1) * (1.5 if p.disturbance == 'input' else 1.0)
        assert p.setpoint_c / gain_k_per_w <= 0.77 * 0.67 * 300.0 ** 2
    assert max(p.d for p in a) >= 12   # dead times beyond the flatline window are drawn
