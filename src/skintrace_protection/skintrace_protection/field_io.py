"""The limiter's field I/O: its own Modbus TCP connection to the drive and its input
(pure: no rclpy; the link, codec and profile of :mod:`skintrace_field`).

One connection (:class:`skintrace_field.link.ModbusLink`), opened by the limiter
alone: it shares nothing with the bridges' connection, so neither a hung bridge nor
a bridge's lost link stops the limiter from reading its sensor or from taking the
drive's enable away.

Each sample (:meth:`FieldLimiterIO.sample`) reads, one request per table and cluster
of registers, the profile's ``limiter_temperature`` (its own sensor) and, where the
profile has them, ``limiter_temperature_status`` (the input module's status bits:
open circuit -> ``sensor_open``, short circuit or out of range ->
``sensor_out_of_range``), ``earth_leakage``, ``output_current`` and ``status_word``
(its ``running`` bit is the output's state for the heater-health check; without a
status word the current is not used, so an unknown state raises no alarm). A read
that fails (link down, timeout, exception response, malformed answer) gives no
sample and its cause: the limiter then does not beat, the drive's lease runs out,
and the limiter's stale-sensor rule trips once the silence lasts
``stale_timeout_s``. A reading the module marks, or a NaN on the wire, is a
sample with a sensor fault: it trips at once.

:class:`FieldEnableOutput` writes each beat to ``limiter_enable``: a heartbeat
counter (1..65535, 0 skipped) that advances only with a beat for a newer sample,
0 when the beat says off. The watchdog's re-send of the newest beat writes the
same value again, which does not renew the drive's lease: only a fresh reading
does.
"""

import math
import time

from skintrace_field.codec import bit, decode, encode
from skintrace_field.drive import cluster_reads

from .enable_output import EnableOutput
from .limiter import LimiterInputs

#: status bit -> the limiter's trip cause
STATUS_CAUSES = (('open_circuit', 'sensor_open'), ('short_circuit', 'sensor_out_of_range'),
                 ('out_of_range', 'sensor_out_of_range'))
READ_NAMES = ('limiter_temperature', 'limiter_temperature_status', 'earth_leakage',
              'output_current', 'status_word')


def check_profile(profile):
    """Raise ValueError when ``profile`` lacks what the limiter's field I/O needs."""
    missing = [n for n in ('limiter_temperature', 'limiter_enable')
               if profile.register(n) is None]
    if missing:
        raise ValueError(f'io modbus: profile {profile.name} has no registers.'
                         f'{" and registers.".join(missing)} (the limiter\'s own input and '
                         'its enable lease)')


class FieldLimiterIO:
    """See the module doc.

    Parameters
    ----------
    profile : Profile
    link : ModbusLink
        The limiter's own connection (or any object with its ``read``/``write``).
    real_time_factor : float
        Device seconds per wall second, for the stamps only.
    clock : callable
        Monotonic wall clock [s].
    """

    def __init__(self, profile, link, real_time_factor=1.0, clock=time.monotonic):
        check_profile(profile)
        self.profile, self.link = profile, link
        self.r = float(real_time_factor)
        self.clock = clock
        regs = [profile.register(n) for n in READ_NAMES if profile.register(n) is not None]
        self.plan = cluster_reads(regs)
        self.t0 = None
        self.failures = 0           # samples whose read failed [-]

    def stamp_ns(self):
        """R x wall time since the first sample [ns]."""
        now = self.clock()
        if self.t0 is None:
            self.t0 = now
        return int(round((now - self.t0) * self.r * 1e9))

    def sample(self):
        """``(LimiterInputs, '')`` of one sample, or ``(None, cause)`` when a read failed."""
        stamp = self.stamp_ns()
        words = {}
        for table, first, count, regs in self.plan:
            block, cause = self.link.read(table, first, count)
            if block is None:
                self.failures += 1
                return None, cause
            for r in regs:
                words[r.name] = block[r.address - first:r.address - first + r.words]
        return self.inputs(stamp, words), ''

    def inputs(self, stamp_ns, words):
        """:class:`LimiterInputs` from the words read (name -> words)."""
        p = self.profile

        def value(name):
            reg = p.register(name)
            if reg is None or name not in words:
                return math.nan
            r = decode(reg, words[name])
            return r.value if r.ok else math.nan

        fault = ''
        st = p.register('limiter_temperature_status')
        if st is not None:
            r = decode(st, words.get(st.name, []))
            bits = p.input_status_bits or {}
            if not r.ok:
                fault = 'sensor_nan'        # the module's status cannot be read: no reading
            else:
                for name, cause in STATUS_CAUSES:
                    if bit(int(r.raw), bits.get(name)):
                        fault = cause
                        break
        running = None
        sw = p.register('status_word')
        if sw is not None:
            r = decode(sw, words.get(sw.name, []))
            running = bit(int(r.raw), (p.status_bits or {}).get('running')) if r.ok else None
        current = value('output_current') if running is not None else math.nan
        return LimiterInputs(int(stamp_ns), value('limiter_temperature'),
                             leakage_ma=value('earth_leakage'), current_a=current,
                             output_on=bool(running), sensor_fault=fault)


class FieldEnableOutput(EnableOutput):
    """The enable lease as a heartbeat in ``limiter_enable`` over the limiter's link."""

    def __init__(self, profile, link):
        check_profile(profile)
        self.reg = profile.register('limiter_enable')
        self.link = link
        self.counter = 0
        self.last_stamp_ns = None
        self.writes = 0
        self.failures = 0
        self.last_cause = ''
        self.value = 0

    def heartbeat(self, beat):
        """The register value for ``beat``: the counter, advanced for a newer sample only;
        0 for an off beat; a beat for no newer sample writes the value last written
        again (0 stays 0): no renewal of the lease without a fresh reading."""
        newer = self.last_stamp_ns is None or beat.stamp_ns > self.last_stamp_ns
        if newer:
            self.last_stamp_ns = beat.stamp_ns
        if not beat.enable:
            return 0
        if newer:
            self.counter = self.counter % 65535 + 1
            return self.counter
        return self.value

    def write(self, beat):
        self.value = self.heartbeat(beat)
        words, _ = encode(self.reg, self.value / self.reg.scale)
        cause = self.link.write(self.reg.address, words)
        self.writes += 1
        if cause:
            self.failures += 1
        self.last_cause = cause
        return cause

    def close(self):
        self.link.close()





def open_field_io(values):
    """``(FieldEnableOutput, FieldLimiterIO)`` over one new connection, from the
    limiter's parameter values (``profile``, ``host``, ``port``, ``unit_id``,
    ``timeout_s``, ``backoff_min_s``, ``backoff_max_s``, ``real_time_factor``);
    ValueError with the reason (an unusable profile)."""
    from skintrace_field.link import ModbusLink
    from skintrace_field.profile import load_profile
    profile = load_profile(values['profile'])
    check_profile(profile)
    unit = profile.unit_id if values['unit_id'] < 0 else values['unit_id']
    link = ModbusLink(values['host'], values['port'], unit, values['timeout_s'],
                      values['backoff_min_s'], values['backoff_max_s'])
    return (FieldEnableOutput(profile, link),
            FieldLimiterIO(profile, link, values['real_time_factor']))
__all__ = ['FieldLimiterIO', 'FieldEnableOutput', 'check_profile', 'open_field_io', 'STATUS_CAUSES']
