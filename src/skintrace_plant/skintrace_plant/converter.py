"""The simulated converter's protection-side behaviour, pure (no rclpy): the limiter's
enable lease, the electrical readings, the limiter's own sensor and the converter faults.

One :class:`Converter` sits between the frequency command and
:meth:`~skintrace_plant.simulator.PlantSimulator.step`, in the ``pipe_plant``
node (through :class:`~skintrace_plant.stepper.PlantStepper`) and in the
in-process loop alike, so both apply the same enable and report the same
numbers:

- enable lease (``lease_beats`` > 0): the interval [t_k, t_k + h) is heated
  only while :class:`skintrace_infra.enable_lease.EnableLease` allows it;
  otherwise the converter applies 0 Hz whatever it was commanded (its output
  is off). ``lease_beats`` 0: no limiter is attached, the converter follows
  its commands as before.
- electrical readings per interval: heater current ``I = sqrt(P / R)`` and
  voltage ``V = I R`` from the applied power P and the element resistance
  ``element_resistance_ohm`` R, and the earth leakage current (the circuit's
  normal ``leakage_ma``; a ``ground_fault`` adds ``ground_fault_ma``).
- the limiter's own sensor: the pipe temperature at t_k (a second sensor
  beside the controller's, without its delay and noise); a
  ``limiter_sensor_open`` fault reads :data:`OPEN_CIRCUIT_READING_C`, the full
  scale an open RTD drives its transmitter to.
- ``current_while_off``: the converter's output switches off (0 Hz) and a
  switch stuck closed keeps ``stuck_current_a`` flowing through the heater
  (reported; the heat of that current is not modelled: the pipe is unheated).

Faults come from a :class:`~skintrace_plant.faults.FaultInjector` schedule
(in-process ``--fault``) or from the node's run-time switches
(:attr:`Converter.switches`); either makes the fault active.
"""

from dataclasses import dataclass
import math

from skintrace_infra.enable_lease import EnableLease

#: What the limiter's sensor reads with its circuit open [degC] (beyond any RTD range).
OPEN_CIRCUIT_READING_C = 2000.0


@dataclass(frozen=True)
class Interval:
    """What the converter did over one interval (besides the plant's StepRecord)."""

    commanded_frequency_hz: float
    enable_required: bool
    enabled: bool
    enable_reason: str
    output_on: bool
    current_a: float
    voltage_v: float
    leakage_ma: float


class Converter:
    """See the module doc.

    Parameters
    ----------
    nonlinearity : the plant's P(f)
    sample_period_ns : int
        h [ns].
    lease_beats : int >= 0
        Beats the converter may miss before 0 W (0: no enable lease).
    enable_wait_s : float
        Lockstep: wall time the converter waits for the beat of a sample before it
        counts the beat as missed [s].
    element_resistance_ohm, leakage_ma, ground_fault_ma, stuck_current_a : float
        R [ohm], the normal earth leakage [mA], the leakage a ground fault adds [mA],
        the current a stuck switch passes [A].
    faults : FaultInjector, optional
        Scheduled faults (``ground_fault``, ``current_while_off``, ``limiter_sensor_open``).
    """

    def __init__(self, nonlinearity, sample_period_ns, lease_beats=0, enable_wait_s=1.0,
                 element_resistance_ohm=1.0, leakage_ma=2.0, ground_fault_ma=60.0,
                 stuck_current_a=5.0, faults=None):
        self.nonlinearity = nonlinearity
        self.h_ns = int(sample_period_ns)
        self.lease = EnableLease(self.h_ns, lease_beats) if int(lease_beats) > 0 else None
        self.enable_wait_s = float(enable_wait_s)
        if not float(element_resistance_ohm) > 0:
            raise ValueError(f'element_resistance_ohm must be > 0, got {element_resistance_ohm!r}')
        self.resistance_ohm = float(element_resistance_ohm)
        self.leakage_ma = float(leakage_ma)
        self.ground_fault_ma = float(ground_fault_ma)
        self.stuck_current_a = float(stuck_current_a)
        self.faults = faults
        #: run-time fault switches (the node's parameters): kind -> bool
        self.switches = {'ground_fault': False, 'current_while_off': False,
                         'limiter_sensor_open': False}
        self.last = None            # newest Interval

    @classmethod
    def from_node_parameters(cls, nonlinearity, sample_period_ns, v):
        """The converter of a ``pipe_plant`` node's parameter values ``v`` (a dict)."""
        conv = cls(nonlinearity, sample_period_ns, v['enable_lease_beats'], v['enable_wait_s'],
                   v['element_resistance_ohm'], v['leakage_ma'], v['ground_fault_ma'],
                   v['stuck_current_a'])
        conv.switches.update({k: bool(v[k]) for k in conv.switches})
        return conv

    @property
    def enable_required(self):
        return self.lease is not None

    def active(self, kind, stamp_ns):
        if self.switches.get(kind):
            return True
        return self.faults is not None and kind in self.faults.active(stamp_ns * 1e-9)

    # --- the enable ---------------------------------------------------------------
    def on_beat(self, beat):
        """A beat (:class:`~skintrace_infra.enable_lease.Beat`); True if taken."""
        return self.lease.on_beat(beat) if self.lease is not None else False

    def ready(self, stamp_ns, waited_s):
        """Lockstep: may the interval at ``stamp_ns`` be applied now? (the beat for it is
        here, none is needed, or ``waited_s`` of wall time passed without it)."""
        return (self.lease is None or self.lease.has_beat_for(stamp_ns)
                or waited_s >= self.enable_wait_s)

    # --- one interval ---------------------------------------------------------------
    def frequency_to_apply(self, stamp_ns, frequency_hz):
        """(frequency the pipe gets [Hz], enabled, reason) for the interval at ``stamp_ns``."""
        if self.lease is None:
            enabled, reason = True, 'enabled'
        else:
            enabled, reason = self.lease.enabled(stamp_ns)
        f = float(frequency_hz)
        if not enabled:
            f = 0.0
        if self.active('current_while_off', stamp_ns):
            f = 0.0
        return f, enabled, reason

    def measure(self, stamp_ns, commanded_hz, applied_hz, power_w, enabled, reason):
        """The :class:`Interval` the converter reports for the interval at ``stamp_ns``."""
        on = applied_hz > 0.0 and power_w > 0.0
        i = math.sqrt(max(power_w, 0.0) / self.resistance_ohm)
        if self.active('current_while_off', stamp_ns):
            on, i = False, self.stuck_current_a
        leak = self.leakage_ma + (self.ground_fault_ma if self.active('ground_fault', stamp_ns)
                                  else 0.0)
        self.last = Interval(float(commanded_hz), self.enable_required, bool(enabled), reason,
                             bool(on), float(i), float(i * self.resistance_ohm), float(leak))
        return self.last

    def limiter_temperature_c(self, stamp_ns, true_temperature_c):
        """The limiter's own sensor at ``stamp_ns`` [degC]."""
        if self.active('limiter_sensor_open', stamp_ns):
            return OPEN_CIRCUIT_READING_C
        return float(true_temperature_c)

    def limiter_readings(self, stamp_ns, true_temperature_c):
        """(temperature_c, leakage_ma, current_a, voltage_v, output_on) the limiter reads at
        ``stamp_ns``: its sensor now and the converter's readings of the interval before
        (NaN and off before the first interval)."""
        t = self.limiter_temperature_c(stamp_ns, true_temperature_c)
        a = self.last
        if a is None:
            return t, math.nan, math.nan, math.nan, False
        return t, a.leakage_ma, a.current_a, a.voltage_v, a.output_on


__all__ = ['Converter', 'Interval', 'OPEN_CIRCUIT_READING_C']
