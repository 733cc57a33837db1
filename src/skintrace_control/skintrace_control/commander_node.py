"""``frequency_commander``: power request -> supply frequency, a thin shell over
:class:`skintrace_control.commander.FrequencyCommander`.

Subscribes ``/heating/power`` (HeatingPower, reliable); publishes
``/heating/frequency`` (FrequencyCommand, reliable) with the stamp of the
request, so the plant knows which sample it belongs to. A repeated request
(same stamp) gets the cached command (the slew state is not stepped twice).

Watchdog: a timer on the node's clock (sim time under ``use_sim_time``) with the
period ``watchdog_periods`` x h, restarted by every request (the classic
retriggerable watchdog: while requests come it never fires, so it costs no
callback per sample). When it fires, the newest request is that old: the node
commands 0 Hz (bypassing the slew limit), sets the ``watchdog`` flag and logs
it; the next request resumes normal operation. In lockstep the plant holds sim
time while it waits, so the watchdog acts in real-time mode (and whenever the
clock keeps running).

Restart: the commander subscribes ``/heating/applied`` (the converter's report
of what it applies); its slew limit starts from the frequency the converter
reported last, not from 0 Hz, when its first request comes (a commander
restarted beside a running converter does not step the frequency). It reports
on ``/diagnostics`` (watchdog, limited commands).
"""

import math

from rclpy.node import Node
from skintrace_msgs.msg import AppliedHeating, FrequencyCommand, HeatingPower
from skintrace_plant.nonlinearity import QuadraticPower
from skintrace_plant.presets import get_preset
from skintrace_infra.node_main import run_node
from skintrace_infra.params import ParameterValidator, declare_all
from skintrace_infra.qos import COMMAND_PUB_QOS, LATEST_QOS
from skintrace_infra.stamps import StampOrder, ns_to_time, time_to_ns
from skintrace_infra.diagnostics import commander_status
from skintrace_infra.diagnostics_ros import DiagnosticsPublisher

from .commander import FrequencyCommander
from .commander_params import FREQUENCY_COMMANDER


class FrequencyCommanderNode(Node):
    """See the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('frequency_commander', **kwargs)
        v = declare_all(self, FREQUENCY_COMMANDER)
        preset, k0, f_max = v['plant_preset'], v['k0_w_per_hz2'], v['f_max_hz']
        self.h, inverse, slew = v['sample_period_s'], v['inverse'], v['slew_rate_hz_per_s']
        self.watchdog_periods = v['watchdog_periods']
        nl = (QuadraticPower(k0, f_max) if k0 > 0 else get_preset(preset).nonlinearity(f_max))
        self.commander = FrequencyCommander(nl, slew or None, self.h, inverse=inverse)
        ParameterValidator(self, FREQUENCY_COMMANDER, apply=self._apply)
        self.pub = self.create_publisher(FrequencyCommand, 'heating/frequency', COMMAND_PUB_QOS)
        self.create_subscription(HeatingPower, 'heating/power', self._on_power, LATEST_QOS)
        self.last_stamp_ns = None
        self.order = StampOrder()     # the requests' stamps (time going back: followed)
        self.last_key = None
        self.last_cmd = None
        self.last_request_clock_ns = None
        self.tripped = False
        self.converter_frequency_hz = None   # newest frequency the converter reported
        self.create_subscription(AppliedHeating, 'heating/applied', self._on_applied, LATEST_QOS)
        self.diagnostics = DiagnosticsPublisher(self, self._diagnostic_status)
        self.timer = self.create_timer(self._watchdog_period_s(), self._watchdog)
        self.get_logger().info(f'frequency_commander: {nl.describe()}, inverse {inverse}, '
                               f'slew {slew:g} Hz/s, watchdog {self.watchdog_periods} periods')

    def _apply(self, changes):
        if 'slew_rate_hz_per_s' in changes:
            s = float(changes['slew_rate_hz_per_s'])
            f_now = self.commander.frequency_hz
            old = self.commander
            self.commander = FrequencyCommander(old.nonlinearity, s or None, old.sample_period_s,
                                                inverse=old.inverse)
            self.commander.reset(f_now)
        if 'watchdog_periods' in changes:
            self.watchdog_periods = float(changes['watchdog_periods'])
            self.timer.timer_period_ns = int(round(self._watchdog_period_s() * 1e9))
            self.timer.reset()

    def _watchdog_period_s(self):
        return self.watchdog_periods * self.h

    def _on_applied(self, msg):
        f = msg.frequency_hz
        if math.isfinite(f) and 0.0 <= f <= self.commander.f_max_hz:
            self.converter_frequency_hz = float(f)

    def _diagnostic_status(self):
        c = self.last_cmd
        stamp = (c.header.stamp.sec + c.header.stamp.nanosec * 1e-9) if c is not None else float('nan')
        return commander_status(
            self.get_name(), self.diagnostics.circuit, started=self.last_cmd is not None,
            watchdog=self.tripped, frequency_hz=c.frequency_hz if c is not None else float('nan'),
            requested_power_w=c.requested_power_w if c is not None else float('nan'),
            expected_power_w=c.expected_power_w if c is not None else float('nan'),
            limited=bool(c.limited) if c is not None else False,
            mode=self.last_key[1] if self.last_key is not None else '', stamp_s=stamp)

    def _on_power(self, msg):
        stamp = time_to_ns(msg.header.stamp)
        key = (stamp, msg.mode, msg.power_w)
        order = self.order.classify(stamp)
        if self.last_stamp_ns is not None:
            if key == self.last_key and self.last_cmd is not None:
                self.pub.publish(self.last_cmd)   # the same request again: same answer
                return
            if order == 'old':
                return
            if order == 'back':    # the loop's time started over (its converter restarted)
                self.get_logger().warn(
                    f'power requests went back in time from t = {self.last_stamp_ns * 1e-9:g} s '
                    f'to t = {stamp * 1e-9:g} s: following them')
        self.order.accept(stamp)
        if self.last_cmd is None and self.converter_frequency_hz is not None:
            # first request since start: slew from what the converter applies
            self.commander.reset(self.converter_frequency_hz)
        if msg.mode in ('tripped', 'safe_zero'):
            out = self.commander.zero()   # heater off at once, not along the slew ramp
        else:
            out = self.commander.command(msg.power_w)   # never raises; NaN -> 0 Hz, flagged
        cmd = FrequencyCommand()
        cmd.header = msg.header
        cmd.frequency_hz = float(out.frequency_hz)
        cmd.expected_power_w = float(out.expected_power_w)
        cmd.requested_power_w = float(msg.power_w) if math.isfinite(msg.power_w) else float('nan')
        cmd.limited = bool(out.limited)
        cmd.watchdog = False
        if self.tripped:
            self.get_logger().info('power requests are back; watchdog cleared')
            self.tripped = False
        self.last_stamp_ns = stamp
        self.last_key = key
        self.last_cmd = cmd
        self.last_request_clock_ns = self.get_clock().now().nanoseconds
        self.pub.publish(cmd)
        self.timer.reset()   # retrigger the watchdog
        self.diagnostics.update()

    def _watchdog(self):
        if self.last_request_clock_ns is None or self.tripped:
            return
        now = self.get_clock().now().nanoseconds
        # the timer restarts with each request, so it fires once the newest request is
        # watchdog_periods old; the check guards against a clock that jumped back
        if now - self.last_request_clock_ns >= self._watchdog_period_s() * 1e9 * (1 - 1e-9):
            out = self.commander.zero()
            cmd = FrequencyCommand()
            cmd.header.stamp = ns_to_time(now)
            cmd.frequency_hz = out.frequency_hz
            cmd.expected_power_w = out.expected_power_w
            cmd.requested_power_w = 0.0
            cmd.limited = True
            cmd.watchdog = True
            self.tripped = True
            self.pub.publish(cmd)
            self.diagnostics.update()
            self.get_logger().warn(f'no power request for {self.watchdog_periods:g} sample periods: '
                                   f'frequency set to 0 Hz')


def main(args=None):
    return run_node(FrequencyCommanderNode, args, name='frequency_commander')


if __name__ == '__main__':
    raise SystemExit(main())
