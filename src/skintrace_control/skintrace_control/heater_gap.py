"""The heater-gap bridge (docs/safety.md, R5 and R6; pure: no rclpy, no clock).

A heater gap is a run of intervals over which the converter applied far less than the
steady heating before them: its watchdog's 0 Hz while no controller answered, a command
lost, a cut link. An interval's power shows in the measurement d + 1 samples later, so a
gap still inside the dead time has not been measured yet. A dead-time compensating
controller restarted at that moment, or told of the gap in mid-run, answers the dip the
gap is going to cause once it shows, d samples later, as a disturbance, and the answer
overshoots the setpoint when the heating comes back. The bridge instead holds the power
before the gap until the gap has shown and the pipe is back in the band, then the loop
restarts the controller bumplessly from that power.

The decisions, each a named function that the transition table's guards name
(:mod:`skintrace_control.controller_states`; the guard reads the :class:`GapBridge`'s
``step`` of the sample):

* a gap inside the dead time (the table's ``gap_in_dead_time``): the history before a
  restart (or a mid-run report) shows a gap among its d + 1 unseen intervals, after
  steady heating (:func:`heater_gap`); the bridge begins when the pipe is also :func:`settled` (or below the band only in the
  dip of an earlier gap: :func:`dip_of_a_gap`); step :data:`BEGAN`;
* :func:`gap_shown`: the newest gap interval has shown in the measurement;
* :func:`settled`: the pipe is within 2 % of the setpoint (at least 0.5 K);
* :func:`cap_reached`: d + 1 samples after the gap has shown, settled or not.

While the bridge runs the step is :data:`HELD`; it ends with :data:`SETTLED` (shown and
settled) or :data:`CAP_REACHED`. A sensor failure or a trip cancels it (the safe modes
take over). A gap reported while the bridge runs, or a restart asked for, extends it
until the newest gap has shown too.

Units: stamps integer ns, power W, temperatures degC.
"""

from dataclasses import dataclass, replace
import math
from typing import Callable, List, Optional, Sequence, Tuple

#: A converter report below this share of the power asked for over that interval is a
#: heater gap (the mid-run bridge; :func:`heater_gap` uses the same share).
HEATER_GAP_DEFICIT = 0.5

#: The band around the setpoint the pipe is :func:`settled` in: this share of the
#: setpoint, at least :data:`BAND_MIN_C`.
BAND_SHARE = 0.02
BAND_MIN_C = 0.5

# --- the bridge's step at a sample (``GapBridge.step``; the table's guards read it) ----
BEGAN = 'began'              # a bridge began at this sample
HELD = 'held'                # the bridge holds the power before the gap
SETTLED = 'settled'          # it ended: the gap has shown and the pipe is in band
CAP_REACHED = 'cap_reached'  # it ended: d + 1 samples after the gap has shown
STEPS = ('', BEGAN, HELD, SETTLED, CAP_REACHED)


@dataclass(frozen=True)
class Bridge:
    """A heater gap being bridged: ``power_w`` [W], the heating before the gap, is held
    at least until the sample at ``end_ns`` (the gap has shown in the measurement), then
    until the pipe is back in the band, at most until ``cap_ns``; ``why`` says what
    began it, at the sample ``began_ns``."""

    end_ns: int
    cap_ns: int
    power_w: float
    why: str
    began_ns: int = 0


def _median(xs: Sequence[float]) -> float:
    xs = sorted(xs)
    n = len(xs)
    return xs[n // 2] if n % 2 else 0.5 * (xs[n // 2 - 1] + xs[n // 2])


def heater_gap(history_w: Sequence[float], delay_samples: int, min_before: int = 3,
               deficit: float = HEATER_GAP_DEFICIT,
               spread: float = 0.2) -> Optional[Tuple[int, float]]:
    """A heater gap still inside the dead time, in the applied-power history of a
    restart: (samples to bridge, power before the gap [W]) or None.

    Parameters
    ----------
    history_w : sequence of float
        Powers applied over the intervals before the restart [W], oldest first,
        the newest last (the interval just before the restart's sample).
    delay_samples : int
        The process dead time d [samples]: an interval's power shows in the
        measurement d + 1 samples later, so the newest d + 1 intervals are not
        seen yet.
    min_before : int
        Heated intervals before the gap that must be known: those before the d + 1
        unseen ones (with fewer than ``min_before`` of those, as in a history that
        begins shortly before the restart, even inside the dead time, the unseen
        intervals before the newest run of gap intervals count too). The newest
        ``max(min_before, d + 1)`` of them are the power before the gap: their median,
        if they were steady (``spread``).
    deficit : float
        An interval is part of a gap when its power is below ``deficit`` times
        that median.
    spread : float
        The intervals before the gap count as steady when their range (max - min)
        is at most ``spread`` times their median.

    Returns
    -------
    (int, float) or None
        ``n``: samples from the restart's on until the newest gap interval has
        shown in the measurement (d + 1 samples after it); the power before the
        gap [W]. None without a gap in the unseen intervals, with fewer than
        ``min_before`` known heated intervals before the gap, or no steady heating
        before it (a gap while the pipe was heating up or changing is not bridged: the
        controller answers it). An earlier gap among the intervals before (below
        ``deficit`` times their median) does not count against steady heating: two
        gaps a few samples apart are both bridged.
    """
    d = int(delay_samples)
    hist = [float(p) for p in history_w]
    unseen = d + 1
    if d <= 0 or len(hist) <= int(min_before):
        return None
    want = max(int(min_before), unseen)
    shown, window = hist[:-unseen] if len(hist) > unseen else [], hist[-unseen:]
    # intervals between the oldest one kept and the oldest unseen one: unknown
    offset = unseen - len(window)
    # an earlier gap among them (already shown in the measurement) is not the heating
    # the pipe was held at: the steady intervals are the newest others, further back
    # if need be, at least min_before of them. The first estimate of that heating is the
    # median of the newest heated intervals (not of the newest intervals: after a long
    # gap, or two, most of those are 0 W, and their median said "no heating")
    heated = [p for p in shown if p > 0.0]
    before = []
    if heated:
        ref = _median(heated[-want:])
        before = [p for p in shown if p >= deficit * ref]
    if len(before) < int(min_before):
        # a history that begins shortly before (a converter that restarted keeps only the
        # reports since, its first one its own gap): the unseen intervals before the
        # newest gap are heating before the gap too, and count with the shown ones
        heated = [p for p in hist if p > 0.0]
        if not heated:
            return None
        ref = _median(heated[-want:])
        lows = [i for i, p in enumerate(window) if not p >= deficit * ref]
        start = lows[-1] if lows else len(window)
        while start - 1 in lows:
            start -= 1              # the newest run of gap intervals begins here
        before = [p for p in shown if p >= deficit * ref] + \
            [p for p in window[:start] if p >= deficit * ref]
    before = sorted(before[-want:])
    if len(before) < int(min_before):
        return None
    ref = _median(before)
    if not (ref > 0.0 and math.isfinite(ref)) or before[-1] - before[0] > spread * ref:
        return None
    low = [i for i, p in enumerate(window) if not p >= deficit * ref]
    if not low:
        return None
    newest = low[-1]            # window index, 0 = oldest unseen interval
    # the interval at window index i was applied over t_(k-unseen+offset+i); it shows in
    # the sample t_(k+offset+i): from the restart's sample k on, offset + i + 1 samples
    # until it has been measured once
    return offset + newest + 1, ref


# --- the named decisions ----------------------------------------------------------------
def settled(measurement_c: float, setpoint_c: float) -> bool:
    """The pipe is within :data:`BAND_SHARE` of the setpoint (at least
    :data:`BAND_MIN_C`)."""
    return abs(measurement_c - setpoint_c) <= max(BAND_SHARE * abs(setpoint_c), BAND_MIN_C)


def gap_shown(stamp_ns: int, bridge: Bridge) -> bool:
    """The sample at ``stamp_ns`` comes after the newest gap interval has shown."""
    return stamp_ns >= bridge.end_ns


def cap_reached(stamp_ns: int, bridge: Bridge) -> bool:
    """d + 1 samples have passed since the gap has shown: the bridge ends, settled or
    not."""
    return stamp_ns >= bridge.cap_ns


def dip_of_a_gap(history_w: Sequence[float], heating_w: float, delay_samples: int) -> bool:
    """True when the pipe's dip below the band is that of an earlier heater gap: one of
    the intervals that have shown in the measurement over the last d + 1 samples (this
    one included) was below :data:`HEATER_GAP_DEFICIT` times ``heating_w``, the steady
    heating before the gap (:func:`heater_gap`: the pipe was held in band by it, and
    what is out of the band is the gap's own effect)."""
    d = int(delay_samples)
    if d <= 0:
        return False
    unseen = d + 1
    # the sample at t_k shows the interval at t_k - (d + 1) h (the oldest of the
    # d + 1 that heater_gap counts as unseen): the last d + 1 samples showed these
    shown = list(history_w)[-2 * unseen + 1:len(history_w) - unseen + 1]
    return heating_w > 0.0 and any(p < HEATER_GAP_DEFICIT * heating_w for p in shown)


class GapBridge:
    """The bridge's state and its decisions (module docstring).

    Parameters
    ----------
    sample_period_ns : int or None
        h [ns] (None: no bridge is ever planned).
    delay_samples : callable
        The controller's dead time d [samples] (read at each decision: 0 means the
        controller does not know it, and nothing is bridged).
    emit : callable
        ``emit(message, stamp_ns, power_w)``: one 'bridge' log event.
    """

    def __init__(self, sample_period_ns: Optional[int], delay_samples: Callable[[], int],
                 emit: Callable[[str, int, float], None]):
        self.h_ns = sample_period_ns
        self._delay = delay_samples
        self._emit = emit
        self.active: Optional[Bridge] = None
        self.step = ''                  # the last sample's step (STEPS)
        self._gap_seen = None           # a heater gap reported mid-run: (stamp, W, W asked)
        self._extended_ns = None        # the sample of the bridge's last extension

    @property
    def enabled(self) -> bool:
        """A sample period and a known dead time: gaps can be bridged."""
        return self.h_ns is not None and self._delay() > 0

    def cancel(self) -> None:
        """A failure, a trip or a new timeline ends the bridge (and forgets a gap seen)."""
        self.active = None
        self._gap_seen = None
        self._extended_ns = None

    def plan(self, stamp_ns: int, measurement_c: float, setpoint_c: float,
             earlier_w: List[float], newest_w: float, why: str) -> Optional[Bridge]:
        """The :class:`Bridge` of a heater gap in ``earlier_w`` + the newest interval's
        ``newest_w`` when :func:`heater_gap` finds one and the pipe is :func:`settled`
        (or below the band in the :func:`dip_of_a_gap`); else None."""
        if not earlier_w or not self.enabled:
            return None
        hist = list(earlier_w) + [float(newest_w)]
        gap = heater_gap(hist, self._delay())
        if gap is None:
            return None
        n, p_before = gap
        y, r = float(measurement_c), float(setpoint_c)
        if not settled(y, r) and not (y < r and dip_of_a_gap(hist, p_before, self._delay())):
            return None
        return Bridge(stamp_ns + n * self.h_ns, stamp_ns + (n + self._delay() + 1) * self.h_ns,
                      p_before, why, stamp_ns)

    def begin(self, bridge: Optional[Bridge], stamp_ns: int) -> bool:
        """Begin bridging (``bridge`` None: nothing); True when it began."""
        if bridge is None:
            return False
        self.active = replace(bridge, began_ns=stamp_ns)
        self._extended_ns = None
        n = (bridge.end_ns - stamp_ns) // self.h_ns
        self._emit(f'heater gap inside the dead time at t = {stamp_ns * 1e-9:g} s '
                   f'({bridge.why}): {bridge.power_w:g} W, the power before the gap, held for '
                   f'at least {n} samples, then a bumpless restart', stamp_ns, bridge.power_w)
        return True

    def note_report(self, stamp_ns: int, got_w: float, asked_w: float) -> None:
        """The converter's report for an interval (``asked_w``: the answer in force over
        it, that of its own sample or, when the loop missed that sample, of an earlier
        one): ``got_w`` [W] below :data:`HEATER_GAP_DEFICIT` times ``asked_w`` is a
        heater gap in mid-run, taken up at the next sample (:meth:`take_gap`)."""
        if got_w < HEATER_GAP_DEFICIT * asked_w:
            self._gap_seen = (stamp_ns, got_w, asked_w)

    def gap_pending(self, stamp_ns: int) -> bool:
        """A mid-run gap was reported for an interval before the sample at ``stamp_ns``."""
        return self._gap_seen is not None and self._gap_seen[0] < stamp_ns

    def take_gap(self, stamp_ns: int, measurement_c: float, setpoint_c: float,
                 earlier_w: List[float]) -> None:
        """At the first sample after a mid-run gap was reported: a running bridge is
        extended until that gap too has shown; else one begins if :meth:`plan` gives one
        (otherwise the controller goes on, told of the metered power like any other
        interval)."""
        if not self.gap_pending(stamp_ns):
            return
        g, self._gap_seen = self._gap_seen, None
        gap_s, got_w, asked_w = g[0] * 1e-9, g[1], g[2]
        why = f'the converter applied {got_w:g} W over t = {gap_s:g} s, {asked_w:g} W asked'
        if self.active is not None:
            # the sample that gap interval shows in
            self._hold_until(g[0] + (self._delay() + 1) * self.h_ns, stamp_ns,
                             f'heater gap at t = {gap_s:g} s while bridging ({why})',
                             'until it has shown')
            return
        self.begin(self.plan(stamp_ns, measurement_c, setpoint_c, earlier_w, got_w, why),
                   stamp_ns)

    def extend_for_restart(self, stamp_ns: int, history_w: List[float], why: str) -> None:
        """A restart asked for while the bridge runs: it is extended until a gap in the
        newest intervals (``history_w``, the restart power last) has shown too."""
        gap = heater_gap(history_w, self._delay()) if self.enabled else None
        if gap is not None:
            self._hold_until(stamp_ns + gap[0] * self.h_ns, stamp_ns,
                             f'restart asked at t = {stamp_ns * 1e-9:g} s while bridging '
                             f'({why})', 'until the newest gap has shown')

    def _hold_until(self, shows_ns: int, stamp_ns: int, what: str, until: str) -> None:
        """Extend the bridge until ``shows_ns``; logged when a run of extensions at
        consecutive samples begins (a converter held at 0 W for many samples, by the
        limiter's enable or its own watchdog, extends it at every sample: one line, and
        the restart that ends the bridge says what it bridged)."""
        b = self.active
        if shows_ns <= b.end_ns:
            return
        b = self.active = replace(b, end_ns=shows_ns, cap_ns=max(
            b.cap_ns, shows_ns + (self._delay() + 1) * self.h_ns))
        quiet = self._extended_ns is not None and stamp_ns - self._extended_ns <= self.h_ns
        self._extended_ns = stamp_ns
        if not quiet:
            self._emit(f'{what}: {b.power_w:g} W held {until}', stamp_ns, b.power_w)

    def at_sample(self, stamp_ns: int, measurement_c: float,
                  setpoint_c: float) -> Optional[Bridge]:
        """The bridge at a valid sample in 'run': sets :attr:`step`; returns the bridge
        that ended here (:data:`SETTLED`, :data:`CAP_REACHED`: the caller restarts the
        controller from its power), else None."""
        b = self.active
        if b is None:
            self.step = ''
            return None
        if gap_shown(stamp_ns, b) and settled(measurement_c, setpoint_c):
            self.step, self.active = SETTLED, None
            return b
        if gap_shown(stamp_ns, b) and cap_reached(stamp_ns, b):
            self.step, self.active = CAP_REACHED, None
            return b
        self.step = BEGAN if b.began_ns == stamp_ns else HELD
        return None


__all__ = ['HEATER_GAP_DEFICIT', 'BAND_SHARE', 'BAND_MIN_C', 'Bridge', 'GapBridge',
           'heater_gap', 'settled', 'gap_shown', 'cap_reached',
           'dip_of_a_gap', 'STEPS', 'BEGAN', 'HELD', 'SETTLED', 'CAP_REACHED']
