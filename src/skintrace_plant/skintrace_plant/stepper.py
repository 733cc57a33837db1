"""Sequencing of the ``pipe_plant`` node, pure (no rclpy): when to publish a
sample, when to apply a command and advance, when to warn.

The node hands :class:`PlantStepper` its inputs (commands, timer ticks, the
start and pause switches, each with the wall time in ns of a monotonic clock)
and carries out the actions it returns, in order:

:class:`Emit`
    publish ``/clock`` = ``stamp_ns`` and the measurement stamped ``stamp_ns``;
:class:`Record`
    publish the PlantState of the step just completed (``timed_out``: its
    command came late (lockstep) or not at all (real time));
:class:`Log`
    one log line (``level`` 'info' or 'warn');
:class:`Finished`
    ``duration_s`` is reached: stop, exit 0.

Lockstep (``mode='lockstep'``): sample k is published, then the plant waits
for the command stamped t_k, applies it over [t_k, t_k + h) and advances;
commands for later stamps wait in a table (re-ordering), older stamps are
duplicates and ignored. While it waits it re-publishes sample k every
``republish_period_s`` of wall time (paused: the limiter's readings only); after
``command_timeout_s`` it warns once per sample and keeps holding (sim time
stands still), and the step that finally advances is recorded with ``timed_out`` True (PlantState
``command_timeout``).

Real time (``mode='realtime'``): :meth:`PlantStepper.tick` (a wall timer,
every h / real_time_factor, split into ticks that re-send the limiter's readings
at least every ``republish_period_s``: :meth:`PlantStepper.realtime_tick_s`) applies the
newest command received and
advances; without a new command for ``command_watchdog_periods`` sample
periods the converter falls back to 0 Hz (its own safe state), and steps
without a fresh command are recorded ``timed_out``.
"""

import math
from dataclasses import dataclass, field

from .simulator import StepRecord

MODES = ('lockstep', 'realtime')


@dataclass(frozen=True)
class Emit:
    stamp_ns: int
    measurement_c: float
    # what the limiter reads at stamp_ns (Converter.limiter_readings; None: no converter model)
    limiter: tuple = field(default=None, compare=False)
    # only the limiter's readings (a paused lockstep plant keeps the limiter's sensor alive)
    limiter_only: bool = field(default=False, compare=False)


@dataclass(frozen=True)
class Record:
    record: StepRecord
    stamp_ns: int
    timed_out: bool
    # what /heating/applied reports besides the record (not part of the step's identity)
    command_stamp_ns: int = field(default=None, compare=False)   # command applied (None: none)
    watchdog: bool = field(default=False, compare=False)         # its own watchdog held 0 Hz
    interval: object = field(default=None, compare=False)        # converter.Interval (or None)


@dataclass(frozen=True)
class Log:
    level: str
    message: str
    throttle_s: float = 0.0      # > 0: a repeated condition, the node may throttle it


@dataclass(frozen=True)
class Finished:
    steps: int


class PlantStepper:
    """See the module doc.

    Parameters
    ----------
    sim : PlantSimulator
    sample_period_ns : int
        h [ns].
    mode : {'lockstep', 'realtime'}
    command_timeout_s, republish_period_s : float
        Lockstep: wall time before the warning, and between re-publications [s].
    command_watchdog_periods : float
        Real time: sample periods without a new command before 0 Hz.
    max_steps : int or None
        Steps after which the run is finished (None: never).
    converter : skintrace_plant.converter.Converter, optional
        The converter's enable lease, electrical readings and faults. With an enable
        lease, lockstep applies sample k's command once the limiter's beat for t_k is
        in (or the converter's wait for it ran out: a missed beat).
    """

    def __init__(self, sim, sample_period_ns, mode='lockstep', command_timeout_s=5.0,
                 republish_period_s=0.5, command_watchdog_periods=2.0, max_steps=None,
                 converter=None):
        if mode not in MODES:
            raise ValueError(f'mode must be one of {MODES}, got {mode!r}')
        self.sim = sim
        self.h_ns = int(sample_period_ns)
        self.mode = mode
        self.command_timeout_s = float(command_timeout_s)
        self.republish_period_s = float(republish_period_s)
        self.command_watchdog_periods = float(command_watchdog_periods)
        self.max_steps = max_steps
        self.converter = converter
        self._enabled = None              # the lease's state over the newest interval
        self.started = False
        self.paused = False
        self.finished = False
        self.timeouts = 0                 # lockstep samples whose command came late
        self.pending = {}                 # lockstep: stamp_ns -> frequency of a later step
        self.last_command = None          # real time: newest frequency received
        self.last_command_step = 0
        self.last_command_stamp_ns = None  # real time: stamp of the newest command
        self.watchdog_tripped = False
        self._waiting_since_ns = None
        self._last_publish_ns = None
        self._warned = False
        self.subticks = 1                 # real time: wall timer ticks per sample period
        self._subtick = 0

    def stamp_ns(self):
        """Stamp of the current sample t_k [ns]."""
        return self.sim.step_index * self.h_ns

    # --- publishing ---------------------------------------------------------------
    def _emit(self, wall_ns, limiter_only=False):
        self._last_publish_ns = wall_ns
        lim = (None if self.converter is None else
               self.converter.limiter_readings(self.stamp_ns(), self.sim.true_temperature_c()))
        return Emit(self.stamp_ns(), float(self.sim.measurement()), lim, limiter_only)

    def _sample(self, wall_ns):
        self._waiting_since_ns = wall_ns
        self._warned = False
        return self._emit(wall_ns)

    def _advance(self, frequency_hz, wall_ns, timed_out, command_stamp_ns=None, watchdog=False):
        out, interval, conv = [], None, self.converter
        if conv is None:
            rec = self.sim.step(frequency_hz)
        else:
            stamp = self.stamp_ns()
            f, enabled, reason = conv.frequency_to_apply(stamp, frequency_hz)
            rec = self.sim.step(f)
            interval = conv.measure(stamp, frequency_hz, rec.frequency_hz, rec.power_w,
                                    enabled, reason)
            if conv.enable_required and enabled != self._enabled:
                out.append(Log('info' if enabled else 'warn',
                               f'heating enable at t = {stamp * 1e-9:g} s: {reason}'))
            self._enabled = enabled
        record = Record(rec, rec.step * self.h_ns, bool(timed_out), command_stamp_ns,
                        bool(watchdog), interval)
        if rec.clipped:
            out.append(Log('warn', f'command {rec.commanded_frequency_hz:g} Hz clipped to '
                                   f'{rec.frequency_hz:g} Hz', 10.0))
        if self.max_steps is not None and self.sim.step_index >= self.max_steps:
            self.finished = True
            return out + [record, Finished(self.sim.step_index)]
        # the next sample first (the loop waits for it), the record of this step after
        return out + [self._sample(wall_ns), record]

    def start(self, wall_ns):
        """Publish sample 0 (once)."""
        if self.started or self.finished:
            return []
        self.started = True
        self._subtick = 0
        return [self._sample(wall_ns)]

    def set_paused(self, paused):
        self.paused = bool(paused)

    # --- inputs --------------------------------------------------------------------------
    def on_command(self, stamp_ns, frequency_hz, wall_ns, watchdog=False):
        """A finite frequency command [Hz] stamped ``stamp_ns``; returns actions.

        ``watchdog``: the commander's own 0 Hz (FrequencyCommand.watchdog), stamped
        with its clock, not the answer to a sample. Real time applies it as the
        newest command; lockstep ignores it: it would otherwise be taken as the
        answer to sample t_k when the commander's sim-time watchdog fires at
        /clock = t_k before the request for t_k reached it (seen: one sample at
        0 Hz, a dip from 80 to 39 C, twice in 75000 s of lockstep).
        """
        if self.finished or not self.started:
            return []
        if watchdog and self.mode == 'lockstep':
            return [Log('warn', f'ignoring the commander\'s watchdog command stamped '
                                f't = {stamp_ns * 1e-9:g} s (lockstep waits for the answer to '
                                'its sample)', 10.0)]
        if self.mode == 'realtime':
            self.last_command = frequency_hz
            self.last_command_stamp_ns = stamp_ns
            # the watchdog counts from the sample the command answers, not from its
            # arrival: 0 Hz within command_watchdog_periods of the controller's last
            # answer, however late the answers come (a watchdog notice: on arrival)
            self.last_command_step = (self.sim.step_index if watchdog else
                                      min(self.sim.step_index, stamp_ns // self.h_ns))
            fresh = self.sim.step_index - self.last_command_step < self.command_watchdog_periods
            if self.watchdog_tripped and fresh:
                self.watchdog_tripped = False
                return [Log('info', 'frequency commands are back')]
            return []
        current = self.stamp_ns()
        if self.paused:
            if stamp_ns >= current:
                self.pending[stamp_ns] = frequency_hz
            return []
        if stamp_ns >= current:
            self.pending[stamp_ns] = frequency_hz
        # stamps < current are duplicates of answered samples: ignored
        return self._advance_pending(wall_ns)

    def _ready(self, wall_ns):
        """Lockstep: the converter may apply the current sample's command now."""
        return self.converter is None or self.converter.ready(
            self.stamp_ns(), (wall_ns - self._waiting_since_ns) * 1e-9)

    def _advance_pending(self, wall_ns):
        """Lockstep: apply the commands waiting for the current sample, in order (a
        command for the next step may already be waiting: re-ordering)."""
        out = []
        first = True
        while (not self.finished and self.stamp_ns() in self.pending
               and self._ready(wall_ns)):
            k_ns = self.stamp_ns()
            out += self._advance(self.pending.pop(k_ns), wall_ns, first and self._warned, k_ns)
            first = False
        return out

    def on_beat(self, beat, wall_ns):
        """A beat of the limiter's enable lease (:class:`~skintrace_infra.enable_lease.Beat`);
        returns actions (lockstep: the command waiting for it is applied)."""
        if self.converter is None or not self.converter.on_beat(beat):
            return []
        if self.finished or not self.started or self.paused or self.mode != 'lockstep':
            return []
        return self._advance_pending(wall_ns)

    def poll(self, wall_ns):
        """Lockstep wall timer: pending commands, the timeout warning, re-publication.

        Paused: sim time stands still and nothing advances, but the limiter's readings
        of the held sample are re-published every ``republish_period_s`` (an
        :class:`Emit` with ``limiter_only``): the limiter's wall-clock watchdog would
        otherwise trip ``sensor_stale`` on a pause longer than its ``stale_timeout_s``,
        and the latched trip would take the heating away for the rest of the run.
        """
        if self.finished or not self.started or self.mode != 'lockstep':
            return []
        if self.paused:
            if (self.converter is not None and
                    (wall_ns - self._last_publish_ns) * 1e-9 >= self.republish_period_s):
                return [self._emit(wall_ns, limiter_only=True)]
            return []
        if self.stamp_ns() in self.pending:  # arrived while paused, or waits for its beat
            out = self._advance_pending(wall_ns)
            if out:
                return out
        out = []
        waited_s = (wall_ns - self._waiting_since_ns) * 1e-9
        if waited_s > self.command_timeout_s and not self._warned:
            self.timeouts += 1
            self._warned = True
            out.append(Log('warn', f'no frequency command for t = {self.stamp_ns() * 1e-9:g} s '
                                   f'after {waited_s:.2f} s wall time; holding the loop (sim '
                                   'time stopped)'))
        if (wall_ns - self._last_publish_ns) * 1e-9 >= self.republish_period_s:
            out.append(self._emit(wall_ns))
        return out

    def realtime_tick_s(self, wall_period_s):
        """The real-time wall timer's period [s] for a sample period of ``wall_period_s``
        of wall time: the sample period split into :attr:`subticks` equal ticks, so that
        the limiter's readings are sent at least every ``republish_period_s`` (a converter
        with a limiter; else one tick a sample). The limiter reads its own sensor module
        far faster than the loop samples, and its wall-clock watchdog trips
        ``sensor_stale`` after its ``stale_timeout_s`` (5 s): at 1x with h = 10 s one
        reading a sample would trip it between every two samples."""
        self.subticks = 1
        if self.converter is not None and self.republish_period_s > 0:
            self.subticks = max(1, math.ceil(wall_period_s / self.republish_period_s - 1e-9))
        self._subtick = 0
        return wall_period_s / self.subticks

    def tick(self, wall_ns):
        """Real-time wall timer: every :attr:`subticks`-th tick applies the newest command
        (or 0 Hz) and advances; the ticks between re-send the limiter's readings of the
        present sample (an :class:`Emit` with ``limiter_only``)."""
        if self.finished or self.paused or not self.started or self.mode != 'realtime':
            return []
        self._subtick = (self._subtick + 1) % self.subticks
        if self._subtick:
            return [self._emit(wall_ns, limiter_only=True)] if self.converter is not None else []
        f = 0.0 if self.last_command is None else self.last_command
        stale = self.sim.step_index - self.last_command_step >= self.command_watchdog_periods
        out = []
        if self.last_command is not None and stale:
            if not self.watchdog_tripped:
                out.append(Log('warn', f'no frequency command for '
                                       f'{self.command_watchdog_periods:g} sample periods: '
                                       'converter to 0 Hz'))
                self.watchdog_tripped = True
            f = 0.0
        fresh = self.last_command is not None and not stale
        return out + self._advance(f, wall_ns, not fresh,
                                   self.last_command_stamp_ns if fresh else None,
                                   self.last_command is not None and stale)


__all__ = ['PlantStepper', 'Emit', 'Record', 'Log', 'Finished', 'MODES']
