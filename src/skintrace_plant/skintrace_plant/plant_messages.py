"""The messages ``pipe_plant`` publishes, filled from the stepper's actions (no rclpy:
the message classes and the stamp helpers only), so the node keeps I/O and timing.
"""

import math

from sensor_msgs.msg import Temperature
from skintrace_msgs.msg import AppliedHeating, FlowMeasurement, LimiterInputs, PlantState

from skintrace_infra.diagnostics import converter_status
from skintrace_infra.stamps import ns_to_time

FRAME = 'pipe'


def temperature_msg(stamp_ns, temperature_c, noise_std_c):
    """sensor_msgs/Temperature of the controller's sensor at ``stamp_ns``."""
    msg = Temperature()
    msg.header.stamp = ns_to_time(stamp_ns)
    msg.header.frame_id = FRAME
    msg.temperature = float(temperature_c)
    msg.variance = float(noise_std_c) ** 2
    return msg


def limiter_inputs_msg(stamp_ns, readings):
    """LimiterInputs at ``stamp_ns`` from ``Converter.limiter_readings``."""
    t, leak, i, v, on = readings
    return LimiterInputs(header=_header(stamp_ns), temperature_c=float(t), leakage_ma=float(leak),
                         current_a=float(i), voltage_v=float(v), output_on=bool(on))


def flow_msg(stamp_ns, reading):
    """FlowMeasurement at ``stamp_ns`` from ``PlantSimulator.flow_reading()`` (a dict)."""
    return FlowMeasurement(header=_header(stamp_ns), **reading)


def _header(stamp_ns):
    msg = AppliedHeating().header
    msg.stamp = ns_to_time(stamp_ns)
    msg.frame_id = FRAME
    return msg


def idle_applied_msg(stamp_ns, step, power_w, converter):
    """AppliedHeating of the idle converter before any interval (0 Hz, ``sample_period_s`` 0)."""
    msg = AppliedHeating(header=_header(stamp_ns), step=int(step), power_w=float(power_w),
                         commanded_frequency_hz=math.nan, current_a=math.nan,
                         voltage_v=math.nan, leakage_ma=math.nan)
    msg.enable_required = converter.enable_required
    msg.enable_reason = 'no interval yet'
    return msg


def applied_msg(act, sample_period_s):
    """AppliedHeating of the interval a stepper ``Record`` covers."""
    rec = act.record
    msg = AppliedHeating(header=_header(act.stamp_ns), step=rec.step,
                         sample_period_s=float(sample_period_s),
                         frequency_hz=float(rec.frequency_hz), power_w=float(rec.power_w),
                         commanded_frequency_hz=float(rec.commanded_frequency_hz),
                         limited=bool(rec.clipped),
                         command_received=act.command_stamp_ns is not None,
                         command_stamp_ns=int(act.command_stamp_ns or 0),
                         watchdog=bool(act.watchdog))
    iv = act.interval
    if iv is not None:
        msg.commanded_frequency_hz = iv.commanded_frequency_hz
        msg.current_a, msg.voltage_v, msg.leakage_ma = iv.current_a, iv.voltage_v, iv.leakage_ma
        msg.output_on, msg.enable_required = iv.output_on, iv.enable_required
        msg.enabled, msg.enable_reason = iv.enabled, iv.enable_reason
    return msg


def plant_state_msg(act, ambient_c):
    """PlantState (ground truth) of the sample a stepper ``Record`` completed."""
    rec = act.record
    st = PlantState(header=_header(act.stamp_ns), step=rec.step,
                    true_temperature_c=rec.true_temperature_c,
                    measured_temperature_c=rec.measured_temperature_c,
                    frequency_hz=rec.frequency_hz, applied_power_w=rec.power_w,
                    effective_power_w=rec.effective_power_w,
                    disturbance_power_w=rec.effective_power_w - rec.power_w,
                    flow_velocity_m_s=rec.flow_velocity_m_s, ambient_c=float(ambient_c),
                    command_timeout=act.timed_out)
    return st


def converter_diagnostics(node_name, circuit, stepper, applied, temperature_c, stamp_s):
    """The converter's diagnostic status from its stepper and newest AppliedHeating."""
    a = applied
    return converter_status(
        node_name, circuit, started=stepper.started, watchdog=stepper.watchdog_tripped,
        waiting_command=stepper._warned, frequency_hz=a.frequency_hz if a is not None else 0.0,
        power_w=a.power_w if a is not None else 0.0, temperature_c=temperature_c,
        limited=bool(a.limited) if a is not None else False,
        command_timeouts=stepper.timeouts, stamp_s=stamp_s)


__all__ = ['converter_diagnostics', 'flow_msg', 'temperature_msg', 'limiter_inputs_msg', 'idle_applied_msg', 'applied_msg',
           'plant_state_msg']
