"""Faults of a circuit: what the sensor link delivers, and the faults the independent
protection is there for.

A pure schedule of faults (no rclpy), used by ``skintrace simulate --fault``
(through :func:`skintrace_control.closed_loop.simulate`) and by the graph test
that plays the sensor for live controller and commander nodes, so both see the
same samples.

Fault kinds (``KIND@START_S[:DURATION_S]``; without a duration the fault
lasts to the end of the run; active on samples with
``START_S <= t_k < START_S + DURATION_S``):

``sensor_nan``
    the sensor reports NaN;
``sensor_stuck``
    the sensor repeats the last reading it gave before the fault began (the
    first reading of the run if the fault starts at t = 0);
``link_cut``
    no sample reaches the controller (the plant still measures; sim time goes
    on);
``over_temperature``
    the measurement reads ``over_temperature_c`` (default: 5 K above the trip
    limit the caller gives), whatever the pipe does.

Faults the temperature limiter answers (they leave the controller's sensor
alone; :mod:`skintrace_plant.converter` and the in-process wiring act them out):

``controller_runaway``
    the controller commands ``f_max`` whatever it measures (a controller or
    commander software fault);
``limiter_sensor_open``
    the limiter's own sensor circuit is open (it reads full scale);
``ground_fault``
    the circuit's earth leakage rises by the converter's ``ground_fault_ma``;
``current_while_off``
    the converter's output switches off and a switch stuck closed keeps a
    current flowing through the heater.

Temperatures in degC, times in s.
"""

from dataclasses import dataclass
import math

SENSOR_FAULT_KINDS = ('sensor_nan', 'sensor_stuck', 'link_cut', 'over_temperature')
#: Faults the independent limiter answers (they do not change the controller's sensor).
PROTECTION_FAULT_KINDS = ('controller_runaway', 'limiter_sensor_open', 'ground_fault',
                          'current_while_off')
FAULT_KINDS = SENSOR_FAULT_KINDS + PROTECTION_FAULT_KINDS
_EPS_S = 1e-9


@dataclass(frozen=True)
class Fault:
    """One fault: ``kind`` (one of :data:`FAULT_KINDS`) from ``start_s`` [s] for
    ``duration_s`` [s] (inf: to the end)."""

    kind: str
    start_s: float
    duration_s: float = math.inf

    def __post_init__(self):
        if self.kind not in FAULT_KINDS:
            raise ValueError(f'fault kind must be one of {", ".join(FAULT_KINDS)}, '
                             f'got {self.kind!r}')
        if not (math.isfinite(self.start_s) and self.start_s >= 0.0):
            raise ValueError(f'fault start must be a finite time >= 0 s, got {self.start_s!r}')
        if not (self.duration_s > 0.0):    # also rejects NaN
            raise ValueError(f'fault duration must be > 0 s, got {self.duration_s!r}')

    @property
    def end_s(self):
        return self.start_s + self.duration_s

    def active(self, t_s):
        """True on a sample at ``t_s`` [s] inside the fault window."""
        return self.start_s - _EPS_S <= t_s < self.end_s - _EPS_S

    def describe(self):
        dur = None if math.isinf(self.duration_s) else self.duration_s
        return {'kind': self.kind, 'start_s': self.start_s, 'duration_s': dur}


def parse_fault(text):
    """``'KIND@START_S[:DURATION_S]'`` -> :class:`Fault`; ValueError with the reason."""
    if not isinstance(text, str) or '@' not in text:
        raise ValueError(f'a fault is KIND@START_S[:DURATION_S] (KIND one of '
                         f'{", ".join(FAULT_KINDS)}), got {text!r}')
    kind, _, when = text.strip().partition('@')
    start, _, dur = when.partition(':')
    try:
        start_s = float(start)
        duration_s = float(dur) if dur.strip() else math.inf
    except ValueError:
        raise ValueError(f'fault {text!r}: START_S and DURATION_S must be numbers [s]') from None
    try:
        return Fault(kind.strip(), start_s, duration_s)
    except ValueError as exc:
        raise ValueError(f'fault {text!r}: {exc}') from None


class FaultInjector:
    """Applies a list of faults to the sensor readings, sample by sample.

    Parameters
    ----------
    faults : iterable of Fault or str
    over_temperature_c : float
        What an ``over_temperature`` fault reads [degC].

    When several faults are active at once: ``link_cut`` wins (nothing is
    delivered), then ``sensor_nan``, ``over_temperature``, ``sensor_stuck``.
    """

    def __init__(self, faults=(), over_temperature_c=115.0):
        self.faults = tuple(parse_fault(f) if isinstance(f, str) else f for f in faults)
        for f in self.faults:
            if not isinstance(f, Fault):
                raise ValueError(f'faults must be Fault objects or strings, got {f!r}')
        x = float(over_temperature_c)
        if not math.isfinite(x):
            raise ValueError(f'over_temperature_c must be finite, got {over_temperature_c!r}')
        self.over_temperature_c = x
        self._last_good = None      # last reading delivered unchanged
        self._stuck_at = None

    def active(self, t_s):
        """Kinds active at ``t_s`` [s] (a set)."""
        return {f.kind for f in self.faults if f.active(t_s)}

    def sensor(self, t_s, measured_c):
        """(delivered, value): what reaches the controller of the reading
        ``measured_c`` taken at ``t_s``; call once per sample, in time order."""
        kinds = self.active(t_s)
        if 'sensor_stuck' in kinds:
            if self._stuck_at is None:
                self._stuck_at = measured_c if self._last_good is None else self._last_good
        else:
            self._stuck_at = None
        if 'link_cut' in kinds:
            value = None
        elif 'sensor_nan' in kinds:
            value = math.nan
        elif 'over_temperature' in kinds:
            value = self.over_temperature_c
        elif 'sensor_stuck' in kinds:
            value = self._stuck_at
        else:
            value = measured_c
            self._last_good = measured_c
        if value is None:
            return False, measured_c
        return True, value


__all__ = ['FAULT_KINDS', 'SENSOR_FAULT_KINDS', 'PROTECTION_FAULT_KINDS', 'Fault', 'FaultInjector', 'parse_fault']
