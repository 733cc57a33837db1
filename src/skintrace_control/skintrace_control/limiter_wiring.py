"""The independent temperature limiter inside the in-process closed loop.

:func:`skintrace_control.closed_loop.simulate` calls :class:`LimiterWiring` once
per sample around the plant step, in the order the graph has it (the plant
publishes the limiter's inputs for t_k; the limiter answers with the enable
beat for t_k; the converter applies the command of t_k under that enable)::

    f   = wiring.command(t_k, cmd.frequency_hz)    ('controller_runaway': f_max)
    f_a = wiring.before_step(t_k, T(k), f)         the limiter's decision, the lease
    rec = sim.step(f_a)
    wiring.after_step(t_k, f, rec)                 the converter's readings of [t_k, t_k+h)

The converter part is the same :class:`skintrace_plant.converter.Converter` the
``pipe_plant`` node uses and the limiter the same
:class:`skintrace_protection.limiter.TemperatureLimiter` the
``temperature_limiter`` node drives, so the graph and the in-process loop apply
the same enable to the same interval. While the limiter is armed and no
protection fault is active the frequency passes unchanged: the trajectory is
the unprotected one bit for bit.
"""

from skintrace_infra.enable_lease import Beat
from skintrace_plant.converter import Converter
from skintrace_protection.limiter import LimiterInputs, TemperatureLimiter

#: The in-process lease: missed beats before 0 W (every beat arrives in-process).
LEASE_BEATS = 3


class LimiterWiring:
    """See the module doc.

    Parameters
    ----------
    sim : PlantSimulator
    config : LimiterConfig
    controller_trip_c : float or None
        The controller's own trip; the limit must lie above it (the controller trips
        first in a healthy loop). None: not checked (no supervision).
    faults : FaultInjector, optional
    """

    def __init__(self, sim, config, controller_trip_c=None, faults=None):
        if controller_trip_c is not None and not config.limit_c > controller_trip_c:
            raise ValueError(f"the limiter's limit_c ({config.limit_c:g} C) must lie above the "
                             f"controller's trip_c ({controller_trip_c:g} C): the controller "
                             'trips first, the limiter is the independent back-up')
        h_ns = int(round(float(sim.config.sample_period_s) * 1e9))
        self.limiter = TemperatureLimiter(config)
        self.converter = Converter(sim.nonlinearity, h_ns, LEASE_BEATS, faults=faults)
        self.faults = faults
        self.f_max_hz = float(sim.config.f_max_hz)
        self._seq = 0
        self._enabled, self._reason = True, 'enabled'
        self.alarms = []          # {'t_s', 'alarm'} at each alarm's onset

    def command(self, stamp_ns, frequency_hz):
        """The frequency the controller and commander command ('controller_runaway': f_max)."""
        if self.faults is not None and 'controller_runaway' in self.faults.active(stamp_ns * 1e-9):
            return self.f_max_hz
        return frequency_hz

    def before_step(self, stamp_ns, true_temperature_c, frequency_hz):
        """The limiter decides the enable of [t_k, t_k + h); returns the frequency applied."""
        readings = self.converter.limiter_readings(stamp_ns, true_temperature_c)
        before = set(self.limiter.last.alarms) if self.limiter.last is not None else set()
        d = self.limiter.step(LimiterInputs(stamp_ns, *readings))
        for a in d.alarms:
            if a not in before:
                self.alarms.append({'t_s': stamp_ns * 1e-9, 'alarm': a})
        self.decision = d
        self._seq += 1
        self.converter.on_beat(Beat(stamp_ns, d.enable, self._seq, d.reason))
        f, self._enabled, self._reason = self.converter.frequency_to_apply(stamp_ns, frequency_hz)
        return f

    def after_step(self, stamp_ns, frequency_hz, rec):
        self.converter.measure(stamp_ns, frequency_hz, rec.frequency_hz, rec.power_w,
                               self._enabled, self._reason)

    def observed(self):
        """The limiter's newest state as the controller sees it on ``limiter/state``
        (:class:`~skintrace_control.controller_core.LimiterObserved`), or None before
        its first decision."""
        from .controller_core import LimiterObserved
        d = getattr(self, 'decision', None)
        if d is None:
            return None
        return LimiterObserved(int(d.stamp_ns), str(d.mode), str(d.cause), tuple(d.alarms),
                               bool(d.test))

    def mode_changes(self):
        """The limiter's trips and resets as ``{'t_s', 'mode', 'reason'}`` entries."""
        out = []
        for ev in self.limiter.trips:
            what = 'ground-fault test' if ev.test else 'trip'
            out.append({'t_s': ev.stamp_ns * 1e-9, 'mode': 'limiter_tripped',
                        'reason': f'limiter {what}: {ev.cause} ({ev.value:.6g})'})
        return out

    def summary(self, core=None):
        """``limiter_trips`` (``{'t_s', 'cause'}``), ``limiter_limit_c``, ``limiter_alarms``;
        with ``core``, ``controller_saw_limiter``: the limiter's mode and cause in the
        controller's own state at the end (what its ControllerState and /diagnostics show)."""
        out = {'limiter_trips': [{'t_s': ev.stamp_ns * 1e-9, 'cause': ev.cause}
                                 for ev in self.limiter.trips],
               'limiter_limit_c': float(self.limiter.config.limit_c),
               'limiter_alarms': list(self.alarms)}
        if core is not None:
            seen = core.limiter
            out['controller_saw_limiter'] = (None if seen is None else
                                             {'mode': seen.mode, 'cause': seen.cause})
        return out


__all__ = ['LimiterWiring', 'LEASE_BEATS']
