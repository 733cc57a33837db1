"""``ladrc_controller``: the heating controller as a ROS 2 node, I/O, QoS and timing
around the pure :class:`skintrace_control.controller_core.ControllerCore`.

Subscribes ``/pipe/temperature`` (sensor_msgs/Temperature, sensor-data QoS),
``/heating/applied`` (AppliedHeating: what the converter applied over each interval),
``/heating/frequency`` (FrequencyCommand: the commander's echo), ``/pipe/flow``
(FlowMeasurement, reported in the state) and ``limiter/state`` (LimiterState: the
independent limiter, shown in the state and on ``/diagnostics``; the controller has no
way to reset it or change its limit). The operating mode (parameter
``operating_mode``, a scenario's switches) sets the setpoint and the alarm limits of
each sample through the core's :class:`skintrace_control.operating_modes.ModeHook`, as
in ``simulate``. Publishes
``/heating/power`` (HeatingPower, reliable) once per sample, ``~/state``
(ControllerState: ``mode`` is the core's state, one of the message's MODE_*
constants) and ``/diagnostics``; serves ``~/reset_trip``.

Every message and timer becomes one event of the core, every action it returns a
publish, a log line or a timer change. The link's matched counts are read here (the
core asks for them with :attr:`ControllerCore.wants_counts`; the matched events of the
power publisher and of the two subscriptions send them too). Two timers: the wall timer,
armed for the one deadline the core names (cancelled while none is due: an idle
controller does not wake its executor), and the sim-time stale timer, restarted by every
valid sample (no callback per sample while data flows). The states, the transitions
and the rules are in ``docs/safety.md``; the parameters are built into the core by
:func:`skintrace_control.controller_setup.configure`.
"""

from dataclasses import fields, replace

from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Temperature
from skintrace_msgs.msg import (AppliedHeating, ControllerState, FlowMeasurement,
                                FrequencyCommand, HeatingPower, LimiterState)
from skintrace_msgs.srv import ResetTrip as ResetTripSrv
from skintrace_infra.diagnostics import controller_status
from skintrace_infra.diagnostics_ros import DiagnosticsPublisher
from skintrace_infra.event_log import log_here
from skintrace_infra.node_main import run_node
from skintrace_infra.params import ParameterValidator, declare_all
from skintrace_infra.qos import COMMAND_PUB_QOS, HISTORY_QOS, LATEST_QOS, STATE_QOS
from skintrace_infra.stamps import ns_to_time, time_to_ns

from . import controller_core as C
from .controller_params import LADRC_CONTROLLER
from .controller_setup import configure
from .converter_link import followed_command

_STATE_FIELDS = tuple(f.name for f in fields(C.StateSnapshot)
                      if f.name not in ('stamp_ns', 'frame_id'))


class HeatingController(Node):
    """See the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('ladrc_controller', **kwargs)
        setup = configure(lambda names, defaults=None, variant=None: declare_all(
            self, LADRC_CONTROLLER, names, defaults, variant))
        self.core = core = setup.core
        ParameterValidator(self, LADRC_CONTROLLER, apply=self._on_parameters, variant=setup.variant)
        self.wall = Clock(clock_type=ClockType.STEADY_TIME)
        # the link's three paths: a matched event on any of them re-reads the counts
        # (delivered at a peer's clean exit within ~160 ms, at a SIGKILL when the
        # participant's lease expires, ~20 s: BENCHMARKS.md)
        self.power_pub = self.create_publisher(
            HeatingPower, 'heating/power', COMMAND_PUB_QOS,
            event_callbacks=PublisherEventCallbacks(matched=self._on_matched))
        self.state_pub = self.create_publisher(ControllerState, '~/state', STATE_QOS)
        self.create_subscription(Temperature, 'pipe/temperature', self._on_temperature,
                                 qos_profile_sensor_data)
        self.freq_sub = self.create_subscription(
            FrequencyCommand, 'heating/frequency', self._on_frequency, LATEST_QOS,
            event_callbacks=SubscriptionEventCallbacks(matched=self._on_matched))
        self.applied_sub = self.create_subscription(
            AppliedHeating, 'heating/applied', self._on_applied, HISTORY_QOS,
            event_callbacks=SubscriptionEventCallbacks(matched=self._on_matched))
        self.create_subscription(FlowMeasurement, 'pipe/flow', lambda m: self._do(
            self.core.handle(C.FlowMeasured(m.velocity_m_s))), LATEST_QOS)
        self.create_subscription(LimiterState, 'limiter/state', lambda m: self._do(
            self.core.handle(C.LimiterObserved(time_to_ns(m.header.stamp), m.mode, m.cause,
                                               tuple(m.alarms), m.test))), LATEST_QOS)
        self.diagnostics = DiagnosticsPublisher(self, self._diagnostic_status)
        self.timer = self.create_timer(1.0, self._on_wall_deadline, clock=self.wall,
                                       autostart=False)
        self.stale_timer = self.create_timer(core.stale_period_ns * 1e-9, self._tick)
        self.create_service(ResetTripSrv, '~/reset_trip', self._on_reset_trip)
        self._reset_answer = None
        self.get_logger().info(f'ladrc_controller: {setup.describe}')
        self._on_matched(None)   # whatever matched before the callbacks were in place

    # --- the link's counts ----------------------------------------------------------------
    @property
    def link(self):
        return self.core.link

    @property
    def controller(self):
        return self.core.controller

    def _counts(self):
        matched = self.applied_sub.get_publisher_count()
        # the graph query (its cost grows with the whole graph) only when no converter is
        # matched; with one matched it cannot change the link's answer
        on_graph = self.count_publishers(self.applied_sub.topic_name) if matched == 0 else matched
        return C.LinkCounts(self.power_pub.get_subscription_count(), matched,
                            self.freq_sub.get_publisher_count(), on_graph)

    def _maybe_counts(self):
        return self._counts() if self.core.wants_counts else None

    def _wall_ns(self):
        return self.wall.now().nanoseconds

    # --- messages and timers -> events ---------------------------------------------------
    def _on_matched(self, info):
        self._do(self.core.handle(self._counts()))

    def _on_temperature(self, msg):
        try:
            stamp = time_to_ns(msg.header.stamp)
        except (TypeError, ValueError, OverflowError):
            return
        self._do(self.core.handle(C.Sample(stamp, msg.temperature, self._wall_ns(),
                                           msg.header.frame_id, self._maybe_counts())))

    def _on_frequency(self, msg):
        self._do(self.core.handle(C.CommanderEcho(time_to_ns(msg.header.stamp),
                                                  msg.expected_power_w, msg.requested_power_w)))

    def _on_applied(self, msg):
        try:
            stamp = time_to_ns(msg.header.stamp)
        except (TypeError, ValueError, OverflowError):
            return
        self._do(self.core.handle(C.ConverterReport(
            stamp, msg.power_w, msg.frequency_hz, msg.sample_period_s, msg.watchdog,
            msg.command_received, msg.limited,
            int(msg.command_stamp_ns) if msg.command_received else None, self._wall_ns(),
            self._maybe_counts(), enabled=followed_command(msg))))

    def _on_wall_deadline(self):
        self._do(self.core.handle(C.WallDeadline(self._wall_ns(),
                                                 self.get_clock().now().nanoseconds)))

    def _tick(self):
        self._do(self.core.handle(C.SimTick(self.get_clock().now().nanoseconds)))

    def _on_parameters(self, changes):
        self._do(self.core.handle(C.ParameterChange(dict(changes))))   # ValueError: rejected

    def _on_reset_trip(self, request, response):
        self._do(self.core.handle(C.ResetTrip(request.reason)))
        response.success, response.message = self._reset_answer
        return response

    # --- actions -> publishes, logs, timers ----------------------------------------------
    def _do(self, actions):
        for a in actions:
            if isinstance(a, C.PublishPower):
                self.power_pub.publish(self._power_msg(a))
            elif isinstance(a, C.PublishState):
                self.state_pub.publish(self._state_msg(a.snapshot))
                self.diagnostics.update()
            elif isinstance(a, C.Log):
                self._log(a)
            elif isinstance(a, C.ArmWallTimer):
                self._arm(a.due_wall_ns)
            elif isinstance(a, C.RestartStaleTimer):
                if a.period_ns is not None:
                    self.stale_timer.timer_period_ns = a.period_ns
                self.stale_timer.reset()
            elif isinstance(a, C.TripResetAnswer):
                self._reset_answer = (a.ok, a.message)

    def _log(self, a):
        log = self.get_logger()
        if a.throttle_s > 0:
            getattr(log, 'warning' if a.level == 'warn' else a.level)(
                a.message, throttle_duration_sec=a.throttle_s)
        else:
            # unthrottled events through log_here (rclpy's own call costs 1-2 ms in
            # finding its caller, in the callback that answers the sample)
            log_here(log, a.level, a.message)

    def _arm(self, due_ns):
        if due_ns is None:
            self.timer.cancel()
            return
        # a deadline already past fires at the next wait (1 us: a period of 0 is refused)
        self.timer.timer_period_ns = max(due_ns - self._wall_ns(), 1000)
        self.timer.reset()

    @staticmethod
    def _power_msg(a):
        hp = HeatingPower()
        hp.header.stamp = ns_to_time(a.stamp_ns)
        hp.header.frame_id = a.frame_id
        hp.power_w = a.power_w
        hp.unlimited_power_w = a.unlimited_power_w
        hp.limited = a.limited
        hp.mode = a.mode
        return hp

    @staticmethod
    def _state_msg(snap):
        st = ControllerState()
        st.header.stamp = ns_to_time(snap.stamp_ns)
        st.header.frame_id = snap.frame_id
        for name in _STATE_FIELDS:
            value = getattr(snap, name)
            setattr(st, name, list(value) if isinstance(value, tuple) else value)
        return st

    def _diagnostic_status(self):
        status = controller_status(self.get_name(), self.diagnostics.circuit,
                                   **self.core.status_fields())
        return replace(status, values=tuple(status.values) + tuple(self.core.status_values()))


def main(args=None):
    return run_node(HeatingController, args, name='ladrc_controller')


if __name__ == '__main__':
    raise SystemExit(main())
