"""The heating-enable lease between a protection device and the converter (pure).

The limiter answers every sample of its own sensor with a beat: (stamp of the
sample [ns], enable bit, sequence number). The converter heats over the
interval [t_k, t_k + h) only while the newest beat it holds says *enable* and
is fresh: stamped no more than ``missed_beats - 1`` sample periods before t_k.
A limiter that dies, hangs or loses its link stops beating, and after
``missed_beats`` missed beats the converter applies 0 W: the enable fails
safe, whatever the controller commands.

Lockstep: the converter waits for the beat of t_k (as for the command of
t_k), so a live limiter's decision for sample k always acts on interval k and
the run equals the in-process loop; a beat that does not come within the
converter's wait is a missed beat. Real time: the newest beat is used.

The same rule is what a drive's own communication-loss supervision does with
its enable bit (a timeout after which it stops): a field profile maps
``missed_beats`` to that timeout.
"""

from dataclasses import dataclass


@dataclass(frozen=True)
class Beat:
    """One beat: ``stamp_ns`` of the sample it answers, ``enable``, ``sequence``, ``reason``."""

    stamp_ns: int
    enable: bool
    sequence: int = 0
    reason: str = ''


class EnableLease:
    """The converter's side of the lease.

    Parameters
    ----------
    sample_period_ns : int
        h [ns].
    missed_beats : int >= 1
        Beats that may be missed before the converter applies 0 W.
    """

    def __init__(self, sample_period_ns, missed_beats=3):
        if int(missed_beats) < 1:
            raise ValueError(f'missed_beats must be >= 1, got {missed_beats!r}')
        if int(sample_period_ns) <= 0:
            raise ValueError(f'sample_period_ns must be > 0, got {sample_period_ns!r}')
        self.h_ns = int(sample_period_ns)
        self.missed_beats = int(missed_beats)
        self.newest = None

    def on_beat(self, beat):
        """Take a beat; an older one than the newest held is ignored. Returns True if taken."""
        if self.newest is not None and beat.stamp_ns < self.newest.stamp_ns:
            return False
        self.newest = beat
        return True

    def has_beat_for(self, stamp_ns):
        """True when a beat for the sample at ``stamp_ns`` (or a later one) is held."""
        return self.newest is not None and self.newest.stamp_ns >= stamp_ns

    def enabled(self, stamp_ns):
        """(enabled, reason) for the interval starting at ``stamp_ns`` [ns]."""
        b = self.newest
        if b is None:
            return False, 'no enable from the limiter yet'
        age = (stamp_ns - b.stamp_ns) // self.h_ns
        if age >= self.missed_beats:
            return False, (f'enable lease expired: no beat for {age} sample periods '
                           f'(limit {self.missed_beats})')
        if not b.enable:
            return False, f'limiter enable off ({b.reason or "no reason given"})'
        return True, 'enabled'


__all__ = ['Beat', 'EnableLease']
