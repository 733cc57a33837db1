"""The controller's states, its events and its one transition table (pure data).

Every state the controller can be in is named here, and ``ControllerState.mode``
publishes it (the message's constants have the same values). The table
:data:`TRANSITIONS` says, for each event, which state follows from which: its rows are
walked in order and the first whose state matches (``'*'``: any) and whose named
guard holds gives the next state. The guards are pure functions of :class:`Facts`, the
core's view of itself after it handled the event
(:class:`~skintrace_control.controller_core.ControllerCore`); what each row makes
the core do is its ``effect`` (documentation: the core and the loop do it).
``docs/safety.md`` renders this table (:func:`render_table`; a test checks that the
two agree).
"""

from dataclasses import dataclass

from .heater_gap import BEGAN, CAP_REACHED, HELD, SETTLED

# --- states -----------------------------------------------------------------------------
WAIT_LINK = 'wait_link'        # no path to the converter matched both ways: nothing acted on
WAIT_HISTORY = 'wait_history'  # first start held: the converter's history lags the sample
INIT = 'init'                  # link ready, nothing seen yet: 0 W
RUN = 'run'                    # normal control
BRIDGING = 'bridging'          # a heater gap inside the dead time: the power before it held
SAFE_HOLD = 'safe_hold'        # sensor failed, stale or stuck: the last good power
SAFE_ZERO = 'safe_zero'        # sensor failed, stale or stuck: 0 W
TRIPPED = 'tripped'            # latched over-temperature: 0 W until reset

#: Every state, in the order the docs list them.
STATES = (WAIT_LINK, WAIT_HISTORY, INIT, RUN, BRIDGING, SAFE_HOLD, SAFE_ZERO, TRIPPED)

#: What each state means (one line each; docs/safety.md).
STATE_MEANING = {
    WAIT_LINK: 'no path to the converter matched both ways yet: no sample is acted on',
    WAIT_HISTORY: "first start held: the converter's reports lag the sample",
    INIT: 'link ready, no sample acted on yet: 0 W',
    RUN: "normal control: the controller's request is sent",
    BRIDGING: 'a heater gap inside the dead time: the power before the gap is held',
    SAFE_HOLD: 'sensor failed (bad, stale or stuck): the last good power',
    SAFE_ZERO: 'sensor failed (bad, stale or stuck): 0 W',
    TRIPPED: 'over-temperature trip latched: 0 W until reset',
}

# --- events (kinds; the dataclasses are in controller_core) --------------------------------
SAMPLE = 'sample'
REPORT = 'converter_report'
ECHO = 'commander_echo'
LINK = 'link_counts'
WALL_DEADLINE = 'wall_deadline'
SIM_TICK = 'sim_tick'
RESET_TRIP = 'reset_trip'
PARAMETERS = 'parameters'
FLOW = 'flow'
LIMITER = 'limiter'   # the independent limiter's state, seen (never changed) by the controller
EVENTS = (SAMPLE, REPORT, ECHO, LINK, WALL_DEADLINE, SIM_TICK, RESET_TRIP, PARAMETERS, FLOW,
          LIMITER)


@dataclass(frozen=True)
class Facts:
    """What the guards look at: the core after an event (or at one answer).

    ``link_ready``: the path to the converter is matched both ways; ``held``: a first
    sample waits for the converter's history; ``supervisor_mode``: the supervisor's
    mode ('init', 'run', 'safe_hold', 'safe_zero', 'tripped'); ``bridging``: a heater
    gap is being bridged; ``bridge_step``: what the bridge
    (:class:`~skintrace_control.heater_gap.GapBridge`) did at the samples this event
    answered ('', 'began', 'held', 'settled', 'cap_reached': ``heater_gap.STEPS``).
    """

    link_ready: bool
    held: bool
    supervisor_mode: str
    bridging: bool
    bridge_step: str = ''


# --- guards: named pure functions of Facts -------------------------------------------------
def link_down(f):
    """The path to the converter is not matched both ways."""
    return not f.link_ready


def history_behind(f):
    """The first sample is held: the converter's reports end before its interval."""
    return f.held


def over_trip(f):
    """The over-temperature trip is latched."""
    return f.supervisor_mode == TRIPPED


def failed_hold(f):
    """The sensor has failed and the safe mode holds the last good power."""
    return f.supervisor_mode == SAFE_HOLD


def failed_zero(f):
    """The sensor has failed and the safe mode sends 0 W."""
    return f.supervisor_mode == SAFE_ZERO


def gap_in_dead_time(f):
    """A bridge began: a heater gap inside the dead time after steady heating, the pipe
    settled or in an earlier gap's dip (``heater_gap.heater_gap``, ``settled``,
    ``dip_of_a_gap``)."""
    return f.supervisor_mode == RUN and f.bridge_step == BEGAN


def bridge_holds(f):
    """The bridge goes on: the gap has not shown yet (``heater_gap.gap_shown``), or it has
    and the pipe is not settled before the cap."""
    return f.supervisor_mode == RUN and f.bridge_step == HELD


def settled(f):
    """The bridge ended: the gap has shown and the pipe is within 2 % of the setpoint
    (``heater_gap.gap_shown``, ``heater_gap.settled``)."""
    return f.supervisor_mode == RUN and f.bridge_step == SETTLED


def cap_reached(f):
    """The bridge ended d + 1 samples after the gap has shown, the pipe not settled
    (``heater_gap.cap_reached``)."""
    return f.supervisor_mode == RUN and f.bridge_step == CAP_REACHED


def gap_bridged(f):
    """A bridge runs and this event answered no sample."""
    return f.supervisor_mode == RUN and f.bridging


def controlling(f):
    """A valid sample runs the controller."""
    return f.supervisor_mode == RUN and not f.bridging


def nothing_seen(f):
    """No sample has been acted on yet."""
    return f.supervisor_mode == INIT


GUARDS = {g.__name__: g for g in (link_down, history_behind, over_trip, failed_hold,
                                  failed_zero, gap_in_dead_time, bridge_holds, settled,
                                  cap_reached, gap_bridged, controlling, nothing_seen)}


@dataclass(frozen=True)
class Transition:
    """One row: in ``state`` (``'*'``: any), on ``event``, when ``guard`` holds, go to
    ``next_state``; ``effect`` says what the core does there."""

    state: str
    event: str
    guard: str
    next_state: str
    effect: str


# the precedence every sample, report, echo and timer follows once the link is up: trip,
# then a failed sensor, then the heater-gap bridge, then control: (state, guard, next
# state, effect)
_FAILED = (
    ('*', 'over_trip', TRIPPED, '0 W, latched until reset_trip'),
    ('*', 'failed_hold', SAFE_HOLD, 'the last good power; the controller restarts bumplessly '
                                    'on recovery'),
    ('*', 'failed_zero', SAFE_ZERO, '0 W; the controller restarts bumplessly on recovery'),
)
# what the bridge did at a sample answered (events that answer samples)
_BRIDGE = (
    ('*', 'gap_in_dead_time', BRIDGING, 'a bridge begins: the power before the gap is held'),
    (BRIDGING, 'bridge_holds', BRIDGING, 'the power before the gap is held'),
    (BRIDGING, 'settled', RUN, 'the bridge ends: a bumpless restart from the power before '
                               'the gap'),
    (BRIDGING, 'cap_reached', RUN, 'the bridge ends at its cap: a bumpless restart from the '
                                   'power before the gap'),
)
_RUN = (
    ('*', 'gap_bridged', BRIDGING, 'the power before the gap is still held'),
    ('*', 'controlling', RUN, "the controller's request is sent"),
)
_INIT = (('*', 'nothing_seen', INIT, '0 W'),)


def _each(event, rows, prefix=''):
    return [Transition(st, event, g, nxt, prefix + e) for st, g, nxt, e in rows]


def _rows():
    rows = [
        Transition('*', SAMPLE, 'link_down', WAIT_LINK,
                   'not acted on; the wait_link state is published once per sample; before the '
                   'first start the newest such sample is acted on when the link is ready'),
        Transition('*', SAMPLE, 'history_behind', WAIT_HISTORY,
                   'held until the report completing the history, at most '
                   'applied_power_timeout_s'),
    ]
    rows += _each(SAMPLE, _FAILED + _BRIDGE + _RUN)
    rows += [
        Transition('*', REPORT, 'link_down', WAIT_LINK, 'kept in the applied history'),
        Transition(WAIT_HISTORY, REPORT, 'history_behind', WAIT_HISTORY,
                   'kept; the held sample still waits'),
    ]
    rows += _each(REPORT, _FAILED + _BRIDGE + _RUN + _INIT,
                  'a held first sample or a buffered sample is released: ')
    rows += _each(ECHO, _FAILED + _BRIDGE + _RUN, 'buffered samples released: ')
    rows += [
        Transition('*', LINK, 'link_down', WAIT_LINK,
                   'lost: the next sample after it is back restarts the controller'),
        Transition('*', LINK, 'history_behind', WAIT_HISTORY, 'the held sample still waits'),
    ]
    rows += _each(LINK, _FAILED + _BRIDGE + _RUN + _INIT, 'ready: ')
    for ev, what, rows_ev in (
            (WALL_DEADLINE, 'applied-power timeout or wall-clock stale data',
             _FAILED + _BRIDGE + _RUN),
            (SIM_TICK, 'sim-time stale data', _FAILED + _RUN)):
        rows.append(Transition('*', ev, 'link_down', WAIT_LINK, 'nothing goes stale while the '
                               'link waits'))
        rows.append(Transition('*', ev, 'history_behind', WAIT_HISTORY,
                               'a held first sample waits (released without the history '
                               'at its timeout)'))
        rows += _each(ev, rows_ev, what + ': ')
    rows += [
        Transition(TRIPPED, RESET_TRIP, 'over_trip', TRIPPED,
                   'refused: sensor failed or not below trip_c - hysteresis_c'),
        Transition(TRIPPED, RESET_TRIP, 'controlling', RUN,
                   'cleared; the controller restarts bumplessly at the next sample'),
    ]
    return tuple(rows)


#: The transition table (walked in order; the first matching row wins; no match: the
#: state stays, e.g. on a parameter change, a flow measurement, the limiter's state or a
#: refused reset outside a trip).
TRANSITIONS = _rows()


_BY_EVENT = {e: tuple((r, GUARDS[r.guard]) for r in TRANSITIONS if r.event == e) for e in EVENTS}


def next_state(state, event, facts):
    """(next state, the row that gave it or None when the state stays)."""
    for row, guard in _BY_EVENT[event]:
        if (row.state == '*' or row.state == state) and guard(facts):
            return row.next_state, row
    return state, None


def render_table():
    """The states and the transition table as markdown (docs/safety.md)."""
    out = ['| state | meaning |', '| --- | --- |']
    out += [f'| `{s}` | {STATE_MEANING[s]} |' for s in STATES]
    out += ['', '| # | in state | on event | guard | next state | effect |',
            '| --- | --- | --- | --- | --- | --- |']
    for i, r in enumerate(TRANSITIONS, 1):
        state = 'any' if r.state == '*' else f'`{r.state}`'
        out.append(f'| T{i} | {state} | `{r.event}` | `{r.guard}` | `{r.next_state}` | '
                   f'{r.effect} |')
    out += ['', 'Guards:', '']
    out += [f'- `{name}`: {g.__doc__}' for name, g in GUARDS.items()]
    return '\n'.join(out) + '\n'


__all__ = ['STATES', 'STATE_MEANING', 'EVENTS', 'Facts', 'GUARDS', 'Transition',
           'TRANSITIONS', 'next_state', 'render_table'] + [s.upper() for s in STATES]
