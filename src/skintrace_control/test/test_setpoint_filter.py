"""The setpoint prefilter (two degrees of freedom) against hand recursions (milliseconds)."""

import math
from dataclasses import replace

import pytest

from skintrace_plant.presets import PAPER
from skintrace_control import commission_tuning as ct
from skintrace_control.ladrc import Ladrc, robust_tuning
from skintrace_control.pid import Pid
from skintrace_control.setpoint_filter import SetpointFilter


def test_lead_lag_against_a_hand_recursion():
    # lead 0.25, T = 20 s, h = 10 s: a = exp(-0.5); a step 0 -> 8
    f = SetpointFilter(0.25, 20.0, 10.0)
    f.reset(0.0)
    a = math.exp(-0.5)
    x = 0.0
    for _ in range(6):
        x = a * x + (1 - a) * 8.0
        assert f.filter(8.0) == pytest.approx(0.25 * 8.0 + 0.75 * x, abs=1e-12)
    # first sample by hand: x = (1 - a) 8 = 3.1478..., r_f = 2 + 0.75 x
    f.reset(0.0)
    assert f.filter(8.0) == pytest.approx(2.0 + 0.75 * (1 - a) * 8.0, abs=1e-12)


def test_no_filter_passes_the_setpoint_and_unity_dc_gain():
    for lead, tf in ((1.0, 30.0), (0.3, 0.0)):
        f = SetpointFilter(lead, tf, 10.0)
        f.reset(0.0)
        assert not f.active and f.filter(80.0) == 80.0
    f = SetpointFilter(3.0, 15.0, 10.0)
    f.reset(20.0)
    first = f.filter(80.0)
    assert first > 80.0                       # a lead sharpens the step
    for _ in range(200):
        last = f.filter(80.0)
    assert last == pytest.approx(80.0, abs=1e-9)


def test_ladrc_without_prefilter_is_unchanged_and_with_it_sees_the_filtered_step():
    base = robust_tuning()
    plain, same = Ladrc(base), Ladrc(replace(base, setpoint_lead=1.0, setpoint_filter_s=50.0))
    pre = Ladrc(replace(base, setpoint_lead=0.4, setpoint_filter_s=30.0))
    ref = Ladrc(base)              # fed the hand-filtered setpoint
    f = SetpointFilter(0.4, 30.0, 10.0)
    for c in (plain, same, pre, ref):
        c.reset(20.0, 0.0)
    f.reset(20.0)
    y = 20.0
    for _ in range(15):
        p0 = plain.update(y, 80.0).power_w
        assert same.update(y, 80.0).power_w == p0
        assert pre.update(y, 80.0).power_w == pytest.approx(ref.update(y, f.filter(80.0)).power_w,
                                                            rel=1e-12)
        y += 1.5


def test_bumpless_restart_keeps_its_output_with_the_prefilter():
    cfg = replace(robust_tuning(), setpoint_lead=0.3, setpoint_filter_s=40.0)
    c = Ladrc(cfg)
    c.reset(75.0, 20000.0, setpoint_c=80.0)
    assert c.update(75.0, 80.0).unlimited_power_w == pytest.approx(20000.0, rel=1e-9)


def test_the_searched_pid_gets_the_same_prefilter():
    m = PAPER.model
    x = [-0.3, 0.5, 0.2, math.log10(0.4), math.log10(3.0)]
    cfg = ct.pid_from_vector(x, m, 0.0, 60300.0)
    assert isinstance(cfg, ct.PrefilteredConfig)
    assert cfg.setpoint_lead == pytest.approx(0.4) and cfg.setpoint_filter_s == pytest.approx(30.0)
    c, ref = ct.controller_from_config(cfg), Pid(cfg.inner)
    f = SetpointFilter(0.4, 30.0, 10.0)
    c.reset(0.0, 0.0)
    ref.reset(0.0, 0.0)
    f.reset(0.0)
    for k in range(10):
        assert c.update(0.5 * k, 80.0).power_w == ref.update(0.5 * k, f.filter(80.0)).power_w
    lad = ct.ladrc_from_vector(x[:3] + x[3:], m, 0.0, 60300.0)
    assert (lad.setpoint_lead, lad.setpoint_filter_s) == (cfg.setpoint_lead, cfg.setpoint_filter_s)
