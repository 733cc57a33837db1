"""The one applied-power history: ranking of sources, the intervals a restart is handed,
the interval before a first start, and the link and the loop sharing one history."""

import math

import pytest

from skintrace_control.applied_history import AppliedHistory
from skintrace_control.controller_core import ControllerCore, ConverterReport, CoreConfig, LinkCounts
from skintrace_control.closed_loop import build
from skintrace_control.supervision import SupervisionConfig, Supervisor
from skintrace_plant.simulator import PlantConfig

H = 10_000_000_000


def test_R4_a_more_authoritative_source_wins_and_bad_values_are_not_kept():
    h = AppliedHistory()
    h.note(0, 100.0, 'echo')
    h.note(0, 90.0, 'converter')
    h.note(0, 80.0, 'echo')            # an echo after the converter's report changes nothing
    assert h.applied_w(0) == 90.0
    for bad in (math.nan, math.inf, -1.0):
        h.note(H, bad, 'converter')
    h.note(1.5, 10.0, 'converter')     # a stamp that is not an int
    assert h.applied_w(H) is None and h.applied_w(1.5) is None
    with pytest.raises(ValueError):
        h.note(2 * H, 1.0, 'guess')


def test_R4_a_restart_is_handed_the_intervals_before_with_missing_ones_as_0_w():
    h = AppliedHistory()
    for k in (0, 1, 2, 4, 5):          # no report for the interval at 3 h
        h.note(k * H, 100.0 + k, 'converter')
    # the sample at 7 h: the intervals 0 h .. 5 h (t_k - M h ... t_k - 2 h, from the
    # oldest kept on); the interval at 6 h (t_k - h) is the restart power's own
    assert h.earlier_w(7 * H, 32, H) == [100.0, 101.0, 102.0, 0.0, 104.0, 105.0]
    assert h.earlier_w(0, 32, H) == []
    h.forget_applied()
    assert h.earlier_w(7 * H, 32, H) == []


def test_R2_the_interval_before_a_first_start_is_its_report_or_0_w_when_it_lags():
    h = AppliedHistory()
    assert h.interval_before_w(5 * H, H, 700.0) == (700.0, '')     # nothing kept: the link's
    h.note(2 * H, 500.0, 'converter')
    assert h.interval_before_w(3 * H, H, 700.0) == (500.0, '')     # the report for 2 h
    power, why = h.interval_before_w(5 * H, H, 700.0)              # lags: 0 W, and says so
    assert power == 0.0 and 'taken as 0 W' in why


def test_the_history_is_bounded_to_the_newest_intervals():
    h = AppliedHistory(keep=4)
    for k in range(10):
        h.add_echo(k * H, float(k))
    assert h.echo_w(5 * H) is None and h.echo_w(6 * H) == 6.0 and h.echo_w(9 * H) == 9.0


def test_R4_the_core_keeps_one_history_for_the_link_and_the_loop():
    ctl, _ = build('ladrc', 'robust', PlantConfig())
    core = ControllerCore(ctl, Supervisor(SupervisionConfig()),
                          CoreConfig(converter_feedback='converter', applied_power_timeout_s=0.0))
    assert core.link.history is core.history is core.loop.history
    core.handle(LinkCounts(1, 1, 1))
    for k in range(5):      # reports that came before any sample: the converter's history
        core.handle(ConverterReport(k * H, 1000.0 + k, sample_period_s=10.0))
    assert core.history.report(4 * H).power_w == 1004.0
    assert core.loop.earlier_power_w(6 * H) == [1000.0, 1001.0, 1002.0, 1003.0, 1004.0]
