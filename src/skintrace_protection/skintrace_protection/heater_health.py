"""Heater health from the converter's electrical readings (pure).

Two checks, as industrial heat-tracing controllers make them:

- current while the output is off: the converter says its output is off and
  still measures more than ``current_off_alarm_a`` through the heater: a
  contactor or semiconductor switch stuck closed. Alarm at the first such
  interval.
- element resistance: R = V / I over every interval with at least
  ``min_current_a``, smoothed (exponential average over ``smoothing_samples``);
  the first ``reference_samples`` such intervals give the reference. A drift of
  more than ``drift_pct`` from the reference (an element ageing, a joint
  corroding, a short between turns) raises an alarm.

Neither check trips the limiter: the first is a fault its enable cannot clear
(the stuck switch passes current whatever the enable says), the second is a
maintenance warning.
"""

from dataclasses import dataclass
import math


@dataclass(frozen=True)
class HealthAssessment:
    """``current_while_off`` and ``resistance_drift`` alarms; ``resistance_ohm`` (smoothed,
    NaN before any reading) and ``reference_ohm`` (NaN before it is set)."""

    current_while_off: bool
    resistance_drift: bool
    resistance_ohm: float
    reference_ohm: float


class HeaterHealth:
    """See the module doc."""

    def __init__(self, current_off_alarm_a=0.5, min_current_a=1.0, drift_pct=10.0,
                 smoothing_samples=10, reference_samples=10):
        self.current_off_alarm_a = float(current_off_alarm_a)
        self.min_current_a = float(min_current_a)
        self.drift_pct = float(drift_pct)
        if not (self.current_off_alarm_a > 0 and self.min_current_a > 0 and self.drift_pct > 0):
            raise ValueError('heater health: current_off_alarm_a, min_current_a and drift_pct '
                             'must be > 0')
        if int(smoothing_samples) < 1 or int(reference_samples) < 1:
            raise ValueError('heater health: smoothing_samples and reference_samples must be >= 1')
        self._alpha = 1.0 / int(smoothing_samples)
        self._ref_n = int(reference_samples)
        self._ref_sum = 0.0
        self._ref_count = 0
        self.reference_ohm = math.nan
        self.resistance_ohm = math.nan

    def update(self, output_on, current_a, voltage_v):
        """One interval's readings: output on [bool], current [A], voltage [V] (NaN: not
        reported)."""
        i, v = float(current_a), float(voltage_v)
        off_alarm = (not output_on) and math.isfinite(i) and abs(i) > self.current_off_alarm_a
        if output_on and math.isfinite(i) and math.isfinite(v) and abs(i) >= self.min_current_a:
            r = abs(v / i)
            self.resistance_ohm = r if math.isnan(self.resistance_ohm) else \
                self.resistance_ohm + self._alpha * (r - self.resistance_ohm)
            if self._ref_count < self._ref_n:
                self._ref_sum += r
                self._ref_count += 1
                if self._ref_count == self._ref_n:
                    self.reference_ohm = self._ref_sum / self._ref_n
        drift = (math.isfinite(self.reference_ohm) and
                 abs(self.resistance_ohm - self.reference_ohm) > self.drift_pct / 100.0 *
                 self.reference_ohm)
        return HealthAssessment(bool(off_alarm), bool(drift), self.resistance_ohm,
                                self.reference_ohm)


__all__ = ['HeaterHealth', 'HealthAssessment']
