"""The OPC UA gateway's address space, status codes and alarms, as data (pure).

No asyncua and no rclpy here: the layout (:data:`CIRCUIT_VARIABLES`), the
browse name of a circuit (:func:`circuit_browse_name`), the engineering units
(UNECE codes, the way OPC UA Part 8 encodes them: :func:`unece_unit_id`), the
mapping of a refused parameter's reason to the closest OPC UA Bad status
(:func:`status_for_rejection`) and the alarm transitions of a controller state
(:class:`AlarmTracker`) are tested in milliseconds; ``opcua_server`` turns them
into nodes and events.
"""

from dataclasses import dataclass
import math

NAMESPACE_URI = 'urn:skintrace'
ENDPOINT_PATH = '/skintrace'
#: UNECE Recommendation 20 units as OPC UA's EUInformation (Part 8, 5.6.3).
UNECE_NAMESPACE = 'http://www.opcfoundation.org/UA/units/un/cefact'


def unece_unit_id(code):
    """UnitId of a UNECE common code ('CEL' -> 4408652): its characters as bytes."""
    out = 0
    for ch in code.upper():
        out = (out << 8) | ord(ch)
    return out


#: unit of the project -> (UNECE code, display name, description)
UNITS = {
    'degC': ('CEL', '°C', 'degree Celsius'),
    'W': ('WTT', 'W', 'watt'),
    'Hz': ('HTZ', 'Hz', 'hertz'),
    's': ('SEC', 's', 'second'),
}


@dataclass(frozen=True)
class VariableSpec:
    """One variable of a circuit object.

    Parameters
    ----------
    name : str
        Browse name.
    kind : {'double', 'string', 'bool', 'string[]'}
    description : str
    unit : str
        Key of :data:`UNITS` (AnalogItemType with EngineeringUnits) or ''.
    eu_range : str
        Gateway setting that gives the EURange (low, high) of an analog item.
    writable : bool
        Writable by an operator (through the controller's parameter service).
    """

    name: str
    kind: str
    description: str
    unit: str = ''
    eu_range: str = ''
    writable: bool = False

    @property
    def analog(self):
        return bool(self.unit) and self.name != 'SimTime'


CIRCUIT_VARIABLES = (
    VariableSpec('Temperature', 'double', 'Pipe temperature the controller used (NaN if '
                 'the sample was rejected)', 'degC', 'temperature_range_c'),
    VariableSpec('Setpoint', 'double', "Controller setpoint (writable by an operator; the "
                 "controller's parameter setpoint_c)", 'degC', 'temperature_range_c',
                 writable=True),
    VariableSpec('HeatingPower', 'double', 'Heating power requested after limits', 'W',
                 'power_range_w'),
    VariableSpec('Frequency', 'double', 'Supply frequency commanded to the converter', 'Hz',
                 'frequency_range_hz'),
    VariableSpec('Mode', 'string', 'Controller mode: run, safe_hold, safe_zero, tripped, '
                 'init, wait_link'),
    VariableSpec('OperatingMode', 'string', "Operating mode: maintain, shutdown_hold, preheat "
                 "(writable by an operator; the controller's parameter operating_mode)",
                 writable=True),
    VariableSpec('Tripped', 'bool', 'Over-temperature trip latched (ResetTrip clears it)'),
    VariableSpec('Alarms', 'string[]', 'Active alarms: low_temperature, high_temperature, '
                 'sensor_failure, over_temperature_trip'),
    VariableSpec('LastError', 'string', 'Reason of the last refused write or call on this '
                 'circuit ("" until one is refused)'),
    VariableSpec('SimTime', 'double', 'Simulation time of the newest sample', 's'),
)
VARIABLE_NAMES = tuple(v.name for v in CIRCUIT_VARIABLES)
RESET_TRIP = 'ResetTrip'
#: The controller's parameter behind each writable variable.
WRITE_PARAMETERS = {'Setpoint': 'setpoint_c', 'OperatingMode': 'operating_mode'}
_WRITE_KINDS = {v.name: v.kind for v in CIRCUIT_VARIABLES if v.writable}


def circuit_browse_name(namespace):
    """Browse name of a circuit's object: the namespace without its slash ('/' -> 'circuit')."""
    ns = (namespace or '').strip('/')
    return ns.replace('/', '_') if ns else 'circuit'


def endpoint_url(host, port):
    return f'opc.tcp://{host}:{int(port)}{ENDPOINT_PATH}'


def values_of_state(state):
    """{variable: value} from a controller state (any object with the ControllerState fields)."""
    return {
        'Temperature': float(state.measurement_c),
        'Setpoint': float(state.setpoint_c),
        'HeatingPower': float(state.power_w),
        'Mode': str(state.mode),
        'OperatingMode': str(getattr(state, 'operating_mode', '')),
        'Tripped': bool(state.trip_over_temperature),
        'Alarms': active_alarms(state),
    }


# --- status codes --------------------------------------------------------------
#: (words in the node's reason, OPC UA status name), first match wins.
_REJECTIONS = (
    (('read-only', 'read only', 'not writable'), 'BadNotWritable'),
    (('type', 'must be a number', 'must be true or false', 'must be a string'),
     'BadTypeMismatch'),
    (('range', 'must lie in', 'finite', 'must be one of'), 'BadOutOfRange'),
    (('no answer', 'timed out', 'timeout'), 'BadTimeout'),
    (('not available', 'not ready', 'no such node', 'stopping'), 'BadNoCommunication'),
    (('access denied', 'not allowed', 'role'), 'BadUserAccessDenied'),
)


def status_for_rejection(reason):
    """Closest OPC UA Bad status name for a refused write or call, from the node's reason.

    A status code carries no text: the reason itself goes to the log and to the
    circuit's ``LastError``. Anything not recognised is ``BadInvalidArgument``.
    """
    text = (reason or '').lower()
    for words, status in _REJECTIONS:
        if any(w in text for w in words):
            return status
    return 'BadInvalidArgument'


def check_write_value(name, value):
    """None when ``value`` may be sent for variable ``name``, else the reason."""
    if name not in WRITE_PARAMETERS:
        return f'{name} is not writable'
    if _WRITE_KINDS[name] == 'string':
        return None if isinstance(value, str) else f'{name} must be a string, got {value!r}'
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return f'{name} must be a number, got {value!r}'
    if not math.isfinite(float(value)):
        return f'{name} must be finite, got {value!r}'
    return None


def parameter_value(name, value):
    """The value sent to the controller's parameter for variable ``name`` (float or str)."""
    return str(value) if _WRITE_KINDS[name] == 'string' else float(value)


# --- alarms ----------------------------------------------------------------------
@dataclass(frozen=True)
class AlarmSpec:
    """One alarm of a circuit: its ControllerState flag, OPC UA type and severity (1-1000)."""

    name: str
    flag: str
    event_type: str        # 'ExclusiveLevelAlarmType', 'OffNormalAlarmType', 'TripAlarmType'
    severity: int
    text: str
    limit_state: str = ''  # 'High' / 'Low' for the level alarms


ALARMS = (
    AlarmSpec('low_temperature', 'alarm_low_temperature', 'ExclusiveLevelAlarmType', 500,
              'temperature below the low alarm limit', 'Low'),
    AlarmSpec('high_temperature', 'alarm_high_temperature', 'ExclusiveLevelAlarmType', 700,
              'temperature above the high alarm limit', 'High'),
    AlarmSpec('sensor_failure', 'alarm_sensor_failure', 'OffNormalAlarmType', 800,
              'sensor failure: invalid, out-of-range, stale or out-of-order samples'),
    AlarmSpec('over_temperature_trip', 'trip_over_temperature', 'TripAlarmType', 1000,
              'over-temperature trip latched: frequency held at 0 until ResetTrip'),
)


def active_alarms(state):
    """Names of the alarms active in ``state``, in :data:`ALARMS` order."""
    return [a.name for a in ALARMS if bool(getattr(state, a.flag, False))]


@dataclass(frozen=True)
class AlarmTransition:
    """An alarm that became active or inactive at one sample."""

    alarm: AlarmSpec
    active: bool
    message: str


class AlarmTracker:
    """Alarm states of one circuit; :meth:`update` returns the transitions of a sample."""

    def __init__(self):
        self.active = {a.name: False for a in ALARMS}

    def update(self, state):
        out = []
        for a in ALARMS:
            now = bool(getattr(state, a.flag, False))
            if now != self.active[a.name]:
                self.active[a.name] = now
                if now:
                    detail = ''
                    if a.name == 'over_temperature_trip':
                        detail = getattr(state, 'trip_cause', '') or ''
                    elif a.name in ('low_temperature', 'high_temperature'):
                        detail = f'{float(state.measurement_c):.2f} degC'
                    msg = a.text + (f' ({detail})' if detail else '')
                else:
                    msg = a.name.replace('_', ' ') + ' cleared'
                out.append(AlarmTransition(a, now, msg))
        return out
