"""``temperature_bridge``: the temperature input module over Modbus TCP, a thin shell
over :mod:`skintrace_field.voting` and :class:`skintrace_field.link.ModbusLink`.

Every sample period (a wall timer of period h / R) it reads the inputs' registers
and their status register in one request per table, votes, and publishes
``/pipe/temperature`` (sensor_msgs/Temperature, sensor-data QoS) stamped t_k =
t_0 + k h: NaN when no input is valid (the controller's sensor-failure rule then
acts). With ``publish_clock`` it first publishes ``/clock`` = t_k (t_0 = 0): the
circuit's sim time at the factor R. ``/diagnostics``: link, inputs, alarms and
the link's counters. ``paused`` holds the first sample; ``duration_s`` ends the
node with exit code 0; ``min_temperature_subscribers`` holds it until its readers
have matched.
"""

import math

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rclpy.task import Future
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Temperature
from skintrace_infra.diagnostics import ERROR, OK, WARN, Status, status_name
from skintrace_infra.diagnostics_ros import DiagnosticsPublisher
from skintrace_infra.node_main import run_node
from skintrace_infra.params import ParameterValidator, declare_all
from skintrace_infra.qos import CLOCK_QOS
from skintrace_infra.stamps import ns_to_time

from .field_params import TEMPERATURE_BRIDGE
from .link import ModbusLink
from .profile import load_profile
from .voting import read_inputs, vote


def link_values(link):
    """The link's counters as diagnostic key-values."""
    s = link.stats
    p50, p99 = s.percentile_ms(50), s.percentile_ms(99)
    return (('link', 'up' if link.up else 'down'), ('requests', str(s.requests)),
            ('errors', str(s.errors)), ('reconnects', str(s.reconnects)),
            ('round_trip_p50_ms', 'nan' if p50 is None else f'{p50:.3f}'),
            ('round_trip_p99_ms', 'nan' if p99 is None else f'{p99:.3f}'),
            ('last_error', s.last_error or 'none'))


class TemperatureBridge(Node):
    """See the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('temperature_bridge', **kwargs)
        v = declare_all(self, TEMPERATURE_BRIDGE)
        self.profile = load_profile(v['profile'])
        regs = self.profile.temperature_inputs()
        if v['inputs'] > len(regs):
            raise ValueError(f'inputs {v["inputs"]}: profile {self.profile.name} has '
                             f'{len(regs)} temperature input(s)')
        self.regs = regs[:v['inputs']]
        self.voting, self.band_k = v['voting'], v['disagreement_band_k']
        self.h_ns = int(round(v['sample_period_s'] * 1e9))
        self.duration_ns = int(round(v['duration_s'] * 1e9))
        self.paused = v['paused']
        self.min_subs = v['min_temperature_subscribers']
        unit = self.profile.unit_id if v['unit_id'] < 0 else v['unit_id']
        self.link = ModbusLink(v['host'], v['port'], unit, v['timeout_s'], v['backoff_min_s'],
                               v['backoff_max_s'])
        status = self.profile.register('temperature_status')
        wanted = self.regs + ([status] if status is not None else [])
        self.plan = {}
        for r in wanted:
            self.plan.setdefault(r.table, []).append(r)
        ParameterValidator(self, TEMPERATURE_BRIDGE, apply=self._apply)
        self.clock_pub = (self.create_publisher(ClockMsg, '/clock', CLOCK_QOS)
                          if v['publish_clock'] else None)
        self.pub = self.create_publisher(Temperature, 'pipe/temperature', qos_profile_sensor_data)
        self.k = 0
        self.t0_ns = None
        self.last_vote = None
        self.done = Future()
        self.exit_code = 0
        self.diagnostics = DiagnosticsPublisher(self, self._status)
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.timer = self.create_timer(v['sample_period_s'] / v['real_time_factor'], self._tick,
                                       clock=wall)
        self.get_logger().info(
            f'temperature_bridge: {v["host"]}:{v["port"]} unit {unit}, profile '
            f'{self.profile.name}, {len(self.regs)} input(s) ({self.voting}), h '
            f'{v["sample_period_s"]:g} s, R {v["real_time_factor"]:g}')

    def _apply(self, changes):
        if 'paused' in changes:
            self.paused = bool(changes['paused'])
        if 'min_temperature_subscribers' in changes:
            self.min_subs = int(changes['min_temperature_subscribers'])
        if 'disagreement_band_k' in changes:
            self.band_k = float(changes['disagreement_band_k'])

    def _read(self):
        blocks = {}
        for table, regs in self.plan.items():
            first = min(r.address for r in regs)
            count = max(r.address + r.words for r in regs) - first
            words, cause = self.link.read(table, first, count)
            if words is None:
                blocks['_error'] = cause
                continue
            for r in regs:
                blocks[r.name] = words[r.address - first:r.address - first + r.words]
        return blocks

    def _tick(self):
        if self.paused or self.done.done():
            return
        if self.t0_ns is None and self.pub.get_subscription_count() < self.min_subs:
            return   # the first sample waits for its readers
        if self.t0_ns is None:
            self.t0_ns = 0 if self.clock_pub is not None else self.get_clock().now().nanoseconds
        stamp_ns = self.t0_ns + self.k * self.h_ns
        if self.duration_ns and self.k * self.h_ns >= self.duration_ns:
            self.get_logger().info(f'duration reached after {self.k} samples')
            self.done.set_result(True)
            return
        if self.clock_pub is not None:
            self.clock_pub.publish(ClockMsg(clock=ns_to_time(stamp_ns)))
        readings = read_inputs(self.profile, self._read())
        self.last_vote = vote(readings[:len(self.regs)], self.voting, self.band_k)
        msg = Temperature()
        msg.header.stamp = ns_to_time(stamp_ns)
        msg.header.frame_id = 'pipe'
        msg.temperature = float(self.last_vote.value_c)
        msg.variance = 0.0
        self.pub.publish(msg)
        self.k += 1
        if self.last_vote.alarms:
            self.get_logger().warn('; '.join(self.last_vote.alarms),
                                   throttle_duration_sec=5.0)
        self.diagnostics.update()

    def _status(self):
        v = self.last_vote
        circuit = self.diagnostics.circuit
        if v is None:
            level, message = WARN, 'no sample yet' + (' (paused)' if self.paused else '')
        elif math.isnan(v.value_c):
            level, message = ERROR, 'no valid temperature: ' + '; '.join(v.alarms)
        elif v.alarms:
            level, message = WARN, '; '.join(v.alarms)
        else:
            level, message = OK, f'{v.value_c:.2f} degC from {len(v.used)} input(s)'
        values = link_values(self.link) + (
            ('temperature_c', 'nan' if v is None else f'{v.value_c:.4g}'),
            ('inputs_used', '' if v is None else ','.join(str(i + 1) for i in v.used)),
            ('disagreement', 'true' if v is not None and v.disagreement else 'false'),
            ('samples', str(self.k)))
        return Status(level, status_name(self.get_name(), circuit), message, circuit, values)

    def stop(self):
        self.link.close()


def main(args=None):
    return run_node(TemperatureBridge, args, name='temperature_bridge')


if __name__ == '__main__':
    raise SystemExit(main())
