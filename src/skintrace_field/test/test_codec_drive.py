"""Register codec and the converter bridge's logic: word order, scaling, clamping,
start/stop sequences, the fault latch and its reset (hand-worked values)."""

import math
import struct

import pytest

from skintrace_field.codec import decode, encode, words_to_raw
from skintrace_field.drive import DriveLogic, DriveStatus, clamp_reference, parse_status, read_plan
from skintrace_field.profile import Register, load_profile


def test_word_order_float32_and_int32():
    # 1234.5 as IEEE 754 single: 0x449A5000
    assert struct.pack('>f', 1234.5).hex() == '449a5000'
    big = Register('p', 0, 'input', 'float32', 'big')
    little = Register('p', 0, 'input', 'float32', 'little')
    assert decode(big, [0x449A, 0x5000]).value == 1234.5
    assert decode(little, [0x5000, 0x449A]).value == 1234.5
    assert encode(little, 1234.5)[0] == [0x5000, 0x449A]
    i32 = Register('p', 0, 'holding', 'int32', 'big')
    assert words_to_raw([0xFFFF, 0xFFFE], 'int32') == -2
    assert encode(i32, -2)[0] == [0xFFFF, 0xFFFE]


def test_scale_offset_and_plausibility():
    t = Register('temperature', 0, 'input', 'uint16', scale=80.0, offset=8000.0, unit='degC',
                 min=-50.0, max=150.0)
    assert decode(t, [8000 + 80 * 80]).value == pytest.approx(80.0)
    r = decode(t, [0])             # 0 uA: a broken 4-20 mA loop
    assert math.isnan(r.value) and 'below the plausible -50' in r.error
    assert 'needs 1 register' in decode(t, []).error
    assert 'out of 0..65535' in decode(t, [70000]).error
    nan = Register('p', 0, 'input', 'float32')
    assert 'not a number on the wire' in decode(nan, [0x7FC0, 0]).error


def test_encode_clamps_to_the_type():
    r = Register('f', 0, 'holding', 'uint16', scale=10.0)
    assert encode(r, 50.04) == ([500], False)
    assert encode(r, 7000.0) == ([65535], True)
    assert encode(r, -1.0) == ([0], True)
    with pytest.raises(ValueError):
        encode(r, math.nan)


def test_clamp_reference():
    assert clamp_reference(120.0, 300.0) == (120.0, '')
    f, a = clamp_reference(350.0, 300.0)
    assert f == 300.0 and 'above f_max' in a
    f, a = clamp_reference(-5.0, 300.0)
    assert f == 0.0 and 'below 0' in a
    f, a = clamp_reference(math.nan, 300.0)
    assert f == 0.0 and 'NaN' in a
    assert clamp_reference(None, 300.0)[0] == 0.0


def test_abb_start_reference_and_stop():
    p = load_profile('abb_drives')
    d = DriveLogic(p, 300.0)
    w = d.on_command(10, 150.0)
    # 150 Hz = 50 % of the 300 Hz scaling parameter = 10000
    assert w[0] == ('frequency_reference', [10000])
    assert [x[1][0] for x in w[1:]] == [0x0476, 0x0477, 0x047F]
    running = DriveStatus(ready=True, running=True, fault=False)
    d.on_status(running)
    assert d.on_command(20, 151.5, running) == [('frequency_reference', [10100])]
    assert d.stop() == [('frequency_reference', [0]), ('control_word', [0x0476])]
    assert d.keep_alive(1) == ('control_word', [0x0476])   # no keep-alive register


def test_clamped_reference_reaches_the_wire_clamped_with_an_alarm():
    d = DriveLogic(load_profile('generic'), 300.0)
    w = d.on_command(10, 900.0)
    assert w[0] == ('frequency_reference', [3000])
    assert any('above f_max' in a for a in d.alarms)
    w = d.on_command(20, math.nan, DriveStatus(running=True, fault=False))
    assert w == [('frequency_reference', [0])]


def test_fault_latches_and_waits_for_the_reset_service():
    p = load_profile('abb_drives')
    d = DriveLogic(p, 300.0)
    d.on_command(10, 100.0)
    faulted = DriveStatus(ready=False, running=False, fault=True, fault_code=0x2310)
    raised = d.on_status(faulted)
    assert d.fault_latched and 'fault code 8976' in raised[0]
    # commands while faulted: reference 0, no start, the fault is never reset by itself
    for k in range(5):
        assert d.on_command(20 + k, 100.0, faulted) == [('frequency_reference', [0])]
        d.on_status(faulted)
    assert d.fault_latched
    ok, msg, writes = d.reset_fault(faulted)
    assert ok and [w[1][0] for w in writes] == [0x0476, 0x04F6, 0x0476]
    # bit 7 rises once: 0 -> 1 -> 0
    assert [(w[1][0] >> 7) & 1 for w in writes] == [0, 1, 0]
    cleared = DriveStatus(ready=True, running=False, fault=False)
    d.on_status(cleared)
    w = d.on_command(30, 100.0, cleared)
    assert [x[1][0] for x in w[1:]] == [0x0476, 0x0477, 0x047F]   # started again


def test_reset_without_a_fault_says_so():
    d = DriveLogic(load_profile('generic'), 300.0)
    assert d.reset_fault(DriveStatus(fault=False)) == (True, 'no drive fault latched', [])


def test_read_plan_and_parse_status_generic():
    p = load_profile('generic')
    plan = read_plan(p)
    assert plan == [('input', 0, 7, plan[0][3])]   # one request for the drive's block
    power = [0x5000, 0x449A]       # 1234.5 W, word order little
    block = [1000, *power, 123, 0b0011, 0, 25]
    s = parse_status(p, [(0, block, '', plan[0][3])])
    assert s.ok and s.running and s.ready and not s.fault
    assert s.frequency_hz == 100.0 and s.power_w == 1234.5 and s.current_a == 12.3
    assert s.earth_leakage_ma == 2.5
    s = parse_status(p, [(0, None, 'timeout', plan[0][3])])
    assert not s.ok and s.running is None and math.isnan(s.power_w)
    assert 'status_word: timeout' in s.errors
    s = parse_status(p, [(0, block[:3], '', plan[0][3])])   # a short answer
    assert not s.ok and s.running is None


def test_read_plan_abb_splits_far_registers():
    plan = read_plan(load_profile('abb_drives'))
    assert all(count <= 125 for _, _, count, _ in plan)
    names = sorted(r.name for _, _, _, regs in plan for r in regs)
    assert names == ['actual_frequency', 'earth_leakage', 'fault_code', 'output_current',
                     'output_power', 'status_word']
    # status/actual words together, 106..113 together, 400 alone, the input module apart
    assert [(t, first, count) for t, first, count, _ in plan] == [
        ('holding', 3, 2), ('holding', 106, 8), ('holding', 400, 1), ('input', 4, 1)]


def test_gap_reports_after_a_lost_link():
    from skintrace_field.drive import gap_reports, interval_report
    d = DriveLogic(load_profile('generic'), 300.0)
    d.on_command(10, 150.0)
    stopped = DriveStatus(ready=True, running=False, fault=False, comm_loss=True,
                          frequency_hz=0.0, power_w=0.0)
    gaps = gap_reports(d, stopped, [20, 30])
    assert [(g.stamp_ns, g.power_w, g.watchdog) for g in gaps] == [(20, 0.0, True),
                                                                    (30, 0.0, True)]
    running = DriveStatus(ready=True, running=True, fault=False, comm_loss=False,
                          frequency_hz=150.0, power_w=15000.0)
    gaps = gap_reports(d, running, [20])
    assert gaps[0].power_w == 15000.0 and not gaps[0].watchdog
    assert gap_reports(d, DriveStatus(), [20]) == []
    # the interval of the command just written, read at its end
    rep = interval_report(d, running, 10)
    assert rep.command_received and rep.commanded_frequency_hz == 150.0 and not rep.watchdog
    rep = interval_report(d, stopped, 10)
    assert rep.watchdog and rep.power_w == 0.0
