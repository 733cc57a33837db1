"""The limiter's field I/O against a register map held in memory (no network, no ROS):
what one sample reads and how the input module's status, a NaN on the wire and a
failed read reach the limiter; the heartbeat of the enable lease."""

import math
import struct

import pytest

from skintrace_field.codec import encode
from skintrace_field.profile import load_profile
from skintrace_infra.enable_lease import Beat
from skintrace_protection.field_io import (FieldEnableOutput, FieldLimiterIO, check_profile,
                                           open_field_io)
from skintrace_protection.limiter import LimiterConfig, TemperatureLimiter


class MemoryLink:
    """A link over two register tables in memory, counting requests; ``fail`` makes
    every call fail with that cause."""

    def __init__(self, size=512):
        self.tables = {'holding': [0] * size, 'input': [0] * size}
        self.reads, self.writes, self.fail = [], [], ''

    def read(self, table, address, count):
        self.reads.append((table, address, count))
        if self.fail:
            return None, self.fail
        return list(self.tables[table][address:address + count]), ''

    def write(self, address, words):
        self.writes.append((address, list(words)))
        if self.fail:
            return self.fail
        self.tables['holding'][address:address + len(words)] = list(words)
        return ''

    def close(self):
        pass


def put(link, profile, name, value):
    reg = profile.register(name)
    words, _ = encode(reg, value)
    link.tables[reg.table][reg.address:reg.address + reg.words] = words


def filled(profile_name='generic', temperature_c=80.0, running=True):
    p = load_profile(profile_name)
    link = MemoryLink()
    put(link, p, 'limiter_temperature', temperature_c)
    put(link, p, 'earth_leakage', 0.5)
    put(link, p, 'output_current', 37.5)
    put(link, p, 'status_word', (1 << p.status_bits['running']) if running else 0)
    return p, link


@pytest.mark.parametrize('name', ['generic', 'abb_drives'])
def test_one_sample_reads_its_input_leakage_current_and_state(name):
    p, link = filled(name)
    clock = iter([100.0, 100.5, 101.0]).__next__
    io = FieldLimiterIO(p, link, real_time_factor=10.0, clock=clock)
    a, cause = io.sample()
    assert cause == '' and a.stamp_ns == 0
    assert a.temperature_c == pytest.approx(80.0, abs=0.1)
    assert a.leakage_ma == pytest.approx(0.5) and a.current_a == pytest.approx(37.5)
    assert a.output_on and a.sensor_fault == ''
    b, _ = io.sample()
    assert b.stamp_ns == 5_000_000_000          # R x 0.5 s of wall time
    # one request per table and cluster: generic has everything in its input table
    if name == 'generic':
        assert len(link.reads) == 2 and len({r[0] for r in link.reads}) == 1


def test_status_bits_are_the_limiters_sensor_causes():
    p, link = filled()
    io = FieldLimiterIO(p, link)
    bits = p.input_status_bits
    for bit, cause in (('open_circuit', 'sensor_open'), ('short_circuit', 'sensor_out_of_range'),
                       ('out_of_range', 'sensor_out_of_range')):
        put(link, p, 'limiter_temperature_status', 1 << bits[bit])
        a, _ = io.sample()
        assert a.sensor_fault == cause
        lim = TemperatureLimiter(LimiterConfig())
        assert lim.step(a).cause == cause and not lim.last.enable
    put(link, p, 'limiter_temperature_status', 0)
    lim = TemperatureLimiter(LimiterConfig())
    a, _ = io.sample()
    assert lim.step(a).enable


def test_a_nan_on_the_wire_trips_sensor_nan():
    p = load_profile('generic')
    from dataclasses import replace
    from skintrace_field.profile import Register
    regs = dict(p.registers)
    regs['limiter_temperature'] = Register('limiter_temperature', 40, 'input', 'float32')
    p = replace(p, registers=regs)
    link = MemoryLink()
    nan = struct.unpack('>HH', struct.pack('>f', math.nan))
    link.tables['input'][40:42] = list(nan)
    a, _ = FieldLimiterIO(p, link).sample()
    assert math.isnan(a.temperature_c)
    assert TemperatureLimiter(LimiterConfig()).step(a).cause == 'sensor_nan'


def test_a_failed_read_is_no_sample_and_never_raises():
    p, link = filled()
    io = FieldLimiterIO(p, link)
    link.fail = 'link down (connection refused)'
    a, cause = io.sample()
    assert a is None and 'link down' in cause and io.failures == 1


def test_without_a_status_word_the_current_is_not_used():
    p, link = filled()
    from dataclasses import replace
    p = replace(p, registers={k: v for k, v in p.registers.items() if k != 'status_word'})
    a, _ = FieldLimiterIO(p, link).sample()
    assert math.isnan(a.current_a) and not a.output_on
    lim = TemperatureLimiter(LimiterConfig())
    assert 'current_while_off' not in lim.step(a).alarms


def test_the_heartbeat_moves_only_with_a_newer_sample():
    p, link = filled()
    out = FieldEnableOutput(p, link)
    addr = p.register('limiter_enable').address
    seen = []
    for stamp, enable in ((0, True), (10, True), (10, True), (20, False), (20, True),
                          (30, True)):
        assert out.write(Beat(stamp, enable)) == ''
        seen.append(link.tables['holding'][addr])
    # a re-send of sample 10 writes the same value; off is 0, and the re-sent beat of
    # sample 20 does not renew the lease; sample 30 moves it on
    assert seen == [1, 2, 2, 0, 0, 3]
    out.counter = 65535
    out.write(Beat(40, True))
    assert link.tables['holding'][addr] == 1          # 0 is skipped on the wrap
    link.fail = 'write 20+1: exception 6 (server device busy)'
    assert 'exception 6' in out.write(Beat(50, True)) and out.failures == 1


def test_a_profile_without_the_limiters_registers_is_refused():
    p = load_profile('generic')
    from dataclasses import replace
    bare = replace(p, registers={k: v for k, v in p.registers.items()
                                 if not k.startswith('limiter_')})
    with pytest.raises(ValueError, match='has no registers.limiter_temperature and '
                                         'registers.limiter_enable'):
        check_profile(bare)
    values = dict(profile='no_such_profile', host='127.0.0.1', port=1, unit_id=-1,
                  timeout_s=0.1, backoff_min_s=0.1, backoff_max_s=1.0, real_time_factor=1.0)
    with pytest.raises(ValueError, match='unknown profile'):
        open_field_io(values)
