"""The supervised control loop: controller + supervisor + applied-power bookkeeping.

One pure object (no rclpy, no clock of its own) that the ``ladrc_controller``
node, the in-process simulator (:func:`skintrace_control.closed_loop.simulate`)
and the tests drive with the same calls. Time enters only as arguments:
sample stamps and tick times in ns of sim time, ``wall_ns`` in ns of a
monotonic wall clock (for the applied-power timeout only).

Protocol per sample k (stamp t_k)::

    answers = loop.on_sample(t_k, y_k, wall_ns)   # [] while it waits, else [Answer...]
    ... send answer.power_w (HeatingPower stamped answer.stamp_ns) ...
    answers = loop.on_applied(t_k, p_applied)     # the power applied over t_k's sample

1. :meth:`SupervisedLoop.on_sample` hands the sample to the
   :class:`~skintrace_control.supervision.Supervisor`; a valid sample in mode
   'run' updates the controller (after a bumpless re-initialisation when the
   supervisor asks for one); the supervisor's mode decides the power sent.
   While the applied power of the previous answer has not come back, a new
   sample waits in a buffer (at most ``applied_power_timeout_s`` of wall time),
   so the controller sees its inputs in the same order as in-process whatever
   the delivery order between topics. ``applied_power_timeout_s`` 0: no wait.
   A repeated stamp gets the cached answer (``Answer.repeated``); an older
   stamp is ignored.
2. :meth:`SupervisedLoop.on_applied` reports the power applied over the
   sample stamped ``stamp_ns``; ``source`` says who knows it: ``'echo'`` (the
   commander's ``expected_power_w``), ``'converter'`` (the converter's own
   measurement, the authority: it is used whenever it is known) or
   ``'assumed'``. It releases buffered samples.
3. :meth:`SupervisedLoop.poll` (the node's wall timer): when the oldest
   buffered sample has waited ``applied_power_timeout_s``, the request is taken
   as applied (an ``'applied_timeout'`` event) and the buffer is processed.
   :meth:`SupervisedLoop.next_deadline_ns` says when that is (None while no
   sample waits), so the node arms one timer for it instead of polling.
4. :meth:`SupervisedLoop.on_tick` (sim time passes without a sample: the
   node's stale timer, or a sample that never reached the controller in
   :func:`simulate`) and :meth:`SupervisedLoop.on_data_stale` (a wall-clock
   watchdog says the data is stale while sim time stands still) put the loop
   in its safe mode; each returns a *notice* (``Answer.notice``: power in the
   safe mode, stamped with the tick time, not the answer to a sample) or None.
5. :meth:`SupervisedLoop.reset_trip` clears a latched trip when it is safe.

Restart policy (``Answer.restart_power_w``: the power the controller is
re-initialised from on its bumpless return after a sensor failure or a trip):

* the newest power the *converter* reported (``source='converter'``), if any
  report has come since the failure began: it is measured;
* else, after stale data, the newest echo of a command sent since the data
  went stale (safe-mode notices are answered too), or 0 W when none came: the
  far side's watchdog has switched the heater off (assumed, and said so in
  the event);
* else the power of the newest applied-power report (echo or assumed).

With the power it also hands the controller the history of the powers applied
over the intervals before (:meth:`SupervisedLoop.earlier_power_w`, from every
report it was given, :meth:`SupervisedLoop.note_applied` included), so that
a dead-time compensator expects a heater gap that is still inside the dead
time (the converter's 0 Hz while the controller was away or the link was
cut) instead of answering it, d samples later, as a disturbance (docs/safety.md,
R4).

Heater-gap bridge (docs/safety.md, R5 and R6): a heater gap inside the dead time of
the history a restart starts from, or reported by the converter in mid-run, is bridged
(:class:`~skintrace_control.heater_gap.GapBridge`, which holds the bridge's state and
makes its decisions): the loop holds the power before the gap (answers in mode 'run',
``output`` None, ``Answer.bridging``; event 'bridge') and then restarts the controller
bumplessly from it. Every applied power the loop is told goes into the one
:class:`~skintrace_control.applied_history.AppliedHistory` (shared with the link to the
converter in the controller core). ``bench/bench_bridge_sweep.py`` sweeps compound
faults against the bridge.

Events (:attr:`SupervisedLoop.events`, emptied by :meth:`take_events`): every
supervision edge (alarm set/cleared, sensor failure/recovery, trip latched and
reset, with cause and value), every mode change and every restart and
applied-power timeout, each once: the node logs each one, unthrottled.
:attr:`SupervisedLoop.mode_changes` keeps ``{'t_s', 'mode', 'reason'}`` of
every mode change; :attr:`SupervisedLoop.trips` counts trips.

Units: temperatures degC, power W, stamps and wall times integer ns.
"""

from collections import deque
from dataclasses import dataclass
import math

from skintrace_infra.numbers import finite_float, require_finite
from skintrace_infra.stamps import TIME_BACK_STAMPS, StampOrder

from .applied_history import APPLIED_SOURCES, AppliedHistory
from .heater_gap import GapBridge, HEATER_GAP_DEFICIT
from .supervision import SupervisionConfig, Supervisor

#: Answers kept for judging a converter report against the answer in force over its
#: interval (:meth:`SupervisedLoop.on_applied`); more than the dead time of the plants here.
ANSWERS_KEPT = 16

#: Consecutive samples stamped before the last answered one after which the loop
#: takes the converter's time to have gone back (it restarted) and follows it
#: (the commander applies the same rule to the power requests: one constant).
TIME_BACK_SAMPLES = TIME_BACK_STAMPS


@dataclass(frozen=True)
class LoopEvent:
    """One line for the log, never throttled.

    ``kind``: a supervision event kind (:data:`~skintrace_control.supervision.EVENT_KINDS`)
    or 'mode', 'restart', 'bridge', 'applied_timeout'. ``level``: 'info', 'warn' or
    'error'. ``stamp_ns``: sample or tick time [ns] (None if unknown).
    ``value``: the measurement [degC] or power [W] it is about (NaN if none).
    """

    kind: str
    level: str
    message: str
    stamp_ns: int = None
    value: float = math.nan


@dataclass(frozen=True)
class Answer:
    """What the loop sends for one sample (or, ``notice`` True, for one tick).

    ``power_w`` is finite and >= 0. ``output`` is the controller's
    ControlOutput when it ran for this sample, else None. ``verdict`` the
    supervisor's Verdict. ``applied_power_w`` the newest applied power known
    when the answer was made [W]. ``restart_power_w`` the power the controller
    was re-initialised from before this update (None when it was not).
    ``repeated``: the cached answer to a repeated sample (send it again, change
    nothing).
    """

    stamp_ns: int
    power_w: float
    mode: str
    output: object
    verdict: object
    setpoint_c: float
    applied_power_w: float
    notice: bool = False
    restart_power_w: float = None
    repeated: bool = False
    bridging: bool = False
    bridge_step: str = ''
    mode_reason: str = ''
    trip_value_c: float = math.nan
    trip_cause: str = ''
    low_alarm_limit_c: float = math.nan
    high_alarm_limit_c: float = math.nan


@dataclass(frozen=True)
class RestartPlan:
    """Where a start or restart begins (:meth:`SupervisedLoop.plan_restart`, R3-R5).

    ``power_w``: the applied power the controller is re-initialised from [W];
    ``earlier_w``: the powers over the intervals before, oldest first [W]; ``bridge``:
    a heater gap inside the dead time to bridge first (None: none); ``reason``: why
    this power; ``note``: a warning for the log ('' when none).
    """

    power_w: float
    earlier_w: list
    bridge: object
    reason: str
    note: str = ''


@dataclass
class _Applied:
    stamp_ns: int = None
    power_w: float = 0.0
    source: str = 'assumed'


@dataclass
class _Waiting:
    stamp_ns: int
    temperature_c: object
    wall_ns: int
    setpoint_c: float = None


class Unsupervised:
    """The bare loop: every sample goes to the controller, its request is sent.

    A stand-in for :class:`~skintrace_control.supervision.Supervisor` with the
    same interface, for studies of the control law alone (tuning searches,
    identification, the paper's figures), where a trip or an alarm is not part
    of the question. Mode is always 'run'; a non-finite measurement reaches the
    controller, which raises ValueError. Never used by a node.
    """

    mode = 'run'
    alarm_limits_c = (math.nan, math.nan)
    trip_value_c = math.nan
    trip_cause = ''
    last_valid_stamp_ns = None
    stale_after_ns = 0

    def __init__(self):
        from .supervision import Alarms
        self.alarms = Alarms()
        self._last = None

    def set_setpoint(self, setpoint_c):
        pass

    def set_alarm_limits(self, low_c=None, high_c=None):
        pass

    def check_sample(self, stamp_ns, temperature_c):
        from .supervision import Verdict
        self.last_valid_stamp_ns = stamp_ns
        return Verdict(kind='ok', use_measurement=True, reinit=False, mode='run',
                       alarms=self.alarms, measurement_c=temperature_c)

    def power_override(self, requested_power_w, last_good_power_w):
        return requested_power_w, 'run'

    def tick(self, now_ns):
        return None

    def mark_stale(self, cause, now_ns=None):
        return None

    def restart_time(self, stamp_ns):
        pass

    def is_plausible(self, temperature_c):
        return finite_float(temperature_c) is not None

    def take_events(self):
        return ()

    def reset_trip(self, reason=''):
        return True, 'no supervision: no trip'


def earliest_ns(*deadlines_ns):
    """The earliest of some deadlines [ns], None ones ignored; None when all are None
    (nothing is due)."""
    due = [int(d) for d in deadlines_ns if d is not None]
    return min(due) if due else None


class WallStaleWatch:
    """The wall-clock stale check of a node (pure: wall times enter as arguments).

    No temperature sample for ``stale_wall_s`` of wall time makes the data stale
    whatever sim time says (a cut link also stops ``/clock``); the notice is
    repeated every ``stale_wall_s`` while no sample comes. The node tells it of
    every sample (:meth:`on_sample`), arms one wall timer for :meth:`due_ns` (a
    retriggerable deadline: every sample moves it) and asks :meth:`check` when
    the timer fires.

    The limit is at least ``periods`` times the wall time per sample period the recent
    samples came at (the shortest of the last :data:`PACE_SAMPLES` intervals, scaled by
    their stamps): in real time at a slow pace (1x with h = 10 s, a field transmitter)
    the wall check then waits as many sample periods as the sim-time check does, instead
    of calling a sample late by a few ms of jitter a failed sensor. In lockstep and fast
    real time the samples come far faster and ``stale_wall_s`` alone sets it.

    The check is due ``grace_s`` after the data became stale (a timer at the exact
    moment would lose its race to a sample due then).

    Parameters
    ----------
    stale_wall_s : float >= 0
        Wall time without a sample after which the data is stale [s]; 0: off.
    grace_s : float >= 0
        How much later than that the check is due [s] (default 0.05).
    periods : float >= 0
        The least limit in sample periods of wall time at the samples' pace (0: none).
    sample_period_ns : int, optional
        h [ns], to scale an interval between samples whose stamps are more than one
        period apart (None: every interval counts as one period).
    """

    #: Intervals between samples the pace is taken from (the shortest of them).
    PACE_SAMPLES = 3

    def __init__(self, stale_wall_s=0.0, grace_s=0.05, periods=0.0, sample_period_ns=None):
        self.stale_wall_s = stale_wall_s
        g = require_finite('grace_s', grace_s, minimum=0.0)
        self._grace_ns = int(round(g * 1e9))
        self.periods = require_finite('periods', periods, minimum=0.0)
        self._h_ns = sample_period_ns
        self._pace_ns = deque(maxlen=self.PACE_SAMPLES)   # wall ns per sample period
        self._last_stamp_ns = None
        #: wall time of the last sample [ns] (None before any)
        self.last_sample_wall_ns = None
        #: wall time of the last stale notice since that sample [ns] (None: none)
        self.reported_ns = None

    @property
    def stale_wall_s(self):
        return self._period_ns * 1e-9

    @property
    def limit_ns(self):
        """The wall time without a sample after which the data is stale [ns] (0: off)."""
        if not self._period_ns:
            return 0
        pace = min(self._pace_ns) if self._pace_ns else 0
        return max(self._period_ns, int(self.periods * pace))

    @stale_wall_s.setter
    def stale_wall_s(self, value):
        t = require_finite('stale_wall_s', value, minimum=0.0)
        self._period_ns = int(round(t * 1e9))

    def on_sample(self, wall_ns, stamp_ns=None):
        """A sample stamped ``stamp_ns`` arrived at wall time ``wall_ns`` [ns] (any sample
        with a stamp: the sensor talks, whatever it says)."""
        last, last_stamp = self.last_sample_wall_ns, self._last_stamp_ns
        if not isinstance(stamp_ns, int):
            stamp_ns = None
        if (stamp_ns is not None and last is not None and last_stamp is not None
                and stamp_ns > last_stamp and wall_ns > last):
            n = (stamp_ns - last_stamp) / self._h_ns if self._h_ns else 1.0
            self._pace_ns.append(int((wall_ns - last) / max(n, 1.0)))
        if stamp_ns is not None and (last_stamp is None or stamp_ns != last_stamp):
            self._last_stamp_ns = stamp_ns
        self.last_sample_wall_ns = int(wall_ns)
        self.reported_ns = None

    def due_ns(self):
        """Wall time [ns] of the next stale notice: ``stale_wall_s`` + ``grace_s``
        after the last sample, or after the last notice; None when off or before
        any sample."""
        if not self._period_ns or self.last_sample_wall_ns is None:
            return None
        since = self.reported_ns if self.reported_ns is not None else self.last_sample_wall_ns
        return since + self.limit_ns + self._grace_ns

    def check(self, wall_ns):
        """True when a stale notice is due at ``wall_ns`` [ns] (it is then counted as
        given: the next one is due :attr:`limit_ns` later); else False."""
        due = self.due_ns()
        if due is None or wall_ns < due:
            return False
        self.reported_ns = int(wall_ns)
        return True


class SupervisedLoop:
    """Controller, supervisor and the applied-power protocol; see the module doc.

    Parameters
    ----------
    controller : Ladrc or Pid
        Anything with ``reset(y, applied_power_w, setpoint_c=)``,
        ``update(y, r)`` and ``set_applied_power(p)``.
    supervision : SupervisionConfig, Supervisor or Unsupervised, optional
        Default ``SupervisionConfig()``.
    setpoint_c : float
        Setpoint [degC] (changeable: :attr:`setpoint_c`).
    applied_power_timeout_s : float >= 0
        Wall time a sample waits for the previous sample's applied power [s];
        0: never wait (the request is taken as applied).
    sample_period_s : float > 0, optional
        h [s], for the applied-power history of a restart; default the
        controller's ``config.sample_period_s`` (None: no history is used).
    history_samples : int >= 1
        Intervals of applied power a restart hands the controller.
    history : AppliedHistory, optional
        The applied-power history (the controller core shares its own with the link
        to the converter); default a new one of ``4 * history_samples`` intervals.
    """

    def __init__(self, controller, supervision=None, setpoint_c=80.0,
                 applied_power_timeout_s=2.0, sample_period_s=None, history_samples=32,
                 history=None):
        self.controller = controller
        if sample_period_s is None:
            sample_period_s = getattr(getattr(controller, 'config', None), 'sample_period_s', None)
        self._h_ns = None if sample_period_s is None else int(round(float(sample_period_s) * 1e9))
        self.history_samples = int(history_samples)
        self.history = history if history is not None else \
            AppliedHistory(4 * max(self.history_samples, 1))

        if isinstance(supervision, (Supervisor, Unsupervised)):
            self.supervisor = supervision
        else:
            self.supervisor = Supervisor(supervision if supervision is not None
                                         else SupervisionConfig())
        if isinstance(self.supervisor, Supervisor):
            # the flatline check waits for the controller's dead time: a healthy sensor
            # repeats its value for d samples after a step of the heating
            self.supervisor.plant_delay_samples = max(self.supervisor.plant_delay_samples,
                                                      self._delay())
        self._setpoint_c = None
        self.setpoint_c = setpoint_c
        self.applied_power_timeout_s = applied_power_timeout_s
        self.last_good_power_w = 0.0
        self._applied = _Applied()
        self._awaiting = None           # stamp whose applied power is outstanding
        self._buffer = deque()          # _Waiting samples
        self._order = StampOrder(TIME_BACK_SAMPLES)   # the answered samples' stamps (R13)
        # the newest answers to samples (the converter applies each until the next one
        # comes): a report for an interval without an answer of its own (the loop missed
        # or was late for its sample) is judged against the answer in force
        self._answers = deque(maxlen=ANSWERS_KEPT)
        self._updated_last = False      # did the last answer update the controller?
        self._notice_stamp = None       # stamp of the last notice (its echo is accepted)
        self._stale_since = None        # stamp at which stale data was detected (restart policy)
        self._failure_since = None      # stamp at which the present failure/trip began
        self._mode = self.supervisor.mode
        self.mode_reason = ''
        self.mode_changes = []
        self.trips = 0
        self.events = []
        self._restart_requested = ''    # request_restart(): the reason, '' when none
        self.gap_bridge = GapBridge(self._h_ns, self._delay, lambda message, stamp, power:
                                    self._event('bridge', 'info', message, stamp, power))

    # --- settings ------------------------------------------------------------
    @property
    def _last_stamp(self):
        """The last answered sample's stamp [ns] (None before any)."""
        return self._order.newest

    @_last_stamp.setter
    def _last_stamp(self, stamp_ns):
        self._order.newest = None if stamp_ns is None else int(stamp_ns)

    @property
    def setpoint_c(self):
        """The setpoint [degC]; the relative alarm limits follow it."""
        return self._setpoint_c

    @setpoint_c.setter
    def setpoint_c(self, value):
        r = require_finite('setpoint_c', value)
        if r != self._setpoint_c:
            self._setpoint_c = r
            self.supervisor.set_setpoint(r)

    @property
    def applied_power_timeout_s(self):
        return self._timeout_s

    @applied_power_timeout_s.setter
    def applied_power_timeout_s(self, value):
        t = require_finite('applied_power_timeout_s', value, minimum=0.0)
        self._timeout_s = t

    # --- read-outs -------------------------------------------------------------
    @property
    def mode(self):
        return self.supervisor.mode

    @property
    def alarms(self):
        return self.supervisor.alarms

    @property
    def applied_power_w(self):
        """Newest applied power known [W]."""
        return self._applied.power_w

    @property
    def applied_source(self):
        """Who reported :attr:`applied_power_w`: 'assumed', 'echo' or 'converter'."""
        return self._applied.source

    @property
    def bridging(self):
        """True while a heater gap is being bridged (the power before it held)."""
        return self.gap_bridge.active is not None

    @property
    def buffered(self):
        """Number of samples waiting for an applied power."""
        return len(self._buffer)

    def take_events(self):
        """The events since the last call (each returned once)."""
        out, self.events = self.events, []
        return out

    # --- events ----------------------------------------------------------------
    def _event(self, kind, level, message, stamp=None, value=math.nan):
        self.events.append(LoopEvent(kind, level, message, stamp, float(value)))

    _LEVEL = {'trip': 'error', 'sensor_failure': 'warn', 'low_alarm': 'warn',
              'high_alarm': 'warn'}

    def _absorb(self, verdict, stamp):
        """Log the supervisor's edges and note a mode change."""
        reason = ''
        for ev in verdict.events + self.supervisor.take_events():
            self._event(ev.kind, self._LEVEL.get(ev.kind, 'info'), ev.message,
                        ev.stamp_ns if ev.stamp_ns is not None else stamp, ev.value_c)
            if ev.kind == 'trip':
                self.trips += 1
            if ev.kind in ('sensor_failure', 'trip', 'sensor_recovered', 'trip_reset') and not reason:
                reason = ev.message
        self._note_mode(stamp, reason or verdict.message)

    def _note_mode(self, stamp, reason):
        mode = self.supervisor.mode
        if mode == self._mode:
            return
        old, self._mode = self._mode, mode
        if old == 'init' and mode == 'run':
            reason = 'first valid sample'
        if mode != 'run' and self._failure_since is None:
            self._failure_since = stamp
        if mode == 'run':
            self._failure_since = None
        self.mode_reason = reason
        t_s = None if stamp is None else stamp * 1e-9
        self.mode_changes.append({'t_s': t_s, 'mode': mode, 'reason': reason})
        level = 'info' if mode == 'run' else ('error' if mode == 'tripped' else 'warn')
        at = '' if t_s is None else f' at t = {t_s:g} s'
        self._event('mode', level, f'mode {old} -> {mode}{at}: {reason}', stamp)

    # --- samples -----------------------------------------------------------------
    def on_sample(self, stamp_ns, temperature_c, wall_ns=0, setpoint_c=None):
        """A temperature sample arrived; returns the answers to send now (list).

        Parameters
        ----------
        stamp_ns : int
            Sample stamp [ns of sim time].
        temperature_c : float
            The measurement, anything (NaN, inf, non-numbers are classified).
        wall_ns : int
            Monotonic wall time of arrival [ns] (for the applied-power timeout).
        setpoint_c : float, optional
            Set :attr:`setpoint_c` before this sample is processed (a schedule).
        """
        # one stamp-order rule (R13, shared with the commander): the same stamp gets the
        # cached answer, an older one is ignored; TIME_BACK_SAMPLES older ones in a row (new
        # ones, or one sample published again and again while its plant waits for the
        # answer) say the plant's clock started over: it restarted behind us
        order = self._order.classify(stamp_ns)
        if order == 'same':
            return [self._repeat()]
        if order == 'old':
            return []
        if order == 'back':
            self._time_went_back(stamp_ns)
        if self._buffer and stamp_ns <= self._buffer[-1].stamp_ns:
            return []
        if self._awaiting is not None:
            if self._timeout_s > 0:
                self._buffer.append(_Waiting(stamp_ns, temperature_c, wall_ns, setpoint_c))
                return []
            self._awaiting = None
        if setpoint_c is not None:
            self.setpoint_c = setpoint_c
        return [self._process(stamp_ns, temperature_c)]

    def _time_went_back(self, stamp_ns):
        """The converter's samples come from an earlier time than the last one answered
        (a simulated plant restarted, a bag replayed from its start): forget the old
        timeline (its answered stamp, awaited report and applied history) and restart
        the controller bumplessly on this sample."""
        old = self._last_stamp
        self._event('restart', 'warn', f'the converter\'s samples went back in time from '
                    f't = {old * 1e-9:g} s to t = {stamp_ns * 1e-9:g} s: it restarted; the '
                    'loop follows its new time', stamp_ns)
        self._last_stamp = None
        self._answers.clear()
        self._awaiting = None
        self._buffer.clear()
        self.history.forget_applied()
        # the newest applied power, re-stamped as the interval just before this sample
        # (the restart starts from it; the new timeline's reports then replace it)
        a = self._applied
        if a.stamp_ns is not None:
            self._applied = _Applied(stamp_ns - (self._h_ns or 1), a.power_w, a.source)
        self.gap_bridge.cancel()
        self._stale_since = None
        self.supervisor.restart_time(stamp_ns)
        self.request_restart('the converter\'s time went back')

    def _repeat(self):
        a = self._last_answer
        return Answer(**{**a.__dict__, 'repeated': True})

    def _process(self, stamp, temperature_c):
        verdict = self.supervisor.check_sample(stamp, temperature_c)
        self._mark_stale_from(verdict, stamp)
        out = None
        restart = None
        bridge = self.gap_bridge
        if verdict.use_measurement and self.supervisor.mode == 'run':
            y = verdict.measurement_c
            if self._restart_requested and bridge.active is not None and not verdict.reinit:
                # asked again while bridging (the converter's watchdog report for a gap
                # interval came a sample late): the bridge goes on, over any new gap; its
                # end is the bumpless restart. Restarting here, in the gap's dip (out of
                # the band), would leave the LADRC to answer the dip (R6)
                power, how = self._restart_power()
                bridge.extend_for_restart(stamp, self.earlier_power_w(stamp) + [power],
                                          f'{self._restart_requested}; {how}')
                self._restart_requested = ''
            if verdict.reinit or self._restart_requested:
                bridge.cancel()
                plan = self.plan_restart(stamp, y,
                                         asked='' if verdict.reinit else self._restart_requested)
                self._restart_requested = ''
                restart = plan.power_w
                if not bridge.begin(plan.bridge, stamp):
                    self._reset_controller(stamp, y, plan.power_w, plan.reason, plan.earlier_w)
                self._stale_since = None
            elif bridge.gap_pending(stamp):
                bridge.take_gap(stamp, y, self._setpoint_c, self.earlier_power_w(stamp))
            ended = bridge.at_sample(stamp, y, self._setpoint_c)
            if ended is not None:
                self._reset_controller(stamp, y, ended.power_w,
                                       f'after bridging a heater gap; {ended.why}',
                                       self.earlier_power_w(stamp))
                restart = ended.power_w
            if bridge.active is not None:
                requested = bridge.active.power_w
            else:
                out = self.controller.update(y, self._setpoint_c)
                requested = out.power_w
        else:
            bridge.cancel()
            bridge.step = ''
            requested = self.last_good_power_w
        power, mode = self.supervisor.power_override(requested, self.last_good_power_w)
        if mode == 'run':
            self.last_good_power_w = power
        self._updated_last = out is not None
        self._absorb(verdict, stamp)
        ans = self._answer(stamp, power, mode, out, verdict, restart=restart)
        self._last_stamp = stamp
        self._answers.append(ans)
        self._awaiting = stamp
        return ans

    def _answer(self, stamp, power, mode, out, verdict, notice=False, restart=None):
        sup = self.supervisor
        low, high = sup.alarm_limits_c
        return Answer(stamp_ns=stamp, power_w=float(power), mode=mode, output=out,
                      verdict=verdict, setpoint_c=self._setpoint_c,
                      applied_power_w=self._applied.power_w, notice=notice,
                      restart_power_w=restart, mode_reason=self.mode_reason,
                      bridging=self.gap_bridge.active is not None and not notice,
                      bridge_step='' if notice else self.gap_bridge.step,
                      trip_value_c=sup.trip_value_c, trip_cause=sup.trip_cause,
                      low_alarm_limit_c=low, high_alarm_limit_c=high)

    def _restart_power(self):
        """(power [W], why) the controller restarts from (module doc)."""
        a = self._applied
        since = self._failure_since
        fresh = a.stamp_ns is not None and (since is None or a.stamp_ns >= since)
        if a.source == 'converter' and fresh:
            return a.power_w, f'measured by the converter for t = {a.stamp_ns * 1e-9:g} s'
        if self._stale_since is not None:
            if a.stamp_ns is not None and a.stamp_ns >= self._stale_since:
                return a.power_w, (f'{a.source} of the command for t = {a.stamp_ns * 1e-9:g} s, '
                                   'sent during the stale data')
            return 0.0, ('assumed: after stale data the far side\'s watchdog has switched the '
                         'heater off')
        if a.stamp_ns is None:
            return 0.0, 'assumed: no applied power reported yet'
        return a.power_w, f'{a.source} of the command for t = {a.stamp_ns * 1e-9:g} s'

    def _reset_controller(self, stamp, y, power, why, earlier):
        self.controller.reset(y, power, setpoint_c=self._setpoint_c, earlier_power_w=earlier)
        hist = (f'; the {len(earlier)} intervals before from the applied history, '
                f'{min(earlier):g} to {max(earlier):g} W' if earlier else '')
        self._event('restart', 'info', f'bumpless restart at t = {stamp * 1e-9:g} s from '
                    f'{y:g} degC and {power:g} W ({why}{hist})', stamp, power)

    def _delay(self):
        return int(getattr(getattr(self.controller, 'config', None), 'delay_samples', 0) or 0)

    def request_restart(self, reason):
        """Re-initialise the controller bumplessly on the next valid sample in 'run', from
        :meth:`_restart_power` (the converter's measured power when it reported): e.g. the
        converter's own watchdog acted, or the link to it was lost and regained."""
        self._restart_requested = str(reason) or 'restart requested'

    # --- applied power -------------------------------------------------------------
    def on_applied(self, stamp_ns, power_w, source='echo', requested_power_w=None):
        """The power applied over the sample stamped ``stamp_ns`` [W]; returns the
        answers to buffered samples it released (list).

        A report for the awaited stamp (or, from the converter, for the last
        answered sample) reaches the controller when it ran for that sample;
        the echo of a safe-mode notice only feeds the restart policy; older
        reports are ignored. A non-finite power is not used, but it still ends
        the wait.

        ``requested_power_w`` (the request the echo answers, when the sender
        says) tells the echo of a safe-mode notice from the echo of the answer
        when both carry the same stamp (a stale tick at sim time t_k that ran
        before sample t_k arrived).
        """
        if source not in APPLIED_SOURCES:
            raise ValueError(f'source must be one of {APPLIED_SOURCES}, got {source!r}')
        try:
            p = float(power_w)
        except (TypeError, ValueError):
            p = math.nan
        awaited = self._awaiting is not None and stamp_ns == self._awaiting
        if (awaited and requested_power_w is not None and stamp_ns == self._notice_stamp
                and self._last_answer is not None
                and requested_power_w != self._last_answer.power_w):
            awaited = False     # the notice's echo, not the answer's
        known = awaited or stamp_ns in (self._last_stamp, self._notice_stamp)
        if known or source == 'converter':
            # the history of a restart: the converter's every report, echoes only of
            # what this loop sent (not a commander's own watchdog 0 Hz at some stamp)
            self.history.note(stamp_ns, p, source)
        if math.isfinite(p) and known:
            a = self._applied
            rank, old_rank = APPLIED_SOURCES.index(source), APPLIED_SOURCES.index(a.source)
            newer = a.stamp_ns is None or stamp_ns > a.stamp_ns or (
                stamp_ns == a.stamp_ns and (rank > old_rank or (awaited and rank == old_rank)))
            if newer:
                self._applied = _Applied(stamp_ns, p, source)
                if self._updated_last and stamp_ns == self._last_stamp and (
                        awaited or source == 'converter'):
                    self.controller.set_applied_power(p)
        if source == 'converter' and math.isfinite(p):
            a = self._answer_in_force(stamp_ns)
            if (a is not None and a.mode == 'run' and not a.notice
                    and p < HEATER_GAP_DEFICIT * a.power_w):
                # the converter heated far less than this loop asked for (the commander's
                # watchdog sent 0 Hz before a late answer, a command lost): a heater gap
                # in mid-run, bridged like the gap of a restart (module doc). The
                # interval need not be the one just answered: under load the loop can
                # miss the sample of the very interval the watchdog's 0 Hz was applied
                # over, or answer the next sample before this report is taken
                self.gap_bridge.note_report(stamp_ns, p, a.power_w)
        if awaited:
            self._awaiting = None
            return self._release()
        return []

    @property
    def _last_answer(self):
        """The newest answer to a sample (None before any, or after a new timeline)."""
        return self._answers[-1] if self._answers else None

    def _answer_in_force(self, stamp_ns):
        """The answer the converter was applying over the interval at ``stamp_ns``: the
        newest kept answer to a sample at or before it (None when none is kept)."""
        for a in reversed(self._answers):
            if a.stamp_ns <= stamp_ns:
                return a
        return None

    def note_applied(self, stamp_ns, power_w, source='converter'):
        """Keep a report of the power applied over the interval at ``stamp_ns`` for
        the history of a restart only (a report that is not an answer in the
        protocol: the converter's history received after a restart, reports
        while the link is not ready)."""
        if source not in APPLIED_SOURCES:
            raise ValueError(f'source must be one of {APPLIED_SOURCES}, got {source!r}')
        try:
            p = float(power_w)
        except (TypeError, ValueError):
            return
        self.history.note(stamp_ns, p, source)

    def earlier_power_w(self, stamp_ns):
        """Powers applied over the intervals before the last one ahead of the sample
        at ``stamp_ns`` [W], oldest first: t_k - M h ... t_k - 2 h (M =
        ``history_samples``), from the reports kept, from the oldest one on; an
        interval without a report is taken as 0 W (nothing reached the converter,
        its watchdog held 0 Hz; a report merely late makes the controller expect
        a dip that does not come: it answers with less heating, the safe side).
        Empty without a sample period or reports (:meth:`AppliedHistory.earlier_w`)."""
        if self._h_ns is None:
            return []
        return self.history.earlier_w(stamp_ns, self.history_samples, self._h_ns)

    def initialise(self, stamp_ns, measurement_c, applied_power_w):
        """First start of the controller at the sample ``stamp_ns`` from ``applied_power_w``
        [W] (a node restarted beside a heating converter), with the history kept.

        The power over the interval just before the sample is the report for it when
        the history has one; when the history has reports, but not that one yet (a
        restarted node's first sample can come before the converter's transient-local
        history has all arrived), it is taken as 0 W, as :meth:`earlier_power_w` takes
        every interval without a report: a converter that heated is then answered
        with less heating (the safe side). ``applied_power_w`` is used only without
        such a history: the newest report may be long past, and the converter's
        watchdog may have held 0 Hz since (docs/safety.md, R2 and R4)."""
        plan = self.plan_restart(stamp_ns, measurement_c, first_start_w=applied_power_w)
        if plan.note:
            self._event('restart', 'warn', f'first start at t = {stamp_ns * 1e-9:g} s: '
                        f'{plan.note}', stamp_ns, plan.power_w)
        self.controller.reset(measurement_c, plan.power_w, earlier_power_w=plan.earlier_w)
        # a controller started beside a converter that held 0 Hz while no controller
        # ran (its watchdog): the same heater gap as at a restart, bridged the same way
        self.gap_bridge.begin(plan.bridge, stamp_ns)

    def plan_restart(self, stamp_ns, measurement_c, first_start_w=None, asked=''):
        """The one restart planner: the :class:`RestartPlan` of a start or restart at the
        sample ``stamp_ns`` measuring ``measurement_c`` [degC] (R3-R5).

        A first start (``first_start_w``, the power the link reports [W]) begins from the
        report for the interval just before the sample (0 W when the history has
        reports, but not that one yet); a restart (``asked``: why it was requested, ''
        for a return from a failure or a trip) from :meth:`_restart_power`. Either way
        the history before is :meth:`earlier_power_w`, and a heater gap inside the dead
        time of it (:func:`heater_gap`, with the pipe at the setpoint or in the dip of
        an earlier gap) is the plan's bridge.
        """
        earlier = self.earlier_power_w(stamp_ns)
        if first_start_w is not None:
            # the report for the interval just before the sample, when the history has it
            power, note = (float(first_start_w), '') if self._h_ns is None else \
                self.history.interval_before_w(stamp_ns, self._h_ns, first_start_w)
            reason = f'first start beside the converter at {power:g} W'
        else:
            power, reason = self._restart_power()
            note = ''
            if asked:
                reason = f'{asked}; {reason}'
        bridge = self.gap_bridge.plan(stamp_ns, measurement_c, self._setpoint_c, earlier,
                                      float(power), reason)
        return RestartPlan(power, earlier, bridge, reason, note)

    def _release(self):
        out = []
        while self._buffer and self._awaiting is None:
            w = self._buffer.popleft()
            if w.setpoint_c is not None:
                self.setpoint_c = w.setpoint_c
            out.append(self._process(w.stamp_ns, w.temperature_c))
        return out

    def next_deadline_ns(self):
        """The wall time [ns] at which :meth:`poll` must next be called: when the
        oldest buffered sample has waited ``applied_power_timeout_s`` for the
        previous sample's applied power. None when no sample waits (nothing is
        due: the node arms no timer). It moves when a report releases the
        buffer, a sample is buffered or the timeout is changed; ask again after
        each call."""
        if not self._buffer or self._awaiting is None:
            return None
        return self._buffer[0].wall_ns + int(round(self._timeout_s * 1e9))

    def poll(self, wall_ns):
        """The applied-power timeout, at wall time ``wall_ns`` [ns]: when it is at or
        past :meth:`next_deadline_ns`, the awaited request is taken as applied and
        the buffer is processed; returns the released answers (list, empty before
        the deadline or when nothing waits)."""
        due = self.next_deadline_ns()
        if due is None or wall_ns < due:
            return []
        stamp = self._awaiting
        self._event('applied_timeout', 'warn',
                    f'no applied power for t = {stamp * 1e-9:g} s within {self._timeout_s:g} s; '
                    'taking the requested power as applied', stamp)
        self._awaiting = None
        if self._last_answer is not None and self._last_answer.stamp_ns == stamp:
            a = self._applied
            if a.stamp_ns is None or stamp > a.stamp_ns:
                self._applied = _Applied(stamp, self._last_answer.power_w, 'assumed')
        return self._release()

    # --- stale data ------------------------------------------------------------------
    def on_tick(self, now_ns):
        """Sim time ``now_ns`` has come without a (valid) sample: the stale check.

        Returns a notice Answer (stamped ``now_ns``) while the data is stale,
        else None.
        """
        return self._stale_notice(self.supervisor.tick(now_ns), now_ns)

    def on_data_stale(self, reason, now_ns=None):
        """The data is stale by a wall-clock watchdog (sim time may stand still).

        Returns a notice Answer, stamped ``now_ns`` (default: the last stamp
        answered), or None when the data was already known to be stale.
        """
        stamp = now_ns if now_ns is not None else (self._last_stamp or 0)
        return self._stale_notice(self.supervisor.mark_stale(reason, stamp), stamp,
                                  only_new=True)

    def _mark_stale_from(self, verdict, stamp):
        """Remember when stale data raised the sensor failure (restart policy)."""
        if self._stale_since is None and any(
                ev.kind == 'sensor_failure' and 'stale' in ev.message for ev in verdict.events):
            self._stale_since = stamp

    def _stale_notice(self, verdict, stamp, only_new=False):
        if verdict is None or verdict.kind != 'stale':
            return None
        self._mark_stale_from(verdict, stamp)
        self._absorb(verdict, stamp)
        if only_new and not verdict.events:
            return None
        power, mode = self.supervisor.power_override(self.last_good_power_w,
                                                     self.last_good_power_w)
        self._notice_stamp = stamp
        return self._answer(stamp, power, mode, None, verdict, notice=True)

    # --- trip ---------------------------------------------------------------------------
    def reset_trip(self, reason=''):
        """:meth:`Supervisor.reset_trip`; the event and mode change are filed."""
        ok, message = self.supervisor.reset_trip(reason)
        for ev in self.supervisor.take_events():
            self._event(ev.kind, 'info', ev.message, ev.stamp_ns, ev.value_c)
        self._note_mode(self.supervisor.last_valid_stamp_ns, message)
        return ok, message


__all__ = ['SupervisedLoop', 'Unsupervised', 'Answer', 'LoopEvent', 'APPLIED_SOURCES',
           'RestartPlan', 'HEATER_GAP_DEFICIT',
           'WallStaleWatch', 'earliest_ns']
