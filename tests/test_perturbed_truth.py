"""The perturbed truth of a commissioning (skintrace_bringup.perturbed_truth, which
bench/bench_commission.py scores): the tuning run in-process on the true plant with b1
x0.8/x1.25 and d +-1. About 10 s (one in-process commissioning of the paper plant)."""

import pytest

from skintrace_bringup import perturbed_truth as bc

pytestmark = pytest.mark.slow


def test_perturbed_preset_scales_the_model_and_is_a_lumped_preset():
    from skintrace_plant.presets import get_preset
    base = get_preset('paper')
    m = base.discrete_model(0.5)
    p = bc.Perturbed(base, 1.25, -1).discrete_model(0.5)
    assert p.b1 == pytest.approx(1.25 * m.b1) and p.a1 == m.a1 and p.d == m.d - 1
    # the simulator steps the discrete model of a preset without a spatial state
    assert bc.Perturbed(base, 0.8, 1).distributed_state(0.0, 0.0) is None


def test_perturbed_runs_score_every_corner(tmp_path):
    from skintrace_bringup import commission_sweep as cs
    plant = cs.BENCH_PLANTS[0]
    com = cs.commission_inprocess(plant, str(tmp_path))
    from skintrace_plant.presets import get_preset
    pre = get_preset(com['preset'])
    floor = cs.true_floor_s(plant, com['preset'])
    out = bc.perturbed_runs(com['params_file'], pre, plant.disturbance,
                            pre.nominal_velocity_m_s, plant.setpoint_c, floor)
    assert sorted(out) == ['x0.8 d+1', 'x0.8 d-1', 'x1.25 d+1', 'x1.25 d-1']
    for name, r in out.items():
        assert r['reachable'], name
        assert r['settling_floors'] is not None and r['settling_floors'] <= 6.0, (name, r)
        assert r['overshoot_pct'] <= 10.0, (name, r)
