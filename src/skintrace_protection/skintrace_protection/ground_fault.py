"""Ground-fault (earth-leakage) supervision of a heating circuit (pure).

The converter measures the earth leakage current of the circuit [mA]; the
supervision raises an alarm at ``alarm_ma`` and trips at ``trip_ma``. Both are
set at commissioning from the circuit's normal leakage: a long skin-effect
circuit leaks more through its insulation than a short heater, so the levels
sit above what the healthy circuit leaks. 30 mA is the usual
equipment-protection trip level for heat-tracing circuits (docs/safety.md).

The test button adds ``test_leakage_ma`` to the next measurement, so the path
measurement -> trip -> enable off -> 0 W runs end to end; the trip it causes
is reported as a test.
"""

from dataclasses import dataclass
import math


@dataclass(frozen=True)
class GroundFaultAssessment:
    """``level`` 'ok', 'alarm', 'trip' or 'unknown' (no reading); ``leakage_ma`` as
    assessed (test leakage included); ``test`` True when the test leakage was added."""

    level: str
    leakage_ma: float
    test: bool = False


class GroundFaultSupervisor:
    """See the module doc. ``alarm_ma < trip_ma < test_leakage_ma`` [mA]."""

    def __init__(self, alarm_ma=20.0, trip_ma=30.0, test_leakage_ma=None):
        a, t = float(alarm_ma), float(trip_ma)
        tl = 1.5 * t if test_leakage_ma is None else float(test_leakage_ma)
        if not (math.isfinite(a) and math.isfinite(t) and 0.0 < a < t):
            raise ValueError(f'ground fault: need 0 < alarm_ma < trip_ma, got {alarm_ma!r}, '
                             f'{trip_ma!r}')
        if not (math.isfinite(tl) and tl > t):
            raise ValueError(f'ground fault: test_leakage_ma ({tl!r}) must be above trip_ma '
                             f'({t:g}): the test must trip')
        self.alarm_ma, self.trip_ma, self.test_leakage_ma = a, t, tl
        self._test_pending = False

    def request_test(self):
        """The test button: the next assessment carries the test leakage."""
        self._test_pending = True

    @property
    def test_pending(self):
        return self._test_pending

    def assess(self, leakage_ma):
        """Assess one measurement [mA] (NaN: the converter reported none)."""
        test = self._test_pending
        self._test_pending = False
        x = float(leakage_ma)
        if not math.isfinite(x):
            if not test:
                return GroundFaultAssessment('unknown', math.nan)
            x = 0.0
        if test:
            x += self.test_leakage_ma
        if x >= self.trip_ma:
            return GroundFaultAssessment('trip', x, test)
        if x >= self.alarm_ma:
            return GroundFaultAssessment('alarm', x, test)
        return GroundFaultAssessment('ok', x, test)


__all__ = ['GroundFaultSupervisor', 'GroundFaultAssessment']
