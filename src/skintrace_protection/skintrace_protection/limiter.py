"""The independent temperature limiter: one latched decision per sample (pure).

The limiter reads its own sensor (a second one on the pipe, not the
controller's) and the converter's electrical readings, and decides the
heating enable of the next interval. It trips (enable off, latched) when:

``over_limit``
    its temperature is at or above ``limit_c`` (which lies above the
    controller's own trip, so the controller trips first in a healthy loop);
``sensor_nan``, ``sensor_open``, ``sensor_out_of_range``
    its sensor fails: a non-finite reading, a reading at or above
    ``open_circuit_c`` (an open RTD drives its transmitter to full scale), a
    reading outside ``[valid_min_c, valid_max_c]``; or the input module says so
    itself (``LimiterInputs.sensor_fault``, from its status bits);
``sensor_stale``
    no reading for ``stale_timeout_s`` after a first one (the node's watchdog
    calls :meth:`TemperatureLimiter.on_silence`);
``ground_fault`` / ``ground_fault_test``
    the earth leakage is at or above the trip level (the test button's
    injected leakage: reported as a test).

Alarms that do not trip: ``ground_fault`` above the alarm level,
``current_while_off`` and ``resistance_drift`` (:mod:`.heater_health`).

A trip stays latched until :meth:`TemperatureLimiter.reset` is given the
operator credential (checked against the salted hash of the configuration)
while the temperature is valid and below ``limit_c - hysteresis_k`` and the
leakage below its trip level; a refusal says why. Wrong credentials are
counted; every ``reset_lockout_attempts`` in a row lock the reset out for a
wall time that doubles with each lockout (:class:`~.credential.CredentialGuard`). Nothing else clears it: no
parameter, no restart of the controller. Before its first valid reading the
limiter holds the enable off (mode ``waiting``, not latched).

Inputs are given in time order, one :class:`LimiterInputs` per sample; the
decision for the sample stamped t_k acts on the interval [t_k, t_k + h).
"""

from dataclasses import dataclass
import math

import time

from .credential import CredentialGuard, parse_stored
from .ground_fault import GroundFaultSupervisor
from .heater_health import HeaterHealth

MODES = ('waiting', 'armed', 'tripped')
TRIP_CAUSES = ('over_limit', 'sensor_nan', 'sensor_open', 'sensor_out_of_range',
               'sensor_stale', 'ground_fault', 'ground_fault_test')
ALARMS = ('ground_fault', 'current_while_off', 'resistance_drift')
#: trips an input module's status may report for the limiter's sensor
SENSOR_FAULTS = ('sensor_nan', 'sensor_open', 'sensor_out_of_range')


@dataclass(frozen=True)
class LimiterConfig:
    """The limiter's settings (its configuration file; none can change at run time).

    Parameters
    ----------
    limit_c : float
        Trip limit of its own temperature [degC].
    hysteresis_k : float > 0
        A reset needs the temperature below ``limit_c - hysteresis_k`` [K].
    valid_min_c, valid_max_c : float
        Range of a plausible reading [degC]; ``valid_max_c > limit_c``.
    open_circuit_c : float
        A reading at or above it is an open sensor circuit [degC].
    stale_timeout_s : float > 0
        Wall time without a reading before the limiter trips [s].
    ground_fault_alarm_ma, ground_fault_trip_ma, test_leakage_ma : float
        Earth-leakage alarm and trip levels, and the test button's leakage [mA].
    current_off_alarm_a, min_current_a, resistance_drift_pct : float
        Heater health (:class:`~.heater_health.HeaterHealth`) [A], [A], [%].
    credential_hash : str
        ``scrypt$N$R$P$SALT$HASH`` of the reset credential ('' : no reset possible).
    reset_lockout_attempts : int >= 1
        Wrong credentials in a row that lock the reset out [-].
    reset_lockout_s, reset_lockout_max_s : float
        First lockout, and the ceiling of the doubling lockouts [s] of wall time.
    """

    limit_c: float = 120.0
    hysteresis_k: float = 10.0
    valid_min_c: float = -40.0
    valid_max_c: float = 400.0
    open_circuit_c: float = 850.0
    stale_timeout_s: float = 5.0
    ground_fault_alarm_ma: float = 20.0
    ground_fault_trip_ma: float = 30.0
    test_leakage_ma: float = 45.0
    current_off_alarm_a: float = 0.5
    min_current_a: float = 1.0
    resistance_drift_pct: float = 10.0
    credential_hash: str = ''
    reset_lockout_attempts: int = 3
    reset_lockout_s: float = 30.0
    reset_lockout_max_s: float = 900.0

    def __post_init__(self):
        for name in ('limit_c', 'hysteresis_k', 'valid_min_c', 'valid_max_c', 'open_circuit_c',
                     'stale_timeout_s'):
            if not math.isfinite(float(getattr(self, name))):
                raise ValueError(f'limiter: {name} must be finite, got {getattr(self, name)!r}')
        if self.hysteresis_k <= 0:
            raise ValueError(f'limiter: hysteresis_k must be > 0, got {self.hysteresis_k!r}')
        if not (self.valid_min_c < self.limit_c - self.hysteresis_k
                and self.limit_c < self.valid_max_c < self.open_circuit_c):
            raise ValueError('limiter: need valid_min_c < limit_c - hysteresis_k, '
                             'limit_c < valid_max_c < open_circuit_c')
        if self.stale_timeout_s <= 0:
            raise ValueError('limiter: stale_timeout_s must be > 0')
        GroundFaultSupervisor(self.ground_fault_alarm_ma, self.ground_fault_trip_ma,
                              self.test_leakage_ma)
        HeaterHealth(self.current_off_alarm_a, self.min_current_a, self.resistance_drift_pct)
        if self.credential_hash:
            parse_stored(self.credential_hash)
        CredentialGuard(self.reset_lockout_attempts, self.reset_lockout_s,
                        self.reset_lockout_max_s)

    def describe(self):
        return {k: getattr(self, k) for k in self.__dataclass_fields__ if k != 'credential_hash'}


@dataclass(frozen=True)
class LimiterInputs:
    """One sample: ``stamp_ns``, its own ``temperature_c`` at t_k, and the converter's
    readings over the interval before (NaN: not reported): ``leakage_ma`` [mA],
    ``current_a`` [A], ``voltage_v`` [V], ``output_on``; ``sensor_fault``: the input
    module's own verdict on the reading ('' none, else one of :data:`SENSOR_FAULTS`),
    which trips whatever the value."""

    stamp_ns: int
    temperature_c: float
    leakage_ma: float = math.nan
    current_a: float = math.nan
    voltage_v: float = math.nan
    output_on: bool = False
    sensor_fault: str = ''


@dataclass(frozen=True)
class TripEvent:
    """A trip: when [ns], why, the value that caused it, whether the test button did it."""

    stamp_ns: int
    cause: str
    value: float
    test: bool = False

    def describe(self):
        return {'t_s': self.stamp_ns * 1e-9, 'cause': self.cause, 'value': self.value,
                'test': self.test}


@dataclass(frozen=True)
class LimiterDecision:
    """The enable of the interval starting at ``stamp_ns``, the mode, the latched cause
    ('' when none), the active alarms and the readings it was made from."""

    stamp_ns: int
    enable: bool
    mode: str
    cause: str
    alarms: tuple
    temperature_c: float
    leakage_ma: float
    resistance_ohm: float = math.nan
    test: bool = False

    @property
    def reason(self):
        if self.mode == 'tripped':
            return f'tripped: {self.cause}' + (' (test)' if self.test else '')
        return 'no valid reading yet' if self.mode == 'waiting' else 'armed'


@dataclass
class _Latch:
    cause: str = ''
    test: bool = False


class TemperatureLimiter:
    """See the module doc. ``config``: :class:`LimiterConfig`."""

    def __init__(self, config=LimiterConfig()):
        self.config = config
        c = config
        self.ground = GroundFaultSupervisor(c.ground_fault_alarm_ma, c.ground_fault_trip_ma,
                                            c.test_leakage_ma)
        self.health = HeaterHealth(c.current_off_alarm_a, c.min_current_a,
                                   c.resistance_drift_pct)
        self.guard = CredentialGuard(c.reset_lockout_attempts, c.reset_lockout_s,
                                     c.reset_lockout_max_s)
        self.mode = 'waiting'
        self._latch = _Latch()
        self.trips = []            # TripEvent, in order
        self.resets = []           # stamp_ns of every accepted reset
        self.events = []           # (level, message) lines for the log, taken by the node
        self.last = None           # newest LimiterDecision
        self.last_temperature_c = math.nan
        self.last_sensor_fault = ''
        self.last_leakage_ma = math.nan
        self._read_since_trip = True

    # --- trips ----------------------------------------------------------------
    def _trip(self, stamp_ns, cause, value, test=False):
        if self.mode == 'tripped':
            return
        self.mode = 'tripped'
        self._latch = _Latch(cause, test)
        self._read_since_trip = False
        ev = TripEvent(int(stamp_ns), cause, float(value), bool(test))
        self.trips.append(ev)
        what = 'ground-fault test trip' if test else 'TRIP'
        self.events.append(('error', f'limiter {what}: {cause} ({value:.6g}) at '
                                     f't = {stamp_ns * 1e-9:g} s; heating enable off, latched'))

    def _sensor_fault(self, t, reported=''):
        c = self.config
        if reported:
            return reported if reported in SENSOR_FAULTS else 'sensor_out_of_range'
        if not math.isfinite(t):
            return 'sensor_nan'
        if t >= c.open_circuit_c:
            return 'sensor_open'
        if not (c.valid_min_c <= t <= c.valid_max_c):
            return 'sensor_out_of_range'
        return None

    def step(self, inputs):
        """The decision for one sample (:class:`LimiterInputs`)."""
        c = self.config
        t = float(inputs.temperature_c)
        stamp = int(inputs.stamp_ns)
        alarms = []
        fault = self._sensor_fault(t, inputs.sensor_fault)
        self.last_temperature_c = t
        self.last_sensor_fault = inputs.sensor_fault
        if fault is not None:
            self._trip(stamp, fault, t)
        elif t >= c.limit_c:
            self._trip(stamp, 'over_limit', t)
        elif self.mode == 'waiting':
            self.mode = 'armed'
        gf = self.ground.assess(inputs.leakage_ma)
        self.last_leakage_ma = gf.leakage_ma if not gf.test else float(inputs.leakage_ma)
        if gf.level == 'trip':
            self._trip(stamp, 'ground_fault_test' if gf.test else 'ground_fault', gf.leakage_ma,
                       gf.test)
            if gf.test and self._latch.cause != 'ground_fault_test':
                self.events.append(('warn', 'ground-fault test: the limiter was already tripped '
                                            f'({self._latch.cause}); the test leakage '
                                            f'{gf.leakage_ma:.6g} mA reached the trip level'))
        if gf.level in ('alarm', 'trip') and not gf.test:
            alarms.append('ground_fault')
        self._read_since_trip = True
        hh = self.health.update(bool(inputs.output_on), inputs.current_a, inputs.voltage_v)
        if hh.current_while_off:
            alarms.append('current_while_off')
        if hh.resistance_drift:
            alarms.append('resistance_drift')
        new = set(alarms) - set(self.last.alarms if self.last is not None else ())
        for a in sorted(new):
            self.events.append(('warn', f'limiter alarm: {a} at t = {stamp * 1e-9:g} s'))
        self.last = LimiterDecision(stamp, self.mode == 'armed', self.mode, self._latch.cause,
                                    tuple(alarms), t, gf.leakage_ma, hh.resistance_ohm,
                                    self._latch.test)
        return self.last

    def latch(self, stamp_ns, cause, value=math.nan):
        """Start latched (a trip carried over a restart: :mod:`.latch_store`)."""
        self._trip(stamp_ns, cause, value)

    def on_silence(self, stamp_ns, silent_s):
        """The node's watchdog: ``silent_s`` of wall time without a reading. Trips
        ``sensor_stale`` past ``stale_timeout_s`` once a first reading came (before it
        the enable is off anyway: mode ``waiting``); returns True when tripped by it."""
        if silent_s >= self.config.stale_timeout_s and self.mode == 'armed':
            self._trip(stamp_ns, 'sensor_stale', silent_s)
            self.last = LimiterDecision(int(stamp_ns), False, self.mode, self._latch.cause,
                                        self.last.alarms if self.last else (),
                                        self.last_temperature_c, self.last_leakage_ma)
            return True
        return False

    def request_ground_fault_test(self):
        """The test button: the next sample carries the test leakage (and trips)."""
        self.ground.request_test()
        self.events.append(('info', f'ground-fault test requested: '
                                    f'{self.ground.test_leakage_ma:g} mA injected on the next '
                                    'sample'))

    # --- reset ----------------------------------------------------------------
    def reset(self, credential, stamp_ns=None, wall_s=None):
        """Clear the latched trip: (accepted, reason). Needs the credential (outside a
        lockout), a valid temperature below ``limit_c - hysteresis_k`` and the leakage
        below the trip level. ``wall_s``: the wall time of the attempt [s] (the
        lockout's clock; None: ``time.monotonic()``)."""
        if self.mode != 'tripped':
            return True, f'nothing latched (mode {self.mode})'
        c = self.config
        if not c.credential_hash:
            return self._refuse('no credential hash is configured: this limiter cannot be '
                                'reset (set credential_hash in its configuration file)')
        now_s = time.monotonic() if wall_s is None else float(wall_s)
        lockouts = self.guard.lockouts
        ok, why = self.guard.check(credential, c.credential_hash, now_s)
        if not ok:
            if self.guard.lockouts > lockouts:
                self.events.append(('error', f'limiter reset {why.split("; ", 1)[-1]} '
                                             f'({self.guard.wrong_total} wrong since start)'))
            return self._refuse(why)
        t = self.last_temperature_c
        fault = self._sensor_fault(t, self.last_sensor_fault)
        if fault is not None:
            return self._refuse(f'its sensor reads {t!r}: {fault}')
        if not self._read_since_trip:
            return self._refuse('no reading from its sensor since the trip')
        below = c.limit_c - c.hysteresis_k
        if not t < below:
            return self._refuse(f'temperature {t:.6g} C is not below limit - hysteresis = '
                                f'{below:.6g} C')
        leak = self.last_leakage_ma
        if math.isfinite(leak) and leak >= c.ground_fault_trip_ma:
            return self._refuse(f'earth leakage {leak:.6g} mA is at or above the trip level '
                                f'{c.ground_fault_trip_ma:g} mA')
        cause = self._latch.cause
        self.mode = 'armed'
        self._latch = _Latch()
        self.resets.append(stamp_ns)
        self.events.append(('info', f'limiter reset by the operator (was: {cause}); '
                                    f'{t:.6g} C, heating enable on from the next sample'))
        return True, f'reset (was: {cause})'

    def _refuse(self, reason):
        self.events.append(('warn', f'limiter reset refused: {reason}'))
        return False, reason

    def take_events(self):
        out, self.events = self.events, []
        return out


__all__ = ['LimiterConfig', 'LimiterInputs', 'LimiterDecision', 'TripEvent',
           'TemperatureLimiter', 'MODES', 'TRIP_CAUSES', 'ALARMS', 'SENSOR_FAULTS']
