"""Where the limiter's enable goes: an interface with one method (pure).

The node hands every beat (:class:`skintrace_infra.enable_lease.Beat`) to an
:class:`EnableOutput`. The implementation in use publishes it on the ROS topic
``heating/enable`` the simulated converter honours; a field implementation
writes the drive's enable (OFF2, coast-stop) bit over the limiter's own
connection and maps the lease to the drive's communication-loss timeout. The
limiter's logic does not change with the output.
"""

from abc import ABC, abstractmethod


class EnableOutput(ABC):
    """One destination of the enable."""

    @abstractmethod
    def write(self, beat):
        """Send one beat (enable on or off for the interval at ``beat.stamp_ns``)."""

    def close(self):
        """Release the connection (nothing by default)."""


__all__ = ['EnableOutput']
