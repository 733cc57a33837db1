"""The heating controller's core: events in, actions out (pure: no rclpy, no clock).

One object, :class:`ControllerCore`, holds the controller's whole life: the link to the
converter (:class:`~skintrace_control.converter_link.ConverterLink`), the first start's
wait for the converter's history (:class:`~skintrace_control.converter_link.FirstStartGate`),
the supervised loop (:class:`~skintrace_control.supervised_loop.SupervisedLoop`: the
controller, the supervisor, the applied-power protocol and the heater-gap bridge of
:mod:`~skintrace_control.heater_gap`), the one applied-power history both the link and
the loop keep their reports in
(:class:`~skintrace_control.applied_history.AppliedHistory`) and the wall-clock stale
check. The ``ladrc_controller`` node turns messages and timers into
events and the returned actions into publishes, logs and timers, and nothing else;
:func:`skintrace_control.closed_loop.simulate`, the tests and the benchmarks feed the
same events from arrays::

    actions = core.handle(Sample(stamp_ns, temperature_c, wall_ns))
    actions = core.handle(ConverterReport(stamp_ns, power_w, ..., wall_ns=wall_ns))
    actions = core.handle(CommanderEcho(stamp_ns, expected_power_w, requested_power_w))
    actions = core.handle(LinkCounts(power_subscribers, converter_publishers, ...))
    actions = core.handle(WallDeadline(wall_ns, sim_now_ns))
    actions = core.handle(SimTick(sim_now_ns))
    actions = core.handle(ResetTrip(reason))
    actions = core.handle(ParameterChange({'setpoint_c': 75.0}))
    actions = core.handle(FlowMeasured(velocity_m_s))
    actions = core.handle(LimiterObserved(stamp_ns, mode, cause, alarms))

Actions are frozen dataclasses: :class:`PublishPower`, :class:`PublishState`,
:class:`Log`, :class:`ArmWallTimer`, :class:`RestartStaleTimer`, :class:`StateChanged`,
:class:`TripResetAnswer`. The state (:attr:`ControllerCore.state`) is one of
:data:`~skintrace_control.controller_states.STATES`; it moves only by the table
:data:`~skintrace_control.controller_states.TRANSITIONS` (a :class:`StateChanged`
action names the row). Events that need the link's matched counts (a sample or a
report while the link is not known to be ready: :attr:`ControllerCore.wants_counts`)
carry them (``counts``), read by the node at that moment. The operating modes
(:class:`~skintrace_control.operating_modes.ModeHook`, optional) set the loop's setpoint
and alarm limits before each sample acted on; ``operating_mode`` is a parameter change,
the pipe's flow an event. The independent limiter's state (:class:`LimiterObserved`) is
shown in the state and on ``/diagnostics`` and moves nothing: the core has no event that
resets the limiter or changes its limit.

Units: temperatures degC, power W, stamps and wall times integer ns.
"""

from dataclasses import dataclass, field, replace
import math
from types import SimpleNamespace
from typing import Optional, Protocol, Sequence

from . import controller_states as S
from .applied_history import AppliedHistory
from .converter_link import ConverterLink, FirstStartGate
from .supervised_loop import SupervisedLoop, WallStaleWatch, earliest_ns


# --- the controller and the supervisor the core drives ----------------------------------
class ControlLaw(Protocol):
    """What the core needs of a controller (Ladrc, Pid)."""

    config: object

    def reset(self, measurement_c: float, applied_power_w: float = 0.0,
              setpoint_c: Optional[float] = None, earlier_power_w: Sequence[float] = ()): ...

    def update(self, measurement_c: float, setpoint_c: float): ...

    def set_applied_power(self, applied_power_w: float) -> None: ...

    def retune(self, **changes) -> None: ...


class SupervisorLike(Protocol):
    """What the core needs of a supervisor (Supervisor, Unsupervised)."""

    mode: str
    alarms: object
    alarm_limits_c: tuple
    trip_value_c: float
    trip_cause: str
    last_valid_stamp_ns: Optional[int]
    stale_after_ns: int

    def set_setpoint(self, setpoint_c: float) -> None: ...

    def check_sample(self, stamp_ns: int, temperature_c: object): ...

    def power_override(self, requested_power_w: float, last_good_power_w: float): ...

    def tick(self, now_ns: int): ...

    def mark_stale(self, cause: str, now_ns: Optional[int] = None): ...

    def restart_time(self, stamp_ns: int) -> None: ...

    def take_events(self): ...

    def reset_trip(self, reason: str = ''): ...

    def set_alarm_limits(self, low_c: Optional[float] = None,
                         high_c: Optional[float] = None) -> None: ...

    def is_plausible(self, temperature_c: object) -> bool: ...


# --- events -------------------------------------------------------------------------------
@dataclass(frozen=True)
class LinkCounts:
    """The matched counts of the link's three paths (and the ``heating/applied``
    publishers the graph knows)."""

    power_subscribers: int
    converter_publishers: int
    echo_publishers: int
    converter_on_graph: int = 0
    kind = S.LINK


@dataclass(frozen=True)
class Sample:
    """A temperature sample: stamp [ns of sim time], the reading (anything), its
    arrival [ns of wall time], the frame id (the circuit)."""

    stamp_ns: int
    temperature_c: object
    wall_ns: int = 0
    frame_id: str = ''
    counts: Optional[LinkCounts] = None
    setpoint_c: Optional[float] = None
    kind = S.SAMPLE


@dataclass(frozen=True)
class ConverterReport:
    """The converter's report of what it applied over the interval at ``stamp_ns``."""

    stamp_ns: int
    power_w: float
    frequency_hz: float = math.nan
    sample_period_s: float = 0.0
    watchdog: bool = False
    command_received: bool = True
    limited: bool = False
    command_stamp_ns: Optional[int] = None
    wall_ns: int = 0
    counts: Optional[LinkCounts] = None
    #: the converter's output followed the command (False: the temperature limiter's
    #: enable held it at 0 W, or its output was off: converter_link.followed_command)
    enabled: bool = True
    kind = S.REPORT


@dataclass(frozen=True)
class CommanderEcho:
    """The commander's echo of a command (its stamp, the power its model expects, the
    request it answers)."""

    stamp_ns: int
    expected_power_w: float
    requested_power_w: Optional[float] = None
    kind = S.ECHO


@dataclass(frozen=True)
class WallDeadline:
    """The wall timer fired (applied-power timeout, wall-clock stale check)."""

    wall_ns: int
    sim_now_ns: int
    kind = S.WALL_DEADLINE


@dataclass(frozen=True)
class SimTick:
    """The sim-time stale timer fired at sim time ``now_ns``."""

    now_ns: int
    kind = S.SIM_TICK


@dataclass(frozen=True)
class ResetTrip:
    reason: str = ''
    kind = S.RESET_TRIP


@dataclass(frozen=True)
class ParameterChange:
    """Accepted parameter values (name -> value); ValueError from :meth:`ControllerCore.handle`
    rejects them all."""

    changes: dict
    wall_ns: int = 0
    kind = S.PARAMETERS


@dataclass(frozen=True)
class FlowMeasured:
    """The pipe's flow velocity [m/s] (``/pipe/flow``), for the operating modes."""

    velocity_m_s: float
    kind = S.FLOW


@dataclass(frozen=True)
class LimiterObserved:
    """The independent limiter's newest state (``limiter/state``): ``mode`` ('waiting',
    'armed' or 'tripped'), the latched ``cause`` ('' when none), the active ``alarms``,
    ``test`` (the trip came from the ground-fault test button), stamp [ns]."""

    stamp_ns: int
    mode: str
    cause: str = ''
    alarms: tuple = ()
    test: bool = False
    kind = S.LIMITER


# --- actions ------------------------------------------------------------------------------
@dataclass(frozen=True)
class PublishPower:
    """A HeatingPower (``notice``: a safe-mode notice, not the answer to a sample);
    ``output`` the controller's ControlOutput when it ran for this sample, else None (not
    part of the message)."""

    stamp_ns: int
    power_w: float
    unlimited_power_w: float
    limited: bool
    mode: str
    frame_id: str = ''
    notice: bool = False
    output: object = field(default=None, compare=False)


@dataclass(frozen=True)
class StateSnapshot:
    """A ControllerState's fields (``mode`` a state of the machine)."""

    stamp_ns: int
    frame_id: str
    controller_type: str
    mode: str
    mode_reason: str
    setpoint_c: float
    measurement_c: float
    predicted_c: float = math.nan
    observer_states: tuple = ()
    total_disturbance: float = math.nan
    proportional_term_w: float = 0.0
    integral_term_w: float = 0.0
    derivative_term_w: float = 0.0
    disturbance_term_w: float = 0.0
    power_w: float = math.nan
    applied_power_w: float = math.nan
    alarm_low_temperature: bool = False
    alarm_high_temperature: bool = False
    alarm_sensor_failure: bool = False
    trip_over_temperature: bool = False
    trip_temperature_c: float = math.nan
    trip_cause: str = ''
    low_alarm_limit_c: float = math.nan
    high_alarm_limit_c: float = math.nan
    link_ready: bool = False
    converter_feedback: bool = False
    converter_power_w: float = math.nan
    operating_mode: str = ''
    effective_setpoint_c: float = math.nan
    coldest_c: float = math.nan
    no_touch_time_s: float = math.nan
    preheat_ready: bool = False
    flow_velocity_m_s: float = math.nan
    limiter_mode: str = ''
    limiter_tripped: bool = False
    limiter_cause: str = ''
    limiter_alarms: tuple = ()


@dataclass(frozen=True)
class PublishState:
    """A ControllerState; ``output`` the controller's ControlOutput when it ran for this
    sample (None otherwise; not part of the message)."""

    snapshot: StateSnapshot
    output: object = None


@dataclass(frozen=True)
class Log:
    """A log line: ``level`` 'info', 'warn' or 'error'; ``kind`` what it is about (a
    :class:`~skintrace_control.supervised_loop.LoopEvent` kind, 'link', 'first_start',
    'rejected', 'report_ignored'); ``throttle_s`` > 0: a per-sample line the node may
    throttle."""

    level: str
    kind: str
    message: str
    throttle_s: float = 0.0
    stamp_ns: Optional[int] = None
    value: float = math.nan


@dataclass(frozen=True)
class ArmWallTimer:
    """Arm the one wall timer for ``due_wall_ns`` (None: cancel it)."""

    due_wall_ns: Optional[int]


@dataclass(frozen=True)
class RestartStaleTimer:
    """Restart the sim-time stale timer (``period_ns`` None: keep its period)."""

    period_ns: Optional[int] = None


@dataclass(frozen=True)
class StateChanged:
    """The state moved by the table's row ``row`` (1-based, T<row> in docs/safety.md)."""

    old: str
    new: str
    event: str
    guard: str
    row: int
    stamp_ns: Optional[int] = None


@dataclass(frozen=True)
class TripResetAnswer:
    ok: bool
    message: str


@dataclass(frozen=True)
class CoreConfig:
    """The core's settings (the node's parameters)."""

    controller_type: str = 'ladrc'
    converter_feedback: str = 'auto'
    echo_fallback: bool = True   # 'auto' may use the commander's echo (not in real time)
    sample_period_s: float = 10.0
    applied_power_timeout_s: float = 2.0
    stale_wall_s: float = 0.0
    tunable: tuple = ()          # parameters that retune the controller
    publish_state: bool = True   # False: no PublishState for answers (an in-process run)


class ControllerCore:
    """See the module docstring.

    Parameters
    ----------
    controller : ControlLaw
    supervisor : SupervisorLike
    config : CoreConfig
    setpoint_c : float
        The setpoint parameter [degC] (the operating mode may hold another).
    modes : ModeHook, optional
        The operating modes.
    """

    #: Intervals the applied-power history keeps: four times the 32 a restart hands the
    #: controller, so a restart after a long gap still finds the heating before it.
    HISTORY_INTERVALS = 128

    def __init__(self, controller, supervisor, config=CoreConfig(), setpoint_c=80.0,
                 modes=None):
        self.config = config
        self.modes = modes
        self.setpoint_param_c = float(setpoint_c)
        h = float(config.sample_period_s)
        self.h_ns = int(round(h * 1e9))
        self.history = AppliedHistory(self.HISTORY_INTERVALS)
        self.link = ConverterLink(config.converter_feedback, history=self.history,
                                  echo_fallback=config.echo_fallback)
        self.loop = SupervisedLoop(controller, supervisor, setpoint_c=setpoint_c,
                                   applied_power_timeout_s=config.applied_power_timeout_s,
                                   sample_period_s=h, history=self.history)
        self.controller = controller
        self.supervisor = self.loop.supervisor
        self.gate = FirstStartGate(self.h_ns, config.applied_power_timeout_s)
        # the sim-time stale timer fires h/2 after a sample would have been stale (the
        # detection delay of an h/2 poll), then polls every h/2 until data is back
        self.stale_period_ns = self.supervisor.stale_after_ns + self.h_ns // 2
        # the wall-clock one waits at least as many sample periods at the samples' pace
        self.wall_stale = WallStaleWatch(config.stale_wall_s,
                                         periods=self.supervisor.stale_after_ns / self.h_ns,
                                         sample_period_ns=self.h_ns)
        self.state = S.WAIT_LINK
        self.started = False            # the controller has been initialised once
        self.first_acted_ns = None      # stamp of the first sample it acted on
        self.restart_pending = False    # the link was lost: restart when it is back
        self.frame_id = ''
        self.last_snapshot = None
        self._last_power = None         # the last answer's PublishPower (a repeat re-sends it)
        self._wait_reported = None      # stamp of the last sample told it waits
        # the newest sample that came before the link was first ready: acted on once it is
        # (a plant that publishes sample 0 while the controller's discovery is a few ms
        # behind would otherwise run its first interval unanswered: 0 W; on a pipe held
        # hot, whose time constant is short, one unheated interval is a dip of tens of K)
        self._link_held = None
        self._armed_ns = None           # the wall deadline the timer is armed for
        self._stale_polling = False
        self.limiter = None             # newest LimiterObserved (None: never heard from)
        self._bridge_step = ''          # the heater-gap bridge's step in this event's answers

    # --- read-outs -----------------------------------------------------------------------
    @property
    def setpoint_c(self):
        return self.loop.setpoint_c

    @property
    def wants_counts(self):
        """True when the next sample or report should carry the link's matched counts."""
        return not self.link.ready or self.link.edge_pending

    def facts(self):
        return S.Facts(link_ready=self.link.ready,
                       held=not self.started and self.gate.held is not None,
                       supervisor_mode=self.supervisor.mode, bridging=self.loop.bridging,
                       bridge_step=self._bridge_step)

    def status_values(self):
        """Extra (key, value) strings for /diagnostics (the operating modes', the limiter's)."""
        out = list(self.modes.diagnostics()) if self.modes is not None else []
        f = self._limiter_fields()
        return out + [('limiter_mode', f['limiter_mode'] or 'unknown'),
                      ('limiter_cause', f['limiter_cause'] or 'none'),
                      ('limiter_alarms', ','.join(f['limiter_alarms']) or 'none')]

    def status_fields(self):
        """Keyword arguments of :func:`skintrace_infra.diagnostics.controller_status`."""
        st, sup = self.last_snapshot, self.supervisor
        al = sup.alarms
        return dict(
            mode=st.mode if st is not None else self.state,
            measurement_c=st.measurement_c if st is not None else math.nan,
            setpoint_c=self.loop.setpoint_c, alarm_low=al.low, alarm_high=al.high,
            sensor_failure=al.sensor_failure, trip=al.trip, trip_cause=sup.trip_cause,
            trip_temperature_c=sup.trip_value_c,
            power_w=st.power_w if st is not None else math.nan,
            applied_power_w=self.loop.applied_power_w,
            converter_power_w=self.link.converter_power_w,
            converter_feedback=self.link.using_converter, link_ready=self.link.ready,
            stale_data='stale' in (st.mode_reason if st is not None else ''),
            stamp_s=st.stamp_ns * 1e-9 if st is not None else math.nan)

    # --- the one entry point ---------------------------------------------------------------
    def handle(self, event):
        """Handle one event; returns the actions (list), in the order to carry them out."""
        out = []
        self._bridge_step = ''
        getattr(self, '_on_' + event.kind)(event, out)
        self._move(event.kind, out, getattr(event, 'stamp_ns', None))
        return out

    def _move(self, event, out, stamp=None):
        new, row = S.next_state(self.state, event, self.facts())
        if row is not None and new != self.state:
            out.append(StateChanged(self.state, new, event, row.guard,
                                    S.TRANSITIONS.index(row) + 1, stamp))
        self.state = new

    # --- samples ------------------------------------------------------------------------------
    def _on_sample(self, ev, out):
        self.wall_stale.on_sample(ev.wall_ns, ev.stamp_ns)
        self.frame_id = ev.frame_id
        if self.wants_counts:
            self._take_counts(ev.counts, out)
            if not self.link.ready:
                if not self.started:
                    self._link_held = ev
                self._wait_state(ev, S.WAIT_LINK, self.link.why_waiting(), out)
                return
        self._link_held = None   # a sample acted on (or held for the history) supersedes it
        if not self.started:
            if self._first_waits(ev, out):
                return
            self._first_start(ev)
        elif self.link.using_converter and self.link.take_restart(self.first_acted_ns):
            self.loop.request_restart("the converter's own watchdog acted")
        if self.restart_pending:
            self.loop.request_restart('the link to the converter was lost and is back')
            self.restart_pending = False
        y = ev.temperature_c
        if self.modes is not None:   # the mode's setpoint and alarm limits, its measurement
            y = self.modes.before_sample(ev.stamp_ns * 1e-9, [y], self.setpoint_param_c,
                                         self.loop)
        self._send(self.loop.on_sample(ev.stamp_ns, y, ev.wall_ns, setpoint_c=ev.setpoint_c),
                   out)

    def _first_waits(self, ev, out):
        """True (the sample is held) while the converter's history lags the first sample."""
        gate = self.gate
        verdict = gate.offer(self.link, ev, ev.stamp_ns, ev.wall_ns)
        t = ev.stamp_ns * 1e-9
        if verdict == gate.LATE:
            out.append(Log('warn', 'first_start', f'first start at t = {t:g} s without the '
                           "converter's full history (it did not arrive within "
                           f'{gate.limit_ns * 1e-9:g} s)', stamp_ns=ev.stamp_ns))
        elif verdict == gate.WAIT:
            newest = self.link.newest_interval_ns
            why = ("waiting for the converter's history " + (
                f'(its reports so far end at t = {newest * 1e-9:g} s)' if newest is not None
                else '(only its idle state so far, from t = '
                     f'{self.link.newest.stamp_ns * 1e-9:g} s)'))
            out.append(Log('info', 'first_start', f'first start at t = {t:g} s {why}',
                           stamp_ns=ev.stamp_ns))
        if verdict in (gate.WAIT, gate.HELD):
            self._wait_state(ev, S.WAIT_HISTORY, "waiting for the converter's history", out)
            return True
        return False

    def _first_start(self, ev):
        """Initialise the controller from the power the converter reports applied (0 W at
        a cold start; the converter's power beside a heating converter). A first sample the
        supervisor cannot use is left to it (no start yet)."""
        if not self.supervisor.is_plausible(ev.temperature_c):
            return
        self.loop.initialise(ev.stamp_ns, float(ev.temperature_c), self.link.restart_power_w())
        self.started = True
        self.first_acted_ns = ev.stamp_ns
        self.link.take_restart()   # the history from before this start is no restart

    def _wait_state(self, ev, mode, why, out):
        """A sample not acted on (link not ready, first start held): its state, once."""
        if ev.stamp_ns == self._wait_reported:
            return
        first = self._wait_reported is None
        self._wait_reported = ev.stamp_ns
        if first and mode == S.WAIT_LINK:
            out.append(Log('info', 'link', f'sample at {ev.stamp_ns * 1e-9:g} s not acted on: '
                           f'{why} (mode wait_link)', stamp_ns=ev.stamp_ns))
        t = ev.temperature_c
        self._publish_state(self._snapshot(
            ev.stamp_ns, mode, why, float(t) if isinstance(t, float) else math.nan), out)

    # --- converter and commander --------------------------------------------------------------
    def _on_converter_report(self, ev, out):
        link = self.link
        rep = link.on_report(ev.stamp_ns, ev.power_w, ev.frequency_hz, ev.sample_period_s,
                             ev.watchdog, ev.command_received, ev.limited, ev.command_stamp_ns,
                             enabled=ev.enabled)
        if rep is None:
            out.append(Log('warn', 'report_ignored', f'ignoring converter report at '
                           f'{ev.stamp_ns * 1e-9:g} s: power {ev.power_w!r} W', throttle_s=5.0,
                           stamp_ns=ev.stamp_ns))
            return
        if self.wants_counts:
            # (the first report can make the link ready between two matched events: its
            # edge is taken here, so that it is logged and a later loss is a loss)
            self._take_counts(ev.counts, out)
        if rep.sample_period_s > 0:
            p = link.observer_power_w(rep)
            if link.using_converter:
                self._send(self.loop.on_applied(ev.stamp_ns, p, source='converter'), out)
            elif link.source != 'commander':
                # every report goes into the history a (re)start fills the dead time from,
                # the ones from before this controller and from a cut link included
                self.loop.note_applied(ev.stamp_ns, p, 'converter')
        if not self.started:
            held = self.gate.released(link)
            if held is not None:   # the history is complete: start on it
                self._on_sample(replace(held, wall_ns=ev.wall_ns, counts=ev.counts), out)
        self._release_link_held(ev.wall_ns, out)

    def _on_commander_echo(self, ev, out):
        self.link.on_echo(ev.stamp_ns, ev.expected_power_w)
        if self.link.using_converter:
            return   # the converter's report is the applied power, not this echo
        self._send(self.loop.on_applied(ev.stamp_ns, ev.expected_power_w, source='echo',
                                        requested_power_w=ev.requested_power_w), out)

    def _on_link_counts(self, ev, out):
        self._take_counts(ev, out)
        self._release_link_held(None, out)

    def _release_link_held(self, wall_ns, out):
        """The link just became ready before the first start: act on the sample that
        came while it was not (the newest; at most one sample period old, since the next
        sample replaces it), as if it came now."""
        held = self._link_held
        if held is None or self.started or not self.link.ready:
            return
        self._link_held = None
        self._on_sample(replace(held, wall_ns=held.wall_ns if wall_ns is None else wall_ns,
                                counts=None), out)

    def _take_counts(self, counts, out):
        """Matched counts -> the link's state; its edges logged (and the wall timer
        re-armed at an edge: the stale check runs only while the link is ready)."""
        if counts is None:
            return
        link = self.link
        edge = link.set_matched(counts.power_subscribers, counts.converter_publishers,
                                counts.echo_publishers, counts.converter_on_graph)
        if edge == 'ready':
            src = 'the converter (heating/applied)' if link.using_converter else \
                "the commander's echo (no converter reports)"
            out.append(Log('info', 'link', f'link to the converter matched both ways; applied '
                           f'power from {src}, restart power {link.restart_power_w():g} W'))
        elif edge == 'lost':
            self.restart_pending = self.started
            out.append(Log('warn', 'link', f'link to the converter lost ({link.why_waiting()}); '
                           'samples wait (mode wait_link)'))
        if edge is not None:
            self._arm(out)

    # --- timers ---------------------------------------------------------------------------
    def _on_wall_deadline(self, ev, out):
        self._armed_ns = None   # fired: re-armed below for whatever is due next
        if self.link.ready and self.wall_stale.check(ev.wall_ns):
            # no sample for stale_wall_s of wall time: stale, whatever sim time says
            self._send([self.loop.on_data_stale(
                f'no temperature sample for {self.wall_stale.limit_ns * 1e-9:g} s of wall time',
                now_ns=ev.sim_now_ns)], out)
        self._send(self.loop.poll(ev.wall_ns), out)

    def _on_sim_tick(self, ev, out):
        if not self.link.ready:
            return   # waiting for the link: samples are not acted on, nothing goes stale
        if not self._stale_polling:
            # first expiry after the last valid sample: poll every h/2 from now on
            out.append(RestartStaleTimer(self.h_ns // 2))
            self._stale_polling = True
        self._send([self.loop.on_tick(ev.now_ns)], out)

    def _arm(self, out):
        """The wall timer for the nearest deadline: the applied-power timeout of a buffered
        sample, the wall-clock stale check (only while the link is ready)."""
        due = earliest_ns(self.loop.next_deadline_ns(),
                          self.wall_stale.due_ns() if self.link.ready else None)
        if due != self._armed_ns:
            self._armed_ns = due
            out.append(ArmWallTimer(due))

    # --- trip reset and parameters ----------------------------------------------------------
    def _on_reset_trip(self, ev, out):
        ok, message = self.loop.reset_trip(ev.reason)
        out.append(TripResetAnswer(bool(ok), message))
        out.append(Log('info', 'trip_reset', f'reset_trip ({ev.reason!r}): {message}'))
        self._log_events(out)

    def _on_parameters(self, ev, out):
        """Tunables retune the controller first (a ValueError rejects the whole change),
        then the loop's settings follow."""
        ch = ev.changes
        tune = {k: v for k, v in ch.items() if k in self.config.tunable}
        if tune:
            if 'ramp_limit_w_per_s' in tune:
                tune['ramp_limit_w_per_s'] = tune['ramp_limit_w_per_s'] or None
            self.controller.retune(**{k: (float(v) if v is not None else None)
                                      for k, v in tune.items()})
        if 'operating_mode' in ch and self.modes is not None:
            self.modes.set_mode(ch['operating_mode'])   # ValueError: rejected
        if 'setpoint_c' in ch:
            self.setpoint_param_c = float(ch['setpoint_c'])
            self.loop.setpoint_c = self.setpoint_param_c
        if 'applied_power_timeout_s' in ch:
            self.loop.applied_power_timeout_s = float(ch['applied_power_timeout_s'])
            self.gate.set_timeout_s(float(ch['applied_power_timeout_s']))
        if 'stale_wall_s' in ch:
            self.wall_stale.stale_wall_s = float(ch['stale_wall_s'])
        if 'applied_power_timeout_s' in ch or 'stale_wall_s' in ch:
            self._arm(out)   # the deadlines moved

    def _on_flow(self, ev, out):
        if self.modes is not None:
            self.modes.on_flow(ev.velocity_m_s)

    def _on_limiter(self, ev, out):
        """Seen, never acted on: a trip or a reset of the limiter is logged at its edge."""
        was = self.limiter
        self.limiter = ev
        t = ev.stamp_ns * 1e-9
        if ev.mode == 'tripped' and (was is None or was.mode != 'tripped'
                                     or was.cause != ev.cause):
            test = ' (ground-fault test)' if ev.test else ''
            out.append(Log('error' if not ev.test else 'warn', 'limiter',
                           f'the independent limiter tripped: {ev.cause or "unknown"}{test} at '
                           f't = {t:g} s; the converter applies 0 W until it is reset with '
                           'its own credential'))
        elif was is not None and was.mode == 'tripped' and ev.mode != 'tripped':
            out.append(Log('info', 'limiter', f'the independent limiter was reset (t = {t:g} s)'))

    # --- answers ------------------------------------------------------------------------------
    def _send(self, answers, out):
        """The loop's answers as publish actions, then its events as log lines."""
        for a in answers:
            if a is None:
                continue
            if a.repeated:
                if self._last_power is not None:
                    out.append(self._last_power)   # repeated sample: the same answer
                continue
            v = a.verdict
            if v.use_measurement:
                out.append(RestartStaleTimer(self.stale_period_ns if self._stale_polling
                                             else None))
                self._stale_polling = False
            self._publish(a, out)   # the answer first: each log line after it costs 1-2 ms
            edges = {e.message for e in v.events}
            rest = '; '.join(m for m in v.message.split('; ') if m and m not in edges)
            if rest and not a.notice:
                out.append(Log('warn', 'rejected', rest, throttle_s=5.0, stamp_ns=a.stamp_ns))
        self._log_events(out)
        self._arm(out)

    def _log_events(self, out):
        for ev in self.loop.take_events():
            level = ev.level if ev.level in ('error', 'warn') else 'info'
            out.append(Log(level, ev.kind, ev.message, stamp_ns=ev.stamp_ns, value=ev.value))

    def _publish(self, a, out):
        frame = '' if a.notice else self.frame_id
        o = a.output
        power = PublishPower(a.stamp_ns, float(a.power_w),
                             float(o.unlimited_power_w) if o is not None else float(a.power_w),
                             bool(o.limited) if o is not None else True, a.mode, frame, a.notice,
                             o)
        if not a.notice:
            self._last_power = power
        out.append(power)
        if a.bridge_step and not (a.bridge_step == S.HELD and self._bridge_step == S.BEGAN):
            self._bridge_step = a.bridge_step   # (a bridge begun in this event stays begun)
        if not self.config.publish_state:
            return
        facts = S.Facts(link_ready=True, held=False, supervisor_mode=a.mode,
                        bridging=a.bridging, bridge_step=a.bridge_step)
        mode, _ = S.next_state(self.state, S.SAMPLE, facts)
        al = a.verdict.alarms
        extra = {} if o is None else dict(
            predicted_c=float(o.predicted_c),
            observer_states=tuple(float(z) for z in o.observer_states),
            total_disturbance=float(o.total_disturbance),
            proportional_term_w=float(o.proportional_term_w),
            integral_term_w=float(o.integral_term_w),
            derivative_term_w=float(o.derivative_term_w),
            disturbance_term_w=float(o.disturbance_term_w))
        snap = StateSnapshot(
            stamp_ns=a.stamp_ns, frame_id=frame, controller_type=self.config.controller_type,
            mode=mode, mode_reason=a.mode_reason, setpoint_c=float(a.setpoint_c),
            measurement_c=float(a.verdict.measurement_c), power_w=float(a.power_w),
            applied_power_w=float(a.applied_power_w), alarm_low_temperature=bool(al.low),
            alarm_high_temperature=bool(al.high), alarm_sensor_failure=bool(al.sensor_failure),
            trip_over_temperature=bool(al.trip), trip_temperature_c=float(a.trip_value_c),
            trip_cause=a.trip_cause, low_alarm_limit_c=float(a.low_alarm_limit_c),
            high_alarm_limit_c=float(a.high_alarm_limit_c), **self._link_fields(),
            **self._mode_fields(), **self._limiter_fields(), **extra)
        self._publish_state(snap, out, o)

    def _snapshot(self, stamp, mode, why, measurement_c):
        sup = self.supervisor
        al = sup.alarms
        low, high = sup.alarm_limits_c
        return StateSnapshot(
            stamp_ns=stamp, frame_id=self.frame_id, controller_type=self.config.controller_type,
            mode=mode, mode_reason=why, setpoint_c=float(self.loop.setpoint_c),
            measurement_c=measurement_c, applied_power_w=float(self.loop.applied_power_w),
            alarm_low_temperature=bool(al.low), alarm_high_temperature=bool(al.high),
            alarm_sensor_failure=bool(al.sensor_failure), trip_over_temperature=bool(al.trip),
            trip_temperature_c=float(sup.trip_value_c), trip_cause=sup.trip_cause,
            low_alarm_limit_c=float(low), high_alarm_limit_c=float(high), **self._link_fields(),
            **self._mode_fields(), **self._limiter_fields())

    def _link_fields(self):
        return dict(link_ready=bool(self.link.ready),
                    converter_feedback=bool(self.link.using_converter),
                    converter_power_w=float(self.link.converter_power_w))

    def _limiter_fields(self):
        lim = self.limiter
        if lim is None:
            return dict(limiter_mode='', limiter_tripped=False, limiter_cause='',
                        limiter_alarms=())
        return dict(limiter_mode=str(lim.mode), limiter_tripped=lim.mode == 'tripped',
                    limiter_cause=str(lim.cause), limiter_alarms=tuple(lim.alarms))

    def _mode_fields(self):
        if self.modes is None:
            return {}
        return vars(self.modes.fill_state(SimpleNamespace()))

    def _publish_state(self, snap, out, output=None):
        self.last_snapshot = snap
        out.append(PublishState(snap, output))


__all__ = ['ControllerCore', 'CoreConfig', 'ControlLaw', 'SupervisorLike', 'Sample',
           'ConverterReport', 'CommanderEcho', 'LinkCounts', 'WallDeadline', 'SimTick',
           'ResetTrip', 'ParameterChange', 'FlowMeasured', 'LimiterObserved', 'PublishPower', 'PublishState', 'StateSnapshot',
           'Log', 'ArmWallTimer', 'RestartStaleTimer', 'StateChanged', 'TripResetAnswer']
