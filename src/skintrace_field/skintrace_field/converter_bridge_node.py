"""``converter_bridge``: the frequency converter over Modbus TCP, a thin shell over
:class:`skintrace_field.drive.DriveLogic` and :class:`skintrace_field.link.ModbusLink`.

- ``/heating/frequency`` (FrequencyCommand): each new stamp is clamped and
  written (reference, and the start sequence when the drive is not running);
- ``/pipe/temperature`` (the sample clock): at each sample t_k+1 the drive's
  status block is read, a fault is latched (alarm), and the interval
  [t_k, t_k+1) is reported on ``/heating/applied`` (AppliedHeating, stamped t_k)
  from the drive's measured power; an idle report at start (transient-local),
  as every converter of the project gives;
- a wall timer writes the keep-alive every ``keep_alive_period_s`` and stops the
  drive (reference 0, stop sequence) when no command came for
  ``command_timeout_periods`` sample periods (at least ``command_timeout_min_s``);
- intervals the link lost are reported once it is back, from what the drive shows
  then (:func:`~skintrace_field.drive.gap_reports`);
- ``~/reset_fault`` (ResetTrip): writes the fault-reset sequence; a fault is never
  reset otherwise;
- ``/diagnostics``: link, drive ready/running/fault, fault text, round trips.
On stop the drive is stopped (reference 0, stop sequence).
"""

import math
import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Temperature
from skintrace_infra.diagnostics import ERROR, OK, STALE, WARN, Status, status_name
from skintrace_infra.diagnostics_ros import DiagnosticsPublisher
from skintrace_infra.node_main import run_node
from skintrace_infra.params import ParameterValidator, declare_all
from skintrace_infra.qos import COMMAND_PUB_QOS, COMMAND_QOS
from skintrace_infra.stamps import StampOrder, ns_to_time, time_to_ns
from skintrace_msgs.msg import AppliedHeating, FrequencyCommand
from skintrace_msgs.srv import ResetTrip

from .drive import DriveLogic, gap_reports, interval_report, parse_status, read_plan
from .field_params import CONVERTER_BRIDGE
from .link import ModbusLink
from .profile import load_profile
from .temperature_bridge_node import link_values


class ConverterBridge(Node):
    """See the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('converter_bridge', **kwargs)
        v = declare_all(self, CONVERTER_BRIDGE)
        self.profile = load_profile(v['profile'])
        self.logic = DriveLogic(self.profile, v['f_max_hz'])   # checks the reference scaling
        self.plan = read_plan(self.profile)
        unit = self.profile.unit_id if v['unit_id'] < 0 else v['unit_id']
        self.link = ModbusLink(v['host'], v['port'], unit, v['timeout_s'], v['backoff_min_s'],
                               v['backoff_max_s'])
        self.h_ns = int(round(v['sample_period_s'] * 1e9))
        self.h_s = v['sample_period_s']
        self.keep_alive_s = v['keep_alive_period_s']
        self.command_timeout_wall_s = max(v['command_timeout_min_s'], v['command_timeout_periods']
                                          * v['sample_period_s'] / v['real_time_factor'])
        ParameterValidator(self, CONVERTER_BRIDGE)
        self.order = StampOrder()
        self.status = None
        self.last_reported_ns = None
        self.last_cause = ''
        self.last_command_wall = None
        self.last_write_wall = time.monotonic()
        self.stopped = True
        self.keep_alive_count = 0
        self.applied_pub = self.create_publisher(AppliedHeating, 'heating/applied',
                                                 COMMAND_PUB_QOS)
        self._read_status()
        self._publish_idle()
        self.create_subscription(FrequencyCommand, 'heating/frequency', self._on_command,
                                 COMMAND_QOS)
        self.create_subscription(Temperature, 'pipe/temperature', self._on_sample,
                                 qos_profile_sensor_data)
        self.create_service(ResetTrip, '~/reset_fault', self._on_reset)
        self.diagnostics = DiagnosticsPublisher(self, self._status)
        self.create_timer(v['keep_alive_period_s'], self._keep_alive,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f'converter_bridge: {v["host"]}:{v["port"]} unit {unit}, profile '
            f'{self.profile.name}, f_max {v["f_max_hz"]:g} Hz, h {self.h_s:g} s')

    # --- the wire ---------------------------------------------------------------------
    def _write(self, writes):
        for name, words in writes:
            cause = self.link.write(self.profile.register(name).address, words)
            if cause:
                self._alarm(f'write {name}: {cause}')
                return False
        self.last_write_wall = time.monotonic()
        return True

    def _read_status(self):
        blocks = []
        for table, first, count, regs in self.plan:
            words, cause = self.link.read(table, first, count)
            blocks.append((first, words, cause, regs))
        self.status = parse_status(self.profile, blocks)
        raised = self.logic.on_status(self.status)
        if raised:
            self._alarm('; '.join(dict.fromkeys(raised)))
        return self.status

    def _alarm(self, text):
        """A cause: kept for the diagnostics, logged (a repeated one at most once a second)."""
        if text != self.last_cause:
            self.get_logger().warn(text, throttle_duration_sec=1.0)
        self.last_cause = text

    # --- callbacks --------------------------------------------------------------------
    def _on_command(self, msg):
        stamp = time_to_ns(msg.header.stamp)
        order = self.order.classify(stamp)
        if order in ('same', 'old'):
            return
        self.order.accept(stamp)
        self.last_command_wall = time.monotonic()
        f = 0.0 if msg.watchdog else msg.frequency_hz
        if self._write(self.logic.on_command(stamp, f, self.status)):
            self.stopped = False
        if self.logic.alarms and self.logic.alarms[-1] != self.last_cause \
                and self.logic.last_clamped:
            self._alarm(self.logic.alarms[-1])
        self.diagnostics.update()

    def _on_sample(self, msg):
        stamp = time_to_ns(msg.header.stamp)
        self._read_status()
        if self.status.ok:
            self.last_cause = ''
        rep = interval_report(self.logic, self.status, stamp - self.h_ns)
        if rep is None or rep.stamp_ns < 0:
            self.diagnostics.update()
            return
        last = self.last_reported_ns
        if last is not None and last < rep.stamp_ns - self.h_ns:
            # the intervals the link lost: what the drive shows now says how they went
            missed = range(last + self.h_ns, rep.stamp_ns, self.h_ns)
            for gap in gap_reports(self.logic, self.status, list(missed)[-64:]):
                self._publish_report(gap)
        self._publish_report(rep)
        self.diagnostics.update()

    def _publish_report(self, rep):
        m = AppliedHeating()
        m.header.stamp = ns_to_time(rep.stamp_ns)
        m.header.frame_id = 'pipe'
        m.step = rep.stamp_ns // self.h_ns if self.h_ns else 0
        m.sample_period_s = float(self.h_s)
        m.frequency_hz = float(rep.frequency_hz)
        m.power_w = float(rep.power_w)
        m.commanded_frequency_hz = float(rep.commanded_frequency_hz)
        m.command_stamp_ns = rep.command_stamp_ns
        m.command_received = rep.command_received
        m.limited = rep.limited
        m.watchdog = rep.watchdog
        self.applied_pub.publish(m)
        self.last_reported_ns = rep.stamp_ns

    def _publish_idle(self):
        m = AppliedHeating()
        m.header.stamp = self.get_clock().now().to_msg()
        m.header.frame_id = 'pipe'
        p = self.status.power_w if self.status is not None else math.nan
        m.power_w = float(p) if math.isfinite(p) else 0.0
        m.frequency_hz = float(self.status.frequency_hz) if math.isfinite(
            self.status.frequency_hz) else 0.0
        m.commanded_frequency_hz = math.nan
        self.applied_pub.publish(m)

    def _keep_alive(self):
        now = time.monotonic()
        if (not self.stopped and self.last_command_wall is not None
                and now - self.last_command_wall > self.command_timeout_wall_s):
            self.get_logger().warn('no frequency command for '
                                   f'{self.command_timeout_wall_s:g} s (wall): drive stopped')
            self.stopped = self._write(self.logic.stop())
            return
        if now - self.last_write_wall >= 0.9 * self.keep_alive_s:
            self.keep_alive_count += 1
            w = self.logic.keep_alive(self.keep_alive_count)
            if w is not None:
                self._write([w])

    def _on_reset(self, request, response):
        status = self._read_status()
        ok, message, writes = self.logic.reset_fault(status)
        if writes and not self._write(writes):
            ok, message = False, f'reset not written: {self.last_cause}'
        self.get_logger().info(f'reset_fault ({request.reason or "no reason given"}): {message}')
        response.success, response.message = bool(ok), message
        self.diagnostics.update()
        return response

    def _status(self):
        s, circuit = self.status, self.diagnostics.circuit
        if not self.link.up:
            level, message = ERROR, f'link down: {self.link.stats.last_error or "not connected"}'
        elif self.logic.fault_latched:
            level, message = ERROR, self.logic.fault_text
        elif s is None or s.running is None:
            level, message = STALE, 'drive status not read'
        elif self.last_cause:
            level, message = WARN, self.last_cause
        else:
            level, message = OK, (f'running {s.frequency_hz:.1f} Hz, {s.power_w:.0f} W'
                                  if s.running else 'drive ready, not running')
        values = link_values(self.link) + (
            ('ready', str(bool(s and s.ready)).lower()),
            ('running', str(bool(s and s.running)).lower()),
            ('fault', str(bool(self.logic.fault_latched)).lower()),
            ('fault_text', self.logic.fault_text or 'none'),
            ('frequency_hz', f'{s.frequency_hz:.4g}' if s else 'nan'),
            ('power_w', f'{s.power_w:.6g}' if s else 'nan'),
            ('earth_leakage_ma', f'{s.earth_leakage_ma:.4g}' if s else 'nan'),
            ('reference_hz', f'{self.logic.last_reference_hz:.4g}'))
        return Status(level, status_name(self.get_name(), circuit), message, circuit, values)

    def stop(self):
        if not self.stopped:
            self._write(self.logic.stop())
        self.link.close()


def main(args=None):
    return run_node(ConverterBridge, args, name='converter_bridge')


if __name__ == '__main__':
    raise SystemExit(main())
