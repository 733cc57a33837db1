"""The 14 control targets as a CI gate (about 1 s): a tuning that regresses fails `make test`.

The targets are those of ``skintrace report`` and ``bench/bench_control_quality.py``
(:func:`skintrace_bringup.cli.report.check_targets`, the same code): settling,
overshoot and IAE against the SIMC PID under D(z) at 0.3/0.5/0.8 m/s for the
robust tuning, settling and overshoot on the nominal plant for the robust and
the fast tuning, and the fast tuning's steady frequency (199.8 +- 0.5 Hz, the
frequency that holds 80 C on the paper plant, docs/paper.md). The numbers
are simulated here, in process, on the paper plant, 2000 s, f in 0..300 Hz;
they are the scenarios the tunings were searched on (labelled so in
docs/control.md). Perturbing a constant of skintrace_control.ladrc_tunings
(e.g. ROBUST_DELAYED_INPUT's omega_o) makes at least one of them fail.
"""

import pytest

from skintrace_bringup.cli.report import TARGET_SCENARIOS, collect_targets

EXPECTED_TARGETS = 14


@pytest.fixture(scope='module')
def targets():
    return collect_targets()


def test_every_stated_target_is_checked(targets):
    assert len(targets) == EXPECTED_TARGETS
    assert len(TARGET_SCENARIOS) == 8
    for t in targets:
        assert t['value'] is not None or not t['pass_']


@pytest.mark.parametrize('index', range(EXPECTED_TARGETS))
def test_control_target(targets, index):
    t = targets[index]
    assert t['pass_'], (f"control target not met: {t['target']} = {t['value']!r} "
                        f"{t['unit']} (limit {t['limit']}, scenario {t['scenario']})")


def test_fast_tuning_reaches_the_dead_time_floor(targets):
    """docs/control.md states that the fast tuning settles at the physical floor of the
    paper plant: nothing of a power step is seen before 7 samples (6 of dead time and
    the hold), 70 s (docs/paper.md, section 2). Its 160 s target is looser than that
    claim, so the claim is checked on its own (it catches b0_factor off by 5 %)."""
    t = next(x for x in targets if x['target'].startswith('fast, nominal plant: settling'))
    assert t['value'] == pytest.approx(70.0), f"fast tuning settles in {t['value']} s, not 70 s"
