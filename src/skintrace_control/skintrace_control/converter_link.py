"""The controller's view of the converter: the start/restart protocol and the
measured applied power (pure: no rclpy, no clock; the node feeds it counts and
messages).

Only the converter knows what it really applies: after its frequency limit, its
own command watchdog and whatever the commander's slew did. The plant node
(which plays the converter) publishes it on ``/heating/applied``
(``AppliedHeating``: the power applied over each interval [t_k, t_k + h),
stamped t_k). :class:`ConverterLink` keeps those reports and answers the three
questions the controller asks:

1. *May I act on a sample?* (:attr:`ConverterLink.ready`) Only when the path to
   the converter is known to be matched both ways: the power publisher has a
   subscriber (the commander) and the return path is matched, i.e. the
   converter's ``/heating/applied`` publisher is matched by our subscription and
   its first report (its present state, sent transient-local) has arrived. In
   ``source='auto'`` a graph without any ``/heating/applied`` publisher (a
   what-if replay, a test that plays the sensor) falls back to the commander's
   echo (``FrequencyCommand.expected_power_w``) as the return path. Until then
   the node is in mode ``'wait_link'`` and acts on nothing.
2. *What was applied over the interval of sample k?* (:meth:`applied_w`) The
   converter's report stamped t_k when the converter feeds back, else the
   commander's echo stamped t_k.
3. *Where do I (re)start from?* (:meth:`restart_power_w`) The newest power the
   converter reported (its watchdog may have taken it to 0 W while the
   controller, the commander or the converter itself was away), else the
   newest echo, else 0 W. Every start and restart of the controller (first
   sample, return from a sensor failure or a trip, link regained, and a
   report that the converter's own watchdog acted or no command reached it:
   :meth:`take_restart`) resets the observer from it, so the next request
   equals what is applied: bumpless, whatever the order in which processes
   came back. (On the paper plant, whose time constant is short against its
   six-sample dead time, a four-sample 0 Hz gap followed by the controller's
   usual law overshoots the setpoint by about 3 K; restarting from the measured
   0 W keeps it within 0.01 K: ``test_converter_link``.)

Sources (``source``): ``'auto'`` (the converter when one publishes, else the
echo), ``'converter'`` (wait for the converter whatever the graph), ``'commander'``
(the echo only: the behaviour before the converter fed back).

Stamps in integer ns, power in W, frequency in Hz.
"""

from dataclasses import dataclass
import math

from skintrace_infra.numbers import finite_float

from .applied_history import AppliedHistory

SOURCES = ('auto', 'converter', 'commander')


@dataclass(frozen=True)
class Report:
    """One converter report (``AppliedHeating``)."""

    stamp_ns: int
    power_w: float
    frequency_hz: float
    sample_period_s: float
    watchdog: bool = False
    command_received: bool = True
    limited: bool = False
    command_stamp_ns: int = None     # stamp of the command it applied (None: not said)
    enabled: bool = True             # the limiter's enable allowed heating (False: 0 W by it)


def followed_command(msg):
    """False when an AppliedHeating report says the converter's output did not follow a
    command it received: the temperature limiter's enable held it at 0 W, or its output
    was off while a frequency above 0 Hz was commanded (a local stop). Converters that
    report no enable (``enable_required`` False) are taken at their other fields."""
    if not getattr(msg, 'enable_required', False):
        return True
    return bool(msg.enabled) and (bool(msg.output_on) or not msg.commanded_frequency_hz > 0.0)


class ConverterLink:
    """See the module docstring.

    Parameters
    ----------
    source : {'auto', 'converter', 'commander'}
    history : int or AppliedHistory
        The applied-power history the reports and echoes go into (the controller
        core hands the link and the supervised loop the same one), or how many
        intervals a history of the link's own keeps.
    echo_fallback : bool
        Whether 'auto' may fall back to the commander's echo without a converter (False
        in real time: late answers make the echo say a heater gap was heating).
    """

    def __init__(self, source='auto', history=64, echo_fallback=True):
        if source not in SOURCES:
            raise ValueError(f'source must be one of {", ".join(SOURCES)}, got {source!r}')
        self.source = source
        self.echo_fallback = bool(echo_fallback)
        self.history = history if isinstance(history, AppliedHistory) else \
            AppliedHistory(int(history))
        self._newest = None       # newest Report of any kind (incl. the idle state)
        self._newest_echo = None  # (stamp_ns, power_w)
        self.power_subscribers = 0
        self.converter_publishers = 0     # matched /heating/applied publishers
        self.converter_on_graph = 0       # /heating/applied publishers the graph knows
        self.echo_publishers = 0          # matched /heating/frequency publishers
        self._was_ready = False
        self.lost_count = 0               # times the link went from ready to not ready
        self._restart_ns = None           # newest report asking for a restart (take_restart)

    # --- matching -------------------------------------------------------------
    def set_matched(self, power_subscribers, converter_publishers, echo_publishers,
                    converter_on_graph=0):
        """Counts from the node: subscribers of our power publisher, publishers
        matched by our ``/heating/applied`` and ``/heating/frequency``
        subscriptions, and ``/heating/applied`` publishers the graph knows.

        Returns
        -------
        str or None
            ``'ready'`` when the link just became ready, ``'lost'`` when it just
            stopped being ready, else None.
        """
        self.power_subscribers = int(power_subscribers)
        self.converter_publishers = int(converter_publishers)
        self.echo_publishers = int(echo_publishers)
        self.converter_on_graph = int(converter_on_graph)
        return self._edge()

    @property
    def edge_pending(self):
        """True when :attr:`ready` is not what the last edge said: a report made the link
        ready (or not) since the last :meth:`set_matched`; the node then asks again
        (with fresh counts) so that the edge is logged and a later loss is one."""
        return self.ready != self._was_ready

    def _edge(self):
        now = self.ready
        if now and not self._was_ready:
            self._was_ready = True
            return 'ready'
        if self._was_ready and not now:
            self._was_ready = False
            self.lost_count += 1
            return 'lost'
        return None

    @property
    def using_converter(self):
        """True when applied powers come from the converter's reports."""
        if self.source == 'commander':
            return False
        if self.source == 'converter' or not self.echo_fallback:
            return True
        # auto: the converter as soon as one is matched or known on the graph
        return self.converter_publishers > 0 or self.converter_on_graph > 0

    @property
    def ready(self):
        """The path to the converter is matched both ways (module docstring, 1.)."""
        # the commander both ways: it takes our power (a recorder or a monitor
        # subscribing heating/power alone does not count: its heating/frequency must
        # be matched here too)
        if self.power_subscribers < 1 or self.echo_publishers < 1:
            return False
        if self.using_converter:
            return self.converter_publishers > 0 and self._newest is not None
        return True

    def why_waiting(self):
        """One line: what the link waits for ('' when ready)."""
        if self.ready:
            return ''
        missing = []
        if self.power_subscribers < 1 or self.echo_publishers < 1:
            missing.append('the commander (heating/power matched, heating/frequency matched)')
        if self.using_converter:
            if self.converter_publishers < 1:
                missing.append('the converter\'s heating/applied publisher')
            elif self._newest is None:
                missing.append('the converter\'s first heating/applied report')
        return 'waiting for ' + ' and '.join(missing)

    # --- reports ----------------------------------------------------------------
    def on_report(self, stamp_ns, power_w, frequency_hz=math.nan, sample_period_s=0.0,
                  watchdog=False, command_received=True, limited=False, command_stamp_ns=None,
                  enabled=True):
        """A converter report; returns the :class:`Report` kept, or None when it
        was rejected (power not a finite number >= 0, stamp not an int >= 0).
        ``enabled`` False: the converter's output did not follow the command (the
        temperature limiter's enable held it at 0 W, or it was off:
        :func:`followed_command`), not the command as asked, like its watchdog."""
        p = finite_float(power_w)
        if p is None or p < 0.0 or not isinstance(stamp_ns, int) or stamp_ns < 0:
            return None
        h = finite_float(sample_period_s) or 0.0
        f = finite_float(frequency_hz)
        rep = Report(int(stamp_ns), p, f if f is not None else math.nan, h, bool(watchdog),
                     bool(command_received), bool(limited),
                     command_stamp_ns if isinstance(command_stamp_ns, int) else None,
                     bool(enabled))
        if h > 0.0:
            self.history.add_report(rep)
            if rep.watchdog or not rep.command_received or not rep.enabled:
                # the converter did not apply what was asked
                if self._restart_ns is None or rep.stamp_ns > self._restart_ns:
                    self._restart_ns = rep.stamp_ns
        newest = self._newest
        # newer stamp wins; at one stamp an interval report beats the idle state
        if newest is None or (rep.stamp_ns, h > 0.0) >= (newest.stamp_ns, newest.sample_period_s > 0):
            self._newest = rep
        return rep

    def on_echo(self, stamp_ns, expected_power_w):
        """The commander's echo (``FrequencyCommand``); False when rejected."""
        p = finite_float(expected_power_w)
        if p is None or p < 0.0 or not isinstance(stamp_ns, int):
            return False
        self.history.add_echo(int(stamp_ns), p)
        if self._newest_echo is None or stamp_ns >= self._newest_echo[0]:
            self._newest_echo = (int(stamp_ns), p)
        return True

    def take_restart(self, since_ns=None):
        """True once after a report said the converter's watchdog acted (or no
        command reached it) over an interval at or after ``since_ns`` (the first
        sample this controller acted on: the reports from before it, which a
        restarted controller receives as history, describe a past it starts from
        anyway): restart the controller from :meth:`restart_power_w`."""
        r = self._restart_ns
        self._restart_ns = None
        return r is not None and (since_ns is None or r >= since_ns)

    def applied_w(self, stamp_ns):
        """Power applied over the interval starting at ``stamp_ns`` from the source
        in use, or None when it has not been reported (yet)."""
        if self.using_converter:
            rep = self.history.report(stamp_ns)
            return None if rep is None else rep.power_w
        return self.history.echo_w(stamp_ns)

    def observer_power_w(self, rep):
        """The power the controller's observer is told was applied over ``rep``'s
        interval [W]: the converter's metered power when it did not apply the
        command as asked (its watchdog, no command received, its limit, the
        limiter's enable off), else the
        commander's echo of that command (its design-model power) when known.

        A converter that applied the command as asked meters the *true* power of
        the commanded frequency; fed to the observer, a static-curve error of the
        design model (a few per cent) looks like a power limit to the LADRC, and the
        integral action it gets through its observer stops short of the setpoint.
        Told the echo, the curve error is a gain error the observer absorbs, as in
        the in-process loop (which is told the echo) (docs/safety.md, R14).
        A command for another sample (the previous one, held while the answer
        to this one was late) is not "as asked": the meter then."""
        if rep.watchdog or not rep.command_received or rep.limited or not rep.enabled:
            return rep.power_w
        if rep.command_stamp_ns is not None and rep.command_stamp_ns != rep.stamp_ns:
            return rep.power_w
        echo = self.history.echo_w(rep.stamp_ns)
        return rep.power_w if echo is None else echo

    def history_behind(self, stamp_ns, sample_period_ns):
        """True while the converter's interval reports are known to lag the sample at
        ``stamp_ns``: some have arrived, but not yet the one for the interval just
        before it. A restarted controller receives the converter's transient-local
        history in a burst that can come after its first sample; started without it,
        every interval between counts as 0 W (R4), so its first start waits (R2).
        The history comes oldest first, the converter's idle state (stamped when it
        started, ``sample_period_s`` 0) at its head: an idle state alone that is older
        than the sample is such a head, not a cold start (taken as one, a controller
        restarted beside a heating converter started from the idle state's 0 W).
        False without converter reports (a cold start, or the commander's echo in use)."""
        if not self.using_converter:
            return False
        newest = self.newest_interval_ns
        if newest is None:
            if self._newest is None:
                return False
            newest = self._newest.stamp_ns
        h = int(sample_period_ns)
        return newest < int(stamp_ns) - h - h // 2

    @property
    def newest_interval_ns(self):
        """Stamp [ns] of the newest interval report kept (None before any)."""
        return self.history.newest_report_ns

    def report(self, stamp_ns):
        """The converter's :class:`Report` for the interval at ``stamp_ns`` (or None)."""
        return self.history.report(stamp_ns)

    @property
    def newest(self):
        """The newest converter :class:`Report` (None before any)."""
        return self._newest

    @property
    def converter_power_w(self):
        """Newest power the converter reported [W] (NaN before any)."""
        return self._newest.power_w if self._newest is not None else math.nan

    def restart_power_w(self):
        """The power to (re)start the controller from [W] (module docstring, 3.)."""
        if self.using_converter and self._newest is not None:
            return self._newest.power_w
        if self._newest_echo is not None:
            return self._newest_echo[1]
        if self._newest is not None:
            return self._newest.power_w
        return 0.0


class FirstStartGate:
    """The first start's wait for the converter's history (pure; the controller node offers
    it every sample until it has started).

    A sample is held while :meth:`ConverterLink.history_behind` says the reports lag it,
    for at most ``limit_ns`` of wall time from the first sample held; the report that
    completes the history releases the held sample (:meth:`released`).

    Parameters
    ----------
    sample_period_ns : int
        Sample period h [ns].
    timeout_s : float >= 0
        Longest wait [s of wall time] before starting without the full history (the
        controller's ``applied_power_timeout_s``); 0: :data:`DEFAULT_WAIT_S`.
    """

    #: verdicts of :meth:`offer`
    START, LATE, WAIT, HELD = 'start', 'late', 'wait', 'held'
    #: the wait when the timeout is 0 (no applied-power timeout) [s]
    DEFAULT_WAIT_S = 1.0

    def __init__(self, sample_period_ns, timeout_s):
        self.h_ns = int(sample_period_ns)
        self.set_timeout_s(timeout_s)
        self._held = None          # (sample, stamp [ns], wall ns of the first held sample)

    def set_timeout_s(self, timeout_s):
        """A new longest wait [s] (0: :data:`DEFAULT_WAIT_S`); a sample held keeps its start."""
        self.limit_ns = int((float(timeout_s) or self.DEFAULT_WAIT_S) * 1e9)

    @property
    def held(self):
        """The sample held now (None when none is)."""
        return None if self._held is None else self._held[0]

    def offer(self, link, sample, stamp_ns, wall_ns):
        """What to do with ``sample`` (stamp ``stamp_ns``) at wall time ``wall_ns``:
        ``START`` (the history is complete, or there is none to wait for), ``LATE`` (held
        for longer than the limit: start without it), ``WAIT`` (held now, the first time)
        or ``HELD`` (held, still waiting). The newest sample offered is the one held."""
        if not link.history_behind(stamp_ns, self.h_ns):
            self._held = None
            return self.START
        since = wall_ns if self._held is None else self._held[2]
        if wall_ns - since > self.limit_ns:
            self._held = None
            return self.LATE
        verdict = self.WAIT if self._held is None else self.HELD
        self._held = (sample, int(stamp_ns), since)
        return verdict

    def released(self, link):
        """The held sample once the history no longer lags it (to offer again and start
        on), else None."""
        if self._held is None or link.history_behind(self._held[1], self.h_ns):
            return None
        return self._held[0]


__all__ = ['followed_command', 'ConverterLink', 'FirstStartGate', 'Report', 'SOURCES']
