"""ROS diagnostics of a heating circuit, as plain data (no rclpy, no message types).

Every skintrace loop node reports one status per circuit on ``/diagnostics``
(``diagnostic_msgs/DiagnosticArray``, the topic rqt_robot_monitor,
diagnostic_aggregator and Foxglove read). This module decides what that status
says from the node's own state; :mod:`skintrace_infra.diagnostics_ros` turns a
:class:`Status` into the message and publishes it.

Levels (the values of ``diagnostic_msgs/DiagnosticStatus``):

``OK`` (0)
    the node does its job: the controller runs, no alarm; the commander and the
    converter follow fresh commands.
``WARN`` (1)
    a self-clearing temperature alarm (low / high), the controller waiting for
    its link to the converter (``wait_link``), a command limited by the
    frequency limit.
``ERROR`` (2)
    a latched over-temperature trip (with its measured value and cause), a
    sensor failure (safe mode), a watchdog that took the heater to 0 Hz.
``STALE`` (3)
    no data yet, or the data stopped: the controller's sensor went silent
    (stale data), the plant waiting for the first command.

The most severe condition gives the level; the message names it, and the
key-values carry the numbers with their units in the keys (``temperature_c``,
``setpoint_c``, ``power_w`` ...), ``mode``, ``alarm`` (the active alarms, or
``none``) and ``trip_cause``.

Status names follow diagnostic_updater's ``"<node>: <task>"``:
``"<node name>: circuit <circuit>"``; ``hardware_id`` is the circuit.
"""

from dataclasses import dataclass, field
import math
import re

#: A number inside a status message (what :attr:`Status.key` leaves out).
_NUMBER = re.compile(r'[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|\b(?:nan|inf)\b')

OK = 0
WARN = 1
ERROR = 2
STALE = 3
LEVEL_NAMES = {OK: 'OK', WARN: 'WARN', ERROR: 'ERROR', STALE: 'STALE'}


@dataclass(frozen=True)
class Status:
    """One diagnostic status.

    Parameters
    ----------
    level : int
        :data:`OK`, :data:`WARN`, :data:`ERROR` or :data:`STALE`.
    name : str
        ``"<node>: circuit <circuit>"``.
    message : str
        One line: the most severe condition.
    hardware_id : str
        The circuit.
    values : tuple of (str, str)
        Key-values (keys carry units, values are text).
    """

    level: int
    name: str
    message: str
    hardware_id: str
    values: tuple = field(default_factory=tuple)

    def value(self, key):
        """The value of ``key`` (KeyError when absent)."""
        for k, v in self.values:
            if k == key:
                return v
        raise KeyError(key)

    @property
    def key(self):
        """(level, message without its numbers): what makes a change worth publishing
        at once. A new mode, alarm, cause or link state is; a new temperature or
        frequency in the same condition is not (the numbers are sent by the periodic
        republish: published every sample, they were three messages per lockstep step)."""
        return (self.level, _NUMBER.sub('#', self.message))


def circuit_of(namespace):
    """The circuit a node serves, from its namespace ('/' -> 'main')."""
    ns = (namespace or '').strip('/')
    return ns or 'main'


def status_name(node_name, circuit):
    return f'{node_name}: circuit {circuit}'


def _num(x, fmt='{:.6g}'):
    """A number as text; NaN/None/non-numbers as 'nan'."""
    try:
        v = float(x)
    except (TypeError, ValueError, OverflowError):
        return 'nan'
    if math.isnan(v):
        return 'nan'
    return fmt.format(v)


def _bool(b):
    return 'true' if b else 'false'


def controller_status(node_name, circuit, *, mode, measurement_c, setpoint_c, alarm_low=False,
                      alarm_high=False, sensor_failure=False, trip=False, trip_cause='',
                      trip_temperature_c=math.nan, power_w=math.nan, applied_power_w=math.nan,
                      converter_power_w=math.nan, converter_feedback=False, link_ready=True,
                      stale_data=False, stamp_s=math.nan):
    """Status of the heating controller.

    Parameters
    ----------
    node_name, circuit : str
    mode : str
        The controller's state ('wait_link', 'wait_history', 'init', 'run', 'bridging',
        'safe_hold', 'safe_zero', 'tripped': ControllerState's MODE_* constants).
    measurement_c, setpoint_c : float
        Last measurement (NaN when rejected) and setpoint [degC].
    alarm_low, alarm_high, sensor_failure, trip : bool
        Alarm flags of the supervision (``trip`` latched).
    trip_cause : str
        Why the trip latched ('' when none).
    trip_temperature_c : float
        The measurement that latched it [degC] (NaN when none).
    power_w, applied_power_w, converter_power_w : float
        Power requested, power taken as applied, and the newest power the
        converter reported [W].
    converter_feedback : bool
        Whether ``applied_power_w`` came from the converter.
    link_ready : bool
        Whether the path to the converter is matched both ways.
    stale_data : bool
        The sensor failure is stale data (no sample came): level STALE.
    stamp_s : float
        Sim time of the last sample [s].

    Returns
    -------
    Status
    """
    alarms = [n for n, on in (('trip', trip), ('sensor_failure', sensor_failure),
                              ('high_temperature', alarm_high), ('low_temperature', alarm_low))
              if on]
    t = _num(measurement_c)
    if trip:
        level = ERROR
        cause = trip_cause or 'over-temperature'
        message = f'TRIP latched: {cause} (measured {_num(trip_temperature_c)} degC); 0 W until reset'
    elif sensor_failure:
        level = STALE if stale_data else ERROR
        message = f'sensor failure ({"stale data" if stale_data else "bad sample"}): {mode}'
    elif mode == 'wait_link':
        level = WARN
        message = 'waiting for the link to the converter (matched both ways) before acting'
    elif mode == 'wait_history':
        level = WARN
        message = "first start waiting for the converter's history of applied power"
    elif mode == 'bridging':
        level = WARN
        message = (f'bridging a heater gap inside the dead time: {t} degC, setpoint '
                   f'{_num(setpoint_c)} degC')
    elif mode == 'init':
        level = STALE
        message = 'no temperature sample yet'
    elif alarm_high:
        level = WARN
        message = f'high temperature alarm: {t} degC (setpoint {_num(setpoint_c)} degC)'
    elif alarm_low:
        level = WARN
        message = f'low temperature alarm: {t} degC (setpoint {_num(setpoint_c)} degC)'
    else:
        level = OK
        message = f'{mode}: {t} degC, setpoint {_num(setpoint_c)} degC'
    values = (
        ('temperature_c', t),
        ('setpoint_c', _num(setpoint_c)),
        ('mode', str(mode)),
        ('alarm', ','.join(alarms) if alarms else 'none'),
        ('trip_cause', trip_cause if trip else ''),
        ('trip_temperature_c', _num(trip_temperature_c) if trip else 'nan'),
        ('power_w', _num(power_w)),
        ('applied_power_w', _num(applied_power_w)),
        ('converter_power_w', _num(converter_power_w)),
        ('converter_feedback', _bool(converter_feedback)),
        ('link_ready', _bool(link_ready)),
        ('stamp_s', _num(stamp_s, '{:.3f}')),
    )
    return Status(level, status_name(node_name, circuit), message, circuit, values)


def commander_status(node_name, circuit, *, started, watchdog, frequency_hz, requested_power_w,
                     expected_power_w, limited=False, mode='', stamp_s=math.nan):
    """Status of the frequency commander.

    Parameters
    ----------
    started : bool
        A power request has been received.
    watchdog : bool
        The watchdog has set 0 Hz (requests stopped).
    frequency_hz, requested_power_w, expected_power_w : float
        Last command [Hz], the request it answered and the power it delivers [W].
    limited : bool
        The command was limited (f_max, slew, NaN or negative request).
    mode : str
        The controller mode of the last request ('run', 'tripped', ...).
    stamp_s : float
        Stamp of the last command [s].
    """
    if watchdog:
        level = ERROR
        message = 'watchdog: no power request, frequency 0 Hz'
    elif not started:
        level = STALE
        message = 'no power request yet'
    elif mode == 'tripped':
        level = ERROR
        message = 'controller tripped: 0 Hz'
    elif limited:
        level = WARN
        message = f'command limited: {_num(frequency_hz)} Hz for {_num(requested_power_w)} W'
    else:
        level = OK
        message = f'{_num(frequency_hz)} Hz'
    values = (
        ('frequency_hz', _num(frequency_hz)),
        ('requested_power_w', _num(requested_power_w)),
        ('expected_power_w', _num(expected_power_w)),
        ('limited', _bool(limited)),
        ('watchdog', _bool(watchdog)),
        ('mode', str(mode) or 'none'),
        ('alarm', 'watchdog' if watchdog else 'none'),
        ('stamp_s', _num(stamp_s, '{:.3f}')),
    )
    return Status(level, status_name(node_name, circuit), message, circuit, values)


def converter_status(node_name, circuit, *, started, watchdog, waiting_command, frequency_hz,
                     power_w, temperature_c, limited=False, command_timeouts=0,
                     stamp_s=math.nan):
    """Status of the converter (the plant node plays it).

    Parameters
    ----------
    started : bool
        Sample 0 has been published (not paused, subscribers matched).
    watchdog : bool
        Its own command watchdog holds 0 Hz (real-time mode).
    waiting_command : bool
        Lockstep: it waits longer than its command timeout for a command.
    frequency_hz, power_w : float
        Applied over the last interval [Hz], [W].
    temperature_c : float
        Pipe temperature (true) [degC].
    limited : bool
        Its frequency limit clipped the last command.
    command_timeouts : int
        Lockstep command timeouts so far.
    stamp_s : float
        Sim time [s].
    """
    if watchdog:
        level = ERROR
        message = 'converter watchdog: no frequency command, 0 Hz'
    elif not started:
        level = STALE
        message = 'not started (paused or waiting for subscribers)'
    elif waiting_command:
        level = WARN
        message = 'waiting for the frequency command (sim time stopped)'
    elif limited:
        level = WARN
        message = f'command clipped to {_num(frequency_hz)} Hz'
    else:
        level = OK
        message = f'{_num(frequency_hz)} Hz, {_num(power_w)} W applied'
    values = (
        ('temperature_c', _num(temperature_c)),
        ('frequency_hz', _num(frequency_hz)),
        ('power_w', _num(power_w)),
        ('limited', _bool(limited)),
        ('watchdog', _bool(watchdog)),
        ('command_timeouts', str(int(command_timeouts))),
        ('alarm', 'watchdog' if watchdog else ('command_timeout' if waiting_command else 'none')),
        ('stamp_s', _num(stamp_s, '{:.3f}')),
    )
    return Status(level, status_name(node_name, circuit), message, circuit, values)


__all__ = ['OK', 'WARN', 'ERROR', 'STALE', 'LEVEL_NAMES', 'Status', 'circuit_of', 'status_name',
           'controller_status', 'commander_status', 'converter_status']
