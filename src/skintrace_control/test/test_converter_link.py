"""converter_link.ConverterLink: the start/restart gate (matched both ways) and
the measured applied power (pure, no rclpy)."""

import math

import pytest

from skintrace_control.converter_link import ConverterLink

H = 10_000_000_000


def test_waits_until_matched_both_ways_and_first_report():
    link = ConverterLink('auto')
    assert not link.ready and 'commander' in link.why_waiting()
    assert link.set_matched(1, 0, 1, converter_on_graph=1) is None   # converter known, not matched
    assert not link.ready and "converter's heating/applied publisher" in link.why_waiting()
    link.set_matched(1, 1, 1, converter_on_graph=1)
    assert not link.ready and 'first' in link.why_waiting()    # matched, no report yet
    link.on_report(0, 0.0, 0.0, 0.0)                              # the idle state
    assert link.set_matched(1, 1, 1, 1) == 'ready'
    assert link.ready and link.why_waiting() == ''
    assert link.set_matched(0, 1, 1, 1) == 'lost' and link.lost_count == 1
    assert link.set_matched(1, 1, 1, 1) == 'ready'


def test_auto_without_converter_falls_back_to_echo():
    link = ConverterLink('auto')
    link.set_matched(1, 0, 0)
    assert not link.ready
    link.set_matched(1, 0, 1)
    assert link.ready and not link.using_converter
    link.on_echo(5 * H, 1234.0)
    assert link.applied_w(5 * H) == 1234.0 and link.restart_power_w() == 1234.0


def test_converter_source_waits_for_the_converter_even_with_echo():
    link = ConverterLink('converter')
    link.set_matched(1, 0, 1)
    assert not link.ready and link.using_converter


def test_commander_source_ignores_reports():
    link = ConverterLink('commander')
    link.set_matched(1, 1, 1, 1)
    link.on_report(3 * H, 999.0, 100.0, 10.0)
    link.on_echo(3 * H, 500.0)
    assert link.ready and not link.using_converter and link.applied_w(3 * H) == 500.0


def test_applied_is_the_report_of_that_interval_not_the_echo():
    link = ConverterLink('auto')
    link.set_matched(1, 1, 1, 1)
    link.on_echo(7 * H, 26800.0)          # what the commander asked for
    assert link.applied_w(7 * H) is None  # not reported by the converter yet
    link.on_report(7 * H, 0.0, 0.0, 10.0, watchdog=True)   # its watchdog held 0 Hz
    assert link.applied_w(7 * H) == 0.0
    assert link.restart_power_w() == 0.0


def test_restart_power_is_the_newest_report():
    link = ConverterLink('auto')
    link.set_matched(1, 1, 1, 1)
    assert link.restart_power_w() == 0.0 and math.isnan(link.converter_power_w)
    link.on_report(0, 0.0, 0.0, 0.0)            # idle at t0
    link.on_report(0, 15000.0, 150.0, 10.0)     # interval 0 beats the idle state
    link.on_report(2 * H, 17000.0, 160.0, 10.0)
    link.on_report(1 * H, 16000.0, 155.0, 10.0)  # late: not newer
    assert link.restart_power_w() == 17000.0 == link.converter_power_w
    assert link.report(1 * H).power_w == 16000.0


@pytest.mark.parametrize('bad', [float('nan'), float('inf'), -1.0, 'x', None])
def test_bad_reports_are_rejected(bad):
    link = ConverterLink('auto')
    assert link.on_report(0, bad) is None
    assert link.on_report(-5, 1.0) is None
    assert link.newest is None
    assert link.on_echo(0, bad) is False


def test_history_is_bounded():
    link = ConverterLink('auto', history=4)
    for k in range(10):
        link.on_report(k * H, float(k), 1.0, 10.0)
    assert link.report(0) is None and link.report(9 * H).power_w == 9.0


def test_unknown_source():
    with pytest.raises(ValueError, match='source'):
        ConverterLink('magic')
