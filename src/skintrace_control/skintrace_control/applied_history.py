"""The one applied-power history of a controller (pure: no rclpy, no clock).

One record per heating interval [t_k, t_k + h), keyed by its stamp t_k [ns]
(:class:`Interval`): what the converter reported for it (its ``AppliedHeating``, the
authority), what the commander echoed for it (the design-model power of the command it
sent), and the power a start or restart counts as applied over it (``applied_w``, with
the rank of its source: ``'assumed'`` < ``'echo'`` < ``'converter'``). The link to the
converter (:class:`~skintrace_control.converter_link.ConverterLink`) writes the reports
and echoes and reads them per sample; the supervised loop
(:class:`~skintrace_control.supervised_loop.SupervisedLoop`) writes the applied powers
and reads the intervals before a restart from them (:meth:`AppliedHistory.earlier_w`,
:meth:`AppliedHistory.interval_before_w`); the controller core hands both the same
history.

Units: stamps integer ns, power W.
"""

from dataclasses import dataclass
import math
from typing import Dict, List, Optional, Tuple

#: Sources of an applied power, from the least to the most authoritative.
APPLIED_SOURCES = ('assumed', 'echo', 'converter')


@dataclass
class Interval:
    """What is known of one heating interval.

    ``report``: the converter's report (a ``converter_link.Report``; None: none came);
    ``echo_w``: the commander's echo [W] (None: none); ``applied``: (rank in
    :data:`APPLIED_SOURCES`, power [W]) counted as applied at a restart (None: none).
    """

    report: object = None
    echo_w: Optional[float] = None
    applied: Optional[Tuple[int, float]] = None


class AppliedHistory:
    """See the module docstring.

    Parameters
    ----------
    keep : int >= 1
        Intervals kept (the newest by stamp; older ones are dropped).
    """

    def __init__(self, keep: int = 128):
        self.keep = max(int(keep), 1)
        self._at: Dict[int, Interval] = {}
        self._newest_report_ns: Optional[int] = None

    def _interval(self, stamp_ns: int) -> Interval:
        iv = self._at.get(stamp_ns)
        if iv is None:
            iv = self._at[stamp_ns] = Interval()
            if len(self._at) > self.keep:
                for s in sorted(self._at)[:len(self._at) - self.keep]:
                    del self._at[s]
        return iv

    # --- the converter's reports and the commander's echoes ------------------------------
    def add_report(self, report) -> None:
        """Keep the converter's report for the interval at ``report.stamp_ns``."""
        self._interval(report.stamp_ns).report = report
        if self._newest_report_ns is None or report.stamp_ns > self._newest_report_ns:
            self._newest_report_ns = report.stamp_ns

    def report(self, stamp_ns: int):
        """The converter's report for the interval at ``stamp_ns`` (None: none kept)."""
        iv = self._at.get(stamp_ns)
        return None if iv is None else iv.report

    @property
    def newest_report_ns(self) -> Optional[int]:
        """Stamp [ns] of the newest interval the converter reported (None before any)."""
        return self._newest_report_ns

    def add_echo(self, stamp_ns: int, power_w: float) -> None:
        """Keep the commander's echo [W] for the interval at ``stamp_ns``."""
        self._interval(stamp_ns).echo_w = float(power_w)

    def echo_w(self, stamp_ns: int) -> Optional[float]:
        """The commander's echo for the interval at ``stamp_ns`` [W] (None: none kept)."""
        iv = self._at.get(stamp_ns)
        return None if iv is None else iv.echo_w

    # --- the powers a restart counts as applied -------------------------------------------
    def note(self, stamp_ns: int, power_w: float, source: str) -> None:
        """Count ``power_w`` [W] as applied over the interval at ``stamp_ns``, unless a
        more authoritative source already said what was (a power that is not a finite
        number >= 0 or a stamp that is not an int is not kept)."""
        if source not in APPLIED_SOURCES:
            raise ValueError(f'source must be one of {APPLIED_SOURCES}, got {source!r}')
        if not (isinstance(stamp_ns, int) and math.isfinite(power_w) and power_w >= 0.0):
            return
        rank = APPLIED_SOURCES.index(source)
        iv = self._interval(stamp_ns)
        if iv.applied is None or rank >= iv.applied[0]:
            iv.applied = (rank, float(power_w))

    def applied_w(self, stamp_ns: int) -> Optional[float]:
        """The power counted as applied over the interval at ``stamp_ns`` [W] (None)."""
        iv = self._at.get(stamp_ns)
        return None if iv is None or iv.applied is None else iv.applied[1]

    def forget_applied(self) -> None:
        """Drop every applied power (the converter's time went back: a new timeline)."""
        for iv in self._at.values():
            iv.applied = None

    def _applied_stamps(self) -> List[int]:
        return [s for s, iv in self._at.items() if iv.applied is not None]

    def earlier_w(self, stamp_ns: int, samples: int, period_ns: int) -> List[float]:
        """Powers applied over the intervals t_k - M h ... t_k - 2 h before the sample at
        ``stamp_ns`` = t_k [W], oldest first (M = ``samples``, h = ``period_ns``), from the
        oldest one kept on. An interval without an applied power counts as 0 W: nothing
        reached the converter and its watchdog held 0 Hz (a report merely late makes the
        controller expect a dip that does not come: it answers with less heating, the safe
        side). Empty when nothing before the sample is kept."""
        h = int(period_ns)
        known = [s for s in self._applied_stamps() if s < stamp_ns - h // 2]
        if not known:
            return []
        first = min(known)
        out = []
        for j in range(int(samples), 1, -1):
            s = stamp_ns - j * h
            if s < first - h // 2:
                continue
            p = self.applied_w(s)
            if p is None:   # stamps are multiples of h; tolerate a rounded stamp
                near = [t for t in known if abs(t - s) <= h // 2]
                p = self.applied_w(near[0]) if near else None
            out.append(p if p is not None else 0.0)
        return out

    def interval_before_w(self, stamp_ns: int, period_ns: int,
                          given_w: float) -> Tuple[float, str]:
        """(power over the interval just before the sample at ``stamp_ns`` [W], why it is
        not ``given_w`` or ''): its applied power when kept; ``given_w`` when nothing
        older is kept either; else 0 W (the history has reports, but not that one yet:
        counted like every interval without one, the safe side)."""
        h = int(period_ns)
        stamps = self._applied_stamps()
        near = [s for s in stamps if abs(s - (stamp_ns - h)) <= h // 2]
        if near:
            return float(self.applied_w(near[0])), ''
        older = [s for s in stamps if s < stamp_ns - h - h // 2]
        if not older:
            return float(given_w), ''
        return 0.0, (f'no report yet for the interval at t = {(stamp_ns - h) * 1e-9:g} s '
                     f'(the newest is for t = {max(older) * 1e-9:g} s): taken as 0 W, '
                     f'not {float(given_w):g} W')


__all__ = ['AppliedHistory', 'Interval', 'APPLIED_SOURCES']
