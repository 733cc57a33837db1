"""The converter bridge's logic, pure (no rclpy, no sockets): what to write to the
drive for a command, how to read its status, start/stop sequencing and the fault
latch.

:class:`DriveLogic` is fed the commands (stamp, frequency) and the registers read
each sample; it returns the writes (register name, words) in order and keeps
the alarms. Rules:

- the reference is clamped to [0, f_max_hz] before it reaches the wire, NaN to
  0, with an alarm naming the value (:func:`clamp_reference`);
- the drive is started (the profile's ``start`` sequence of control words) only
  when a command has come, i.e. the controller's link is up and it acts, and
  when the drive reports neither running nor a fault; :meth:`DriveLogic.stop`
  writes reference 0 and the ``stop`` sequence (the circuit stops);
- a drive fault (status bit ``fault``) raises an alarm and is latched: the
  reference stays 0 and no start is tried until :meth:`DriveLogic.reset_fault`
  (the bridge's ``reset_fault`` service) writes the ``fault_reset`` sequence (a
  rising edge of the reset bit); it is never reset automatically;
- a status read that failed or was implausible is a cause, never a number.
"""

from dataclasses import dataclass, field
import math

from .codec import bit, decode, encode


def clamp_reference(frequency_hz, f_max_hz):
    """``(frequency_hz, alarm)``: the reference in [0, f_max_hz] [Hz] (NaN -> 0) and the
    reason it was changed ('' when it was not)."""
    try:
        f = float(frequency_hz)
    except (TypeError, ValueError):
        return 0.0, f'reference {frequency_hz!r} is not a number: 0 Hz written'
    if math.isnan(f):
        return 0.0, 'reference NaN: 0 Hz written'
    if f < 0.0:
        return 0.0, f'reference {f:g} Hz below 0: clamped to 0 Hz'
    if f > f_max_hz:
        return float(f_max_hz), f'reference {f:g} Hz above f_max {f_max_hz:g} Hz: clamped'
    return f, ''


@dataclass(frozen=True)
class DriveStatus:
    """The drive as read over one sample (NaN / None where the read failed)."""

    ready: bool = None
    running: bool = None
    fault: bool = None
    comm_loss: bool = None
    fault_code: int = None
    frequency_hz: float = math.nan
    power_w: float = math.nan
    current_a: float = math.nan
    earth_leakage_ma: float = math.nan
    status_word: int = None
    errors: tuple = ()

    @property
    def ok(self):
        """Every register the profile has was read and is plausible."""
        return not self.errors


#: Registers further apart than this many addresses are read by separate requests.
MAX_GAP = 16


def _block(table, regs):
    first = regs[0].address
    return (table, first, max(r.address + r.words for r in regs) - first, regs)


def read_plan(profile):
    """The reads of one sample: ``[(table, first address, count, [registers])]``, one
    request per table (the drive's status block)."""
    names = ('status_word', 'actual_frequency', 'output_power', 'output_current', 'fault_code',
             'earth_leakage')
    return cluster_reads([profile.register(n) for n in names if profile.register(n) is not None])


def cluster_reads(registers):
    """``[(table, first address, count, [registers])]`` reading ``registers``: one request
    per table and cluster (registers further apart than MAX_GAP, or a block over the
    protocol's 125 registers per read, start a new request)."""
    by_table = {}
    for reg in registers:
        by_table.setdefault(reg.table, []).append(reg)
    plan = []
    for table, regs in sorted(by_table.items()):
        block = []
        for r in sorted(regs, key=lambda r: r.address):
            if block and (r.address - (block[-1].address + block[-1].words) > MAX_GAP
                          or r.address + r.words - block[0].address > 125):
                plan.append(_block(table, block))
                block = []
            block.append(r)
        if block:
            plan.append(_block(table, block))
    return plan


def parse_status(profile, blocks):
    """:class:`DriveStatus` from ``blocks``: ``[(first address, words or None, cause,
    [registers])]`` as read by :func:`read_plan` (None: the read failed with ``cause``)."""
    values, errors = {}, []
    for first, words, cause, regs in blocks:
        for reg in regs:
            if words is None:
                errors.append(f'{reg.name}: {cause}')
                continue
            i = reg.address - first
            r = decode(reg, words[i:i + reg.words] if 0 <= i else [])
            if r.ok:
                values[reg.name] = r
            else:
                errors.append(r.error)
    sw = values.get('status_word')
    word = None
    if sw is not None:
        word = int(sw.raw)
        if not 0 <= word <= 0xFFFF:
            errors.append(f'status_word: {word} not a 16-bit word')
            word = None
    bits = profile.status_bits or {}
    fc = values.get('fault_code')
    return DriveStatus(
        ready=None if word is None else bit(word, bits.get('ready')),
        running=None if word is None else bit(word, bits.get('running')),
        fault=None if word is None else bit(word, bits.get('fault')),
        comm_loss=None if word is None or 'comm_loss' not in bits
        else bit(word, bits['comm_loss']),
        fault_code=None if fc is None else int(fc.raw),
        frequency_hz=values['actual_frequency'].value if 'actual_frequency' in values else math.nan,
        power_w=values['output_power'].value if 'output_power' in values else math.nan,
        current_a=values['output_current'].value if 'output_current' in values else math.nan,
        earth_leakage_ma=(values['earth_leakage'].value if 'earth_leakage' in values
                          else math.nan),
        status_word=word, errors=tuple(errors))


@dataclass
class DriveLogic:
    """See the module doc.

    Parameters
    ----------
    profile : Profile
    f_max_hz : float
        The circuit's frequency limit [Hz]; checked against the profile's scaling.
    """

    profile: object
    f_max_hz: float
    alarms: list = field(default_factory=list)
    fault_latched: bool = False
    fault_text: str = ''
    want_run: bool = False
    last_reference_hz: float = 0.0
    last_clamped: bool = False
    last_command_stamp_ns: int = None
    _start_pending: bool = True
    _control_word: int = None

    def __post_init__(self):
        self.profile.check_f_max(self.f_max_hz)

    def _alarm(self, text):
        self.alarms.append(text)
        del self.alarms[:-50]

    def _reference_write(self, f_hz):
        words, clamped = encode(self.profile.register('frequency_reference'), f_hz)
        if clamped:
            self._alarm(f'reference {f_hz:g} Hz does not fit the register: clamped')
        return ('frequency_reference', words)

    def _sequence(self, name):
        words = self.profile.sequences.get(name, ())
        if self.profile.register('control_word') is None or not words:
            return []
        self._control_word = words[-1]
        return [('control_word', [w]) for w in words]

    @property
    def control_word(self):
        """The control word last written (None: none yet)."""
        return self._control_word

    def on_command(self, stamp_ns, frequency_hz, status=None):
        """The writes for a command stamped ``stamp_ns`` [ns] asking ``frequency_hz`` [Hz];
        ``status``: the newest :class:`DriveStatus` (None: not read yet)."""
        f, alarm = clamp_reference(frequency_hz, self.f_max_hz)
        if alarm:
            self._alarm(alarm)
        self.last_clamped = bool(alarm)
        if self.fault_latched:
            f = 0.0
        self.want_run = True
        self.last_reference_hz = f
        self.last_command_stamp_ns = stamp_ns
        writes = [self._reference_write(f)]
        if not self.fault_latched and self._needs_start(status):
            writes += self._sequence('start')
            self._start_pending = False
        return writes

    def _needs_start(self, status):
        if self.profile.register('control_word') is None:
            return False
        if status is None or status.running is None:
            return self._start_pending
        return not status.running and not status.fault

    def on_status(self, status):
        """Take a sample's :class:`DriveStatus`; latches a fault (alarm). Returns the
        alarms this status raised."""
        raised = []
        for e in status.errors:
            raised.append(f'read: {e}')
        if status.fault and not self.fault_latched:
            self.fault_latched = True
            code = '' if status.fault_code is None else f' (fault code {status.fault_code})'
            self.fault_text = f'drive fault{code}: waiting for reset_fault'
            raised.append(self.fault_text)
        if status.running is False and not status.fault:
            self._start_pending = True
        for a in raised:
            self._alarm(a)
        return raised

    def reset_fault(self, status=None):
        """``(ok, message, writes)`` of the ``reset_fault`` service."""
        if not self.fault_latched and not (status is not None and status.fault):
            return True, 'no drive fault latched', []
        writes = self._sequence('fault_reset')
        if not writes:
            return False, 'the profile has no fault_reset sequence: reset the drive locally', []
        self.fault_latched = False
        self.fault_text = ''
        self._start_pending = True
        return True, 'fault reset written (rising edge of the reset bit)', writes

    def stop(self):
        """The writes that stop the heating: reference 0 and the ``stop`` sequence."""
        self.want_run = False
        self.last_reference_hz = 0.0
        self._start_pending = True
        return [self._reference_write(0.0)] + self._sequence('stop')

    def keep_alive(self, counter):
        """The keep-alive write: the counter to the keep-alive register, else the control
        word again (None when the profile has neither)."""
        reg = self.profile.register('keep_alive')
        if reg is not None:
            return ('keep_alive', encode(reg, counter % 65536 / reg.scale)[0])
        if self._control_word is not None:
            return ('control_word', [self._control_word])
        return None


@dataclass(frozen=True)
class IntervalReport:
    """What the bridge reports on ``/heating/applied`` for one interval."""

    stamp_ns: int
    frequency_hz: float
    power_w: float
    commanded_frequency_hz: float
    command_stamp_ns: int
    command_received: bool
    limited: bool
    watchdog: bool


def interval_report(logic, status, interval_stamp_ns):
    """The report of the interval stamped ``interval_stamp_ns`` [ns] from the drive's
    status read at its end, or None when the read gives no measured power (absent is
    honest: the controller then takes the converter's newest report).

    ``watchdog`` says that the drive did not apply the command as asked: it is not
    running (its comm-loss stop, a fault, a stop) while a reference above 0 was
    written, or it reports comm loss."""
    if status is None or not math.isfinite(status.power_w):
        return None
    received = logic.last_command_stamp_ns == interval_stamp_ns
    asked = logic.last_reference_hz if received else math.nan
    not_applied = bool(status.comm_loss) or bool(status.fault) or (
        status.running is False and logic.want_run and logic.last_reference_hz > 0.0)
    f = status.frequency_hz if math.isfinite(status.frequency_hz) else math.nan
    return IntervalReport(int(interval_stamp_ns), f, max(0.0, status.power_w), asked,
                          int(logic.last_command_stamp_ns or 0) if received else 0, received,
                          bool(logic.last_clamped) if received else False, not_applied)


def gap_reports(logic, status, missed_stamps_ns):
    """Reports for the intervals whose status could not be read (a lost link), given the
    first status read after them: when the drive shows that it stopped meanwhile (comm
    loss, a fault, not running while asked to run) they were not heated as asked: 0 W,
    ``watchdog`` (its comm-loss stop is the converter's own safe state); when it kept
    running, they carried the power it measures now. None when the status gives no
    measured power."""
    if status is None or not math.isfinite(status.power_w):
        return []
    stopped = bool(status.comm_loss) or bool(status.fault) or status.running is False
    out = []
    for stamp in missed_stamps_ns:
        if stopped:
            out.append(IntervalReport(int(stamp), 0.0, 0.0, math.nan, 0, False, False, True))
        else:
            f = status.frequency_hz if math.isfinite(status.frequency_hz) else math.nan
            out.append(IntervalReport(int(stamp), f, max(0.0, status.power_w), math.nan, 0,
                                      False, False, False))
    return out
