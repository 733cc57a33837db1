"""``ladrc_controller``: the heating controller as a ROS 2 node, a thin shell over
the pure controllers built by :func:`skintrace_control.closed_loop.build`.

Subscribes ``/pipe/temperature`` (sensor_msgs/Temperature, sensor-data QoS),
``/heating/applied`` (AppliedHeating: what the converter really applied over
each interval, the observer's input) and ``/heating/frequency``
(FrequencyCommand: the commander's echo, the observer's input only where no
converter reports). Publishes ``/heating/power`` (HeatingPower, reliable) once
per sample, ``~/state`` (ControllerState) and ``/diagnostics``.

Start/restart protocol (:class:`skintrace_control.converter_link.ConverterLink`):
no sample is acted on before the path to the converter is matched both ways
(mode ``wait_link`` in ControllerState, ``link_ready`` false); every start and
restart (first sample, return from a sensor failure or a trip, link regained)
initialises the observer from the power the converter reported applied
(``converter_feedback`` parameter: 'auto', 'converter', 'commander').

Per sample k the node does what :func:`skintrace_control.closed_loop.simulate`
does: ``update(y_k, r)``, publish, and when the FrequencyCommand stamped t_k
comes back, ``set_applied_power(expected_power_w)``. A temperature sample k+1
that overtakes that command waits for it (at most ``applied_power_timeout_s`` of
wall time; then the request is taken as applied and a warning logged), so the
observer sees the same inputs in the same order as in-process, whatever the
delivery order between topics. A repeated sample (same stamp) is answered with
the cached request; an older one is ignored.
"""

from collections import deque
from dataclasses import replace
import math

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Temperature
from skintrace_msgs.msg import AppliedHeating, ControllerState, FrequencyCommand, HeatingPower
from skintrace_msgs.srv import ResetTrip
from skintrace_infra.node_main import run_node
from skintrace_infra.params import ParameterValidator, declare, declare_all
from skintrace_infra.qos import COMMAND_PUB_QOS, LATEST_QOS, STATE_QOS
from skintrace_infra.stamps import time_to_ns
from skintrace_infra.diagnostics import controller_status
from skintrace_infra.diagnostics_ros import DiagnosticsPublisher
from skintrace_plant.simulator import PlantConfig

from .closed_loop import build
from .converter_link import ConverterLink
from .controller_params import LADRC_CONTROLLER, LADRC_TUNABLE, LIMITS, PID_TUNABLE
from .ladrc import Ladrc
from .pid import Pid
from .supervision import SupervisionConfig, Supervisor


class HeatingController(Node):
    """See the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('ladrc_controller', **kwargs)
        P = LADRC_CONTROLLER
        v = declare_all(self, P, ('controller_type', 'tuning', 'plant_preset', 'sample_period_s',
                                  'f_max_hz', 'setpoint_c', 'applied_power_timeout_s'))
        self.kind, tuning, h = v['controller_type'], v['tuning'], v['sample_period_s']
        self.setpoint_c = v['setpoint_c']
        self.applied_timeout_s = v['applied_power_timeout_s']

        self.link = ConverterLink(declare(self, P, 'converter_feedback'))
        self.trip_cause = ''
        self.trip_temperature_c = float('nan')
        self.last_state = None
        self.wait_reported_stamp = None
        ctl, _ = build(self.kind, tuning, PlantConfig(preset=v['plant_preset'],
                                                      sample_period_s=h, f_max_hz=v['f_max_hz']))
        base = ctl.config
        self.h = h
        self.is_ladrc = isinstance(ctl, Ladrc)
        self.variant = 'ladrc' if self.is_ladrc else 'pid'   # the schema's variant
        derived = {n: getattr(base, n) for n in P.names(self.variant)
                   if P.spec(n, self.variant).default is None}
        derived['ramp_limit_w_per_s'] = derived['ramp_limit_w_per_s'] or 0.0
        if self.is_ladrc:
            structural = declare_all(self, P, ('order', 'dead_time_handling', 'delay_samples'),
                                     derived, self.variant)
            changed = {k: v for k, v in structural.items() if v != getattr(base, k)}
            if changed:
                model = base.model
                if structural['dead_time_handling'] == 'smith' and model is None:
                    raise ValueError("dead_time_handling 'smith' needs a design model")
                base = replace(base, **changed, model=model)
            tunable = LADRC_TUNABLE
        else:
            tunable = PID_TUNABLE
        vals = declare_all(self, P, tunable + LIMITS, derived, self.variant)
        self._tunable = tunable + LIMITS
        overrides = self._to_config(vals)
        overrides = {k: v for k, v in overrides.items() if getattr(base, k) != v}
        cfg = replace(base, **overrides) if overrides else base
        self.controller = (Ladrc if self.is_ladrc else Pid)(cfg)

        sup = declare_all(self, P, ('valid_min_c', 'valid_max_c', 'stale_periods', 'low_alarm_c',
                                    'high_alarm_c', 'alarm_hysteresis_c', 'trip_c', 'safe_mode',
                                    'recovery_samples'))
        sup['hysteresis_c'] = sup.pop('alarm_hysteresis_c')
        self.supervisor = Supervisor(SupervisionConfig(sample_period_s=h, **sup))
        self.stale_wall_s = declare(self, P, 'stale_wall_s')
        self.last_sample_wall_ns = None
        self.wall_stale_reported_ns = None
        self.stale_failure = False   # the last sensor failure was stale data
        self.last_good_power_w = 0.0
        self.applied_power_w = 0.0
        self.started = False         # the controller has been initialised once
        self.first_acted_ns = None   # stamp of the first sample it acted on
        self.updated_last = False   # did the last answered sample update the controller?
        ParameterValidator(self, P, cross_check=self._cross_check, apply=self._apply,
                           variant=self.variant)
        self.wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.power_pub = self.create_publisher(HeatingPower, 'heating/power', COMMAND_PUB_QOS)
        self.state_pub = self.create_publisher(ControllerState, '~/state', STATE_QOS)
        self.create_subscription(Temperature, 'pipe/temperature', self._on_temperature,
                                 qos_profile_sensor_data)
        self.freq_sub = self.create_subscription(FrequencyCommand, 'heating/frequency',
                                                 self._on_frequency, LATEST_QOS)
        self.applied_sub = self.create_subscription(AppliedHeating, 'heating/applied',
                                                    self._on_applied, LATEST_QOS)
        self.restart_pending = False   # the link was lost: restart from the converter's power
        self.diagnostics = DiagnosticsPublisher(self, self._diagnostic_status)
        self.last_stamp_ns = None      # stamp of the last processed sample
        self.last_power = None         # its HeatingPower (re-sent for a repeated sample)
        self.awaiting_applied = None   # stamp whose applied power has not come back yet
        self.buffered = deque()        # (stamp_ns, msg, wall_ns) samples waiting for that
        self.timer = self.create_timer(0.05, self._check_timeout, clock=self.wall)
        # stale-data detection on the node clock (sim time under use_sim_time): a
        # retriggerable timer, restarted by every valid sample, so it costs no callback
        # per sample while data flows; it fires h/2 after a sample would have been stale
        # (the detection delay of an h/2 poll), then polls every h/2 until data is back
        self.stale_period_ns = self.supervisor.config.stale_after_ns + int(h * 1e9) // 2
        self.stale_timer = self.create_timer(self.stale_period_ns * 1e-9, self._tick)
        self.stale_polling = False
        self.create_service(ResetTrip, '~/reset_trip', self._on_reset_trip)
        self.get_logger().info(f'ladrc_controller: {self.kind} ({cfg.name or tuning}), '
                               f'setpoint {self.setpoint_c:g} C, {cfg.describe()}')

    # --- parameters ----------------------------------------------------------------
    @staticmethod
    def _to_config(vals):
        out = dict(vals)
        if 'ramp_limit_w_per_s' in out:
            out['ramp_limit_w_per_s'] = out['ramp_limit_w_per_s'] or None
        return out

    def _cross_check(self, cand):
        if cand['power_max_w'] <= cand['power_min_w']:
            return (f"power_max_w ({cand['power_max_w']:g} W) must be greater than "
                    f"power_min_w ({cand['power_min_w']:g} W)")
        return None

    def _apply(self, changes):
        tune = self._to_config({k: v for k, v in changes.items() if k in self._tunable})
        if tune:
            self.controller.retune(**{k: (float(v) if v is not None else None)
                                      for k, v in tune.items()})   # ValueError -> rejected
        if 'setpoint_c' in changes:
            self.setpoint_c = float(changes['setpoint_c'])
        if 'applied_power_timeout_s' in changes:
            self.applied_timeout_s = float(changes['applied_power_timeout_s'])
        if 'stale_wall_s' in changes:
            self.stale_wall_s = float(changes['stale_wall_s'])

    # --- data path ---------------------------------------------------------------------
    def _on_frequency(self, msg):
        stamp = time_to_ns(msg.header.stamp)
        self.link.on_echo(stamp, msg.expected_power_w)   # a watchdog notice too: 0 W now
        if msg.watchdog:
            return          # not the echo of a request
        if not self.link.using_converter:
            self._resolve_applied(stamp)

    def _on_applied(self, msg):
        """The converter's report of what it applied over the interval at its stamp."""
        try:
            stamp = time_to_ns(msg.header.stamp)
        except (TypeError, ValueError, OverflowError):
            return
        rep = self.link.on_report(stamp, msg.power_w, msg.frequency_hz, msg.sample_period_s,
                                  msg.watchdog, msg.command_received)
        if rep is None:
            self.get_logger().warn(f'ignoring converter report at {stamp * 1e-9:g} s: power '
                                   f'{msg.power_w!r} W', throttle_duration_sec=5.0)
            return
        if not self.link.ready:
            self._update_link()
        if self.link.using_converter:
            self._resolve_applied(stamp)

    def _resolve_applied(self, stamp):
        """The applied power of the awaited sample has come (from the source in use)."""
        if self.awaiting_applied is None or stamp != self.awaiting_applied:
            return
        p = self.link.applied_w(stamp)
        if p is None:
            return
        self.applied_power_w = p
        if self.updated_last:
            self.controller.set_applied_power(p)
        self.awaiting_applied = None
        self._process_buffered()

    def _update_link(self):
        """Matched counts -> the link's state; log its edges."""
        edge = self.link.set_matched(
            self.power_pub.get_subscription_count(), self.applied_sub.get_publisher_count(),
            self.freq_sub.get_publisher_count(), self.count_publishers(self.applied_sub.topic_name))
        if edge == 'ready':
            src = 'the converter (heating/applied)' if self.link.using_converter else \
                "the commander's echo (no converter reports)"
            self.get_logger().info(f'link to the converter matched both ways; applied power '
                                   f'from {src}, restart power {self.link.restart_power_w():g} W')
        elif edge == 'lost':
            self.restart_pending = True
            self.get_logger().warn(f'link to the converter lost ({self.link.why_waiting()}); '
                                   'samples wait (mode wait_link)')
        return edge

    def _process_buffered(self):
        """Process waiting samples in order while no applied power is outstanding."""
        while self.buffered and self.awaiting_applied is None:
            _, tmsg, _ = self.buffered.popleft()
            self._process(tmsg)

    def _check_timeout(self):
        self._update_link()
        self._check_wall_stale()
        if not self.buffered or self.awaiting_applied is None:
            return
        waited = (self.wall.now().nanoseconds - self.buffered[0][2]) * 1e-9
        if waited >= self.applied_timeout_s:
            if self.link.using_converter and self.link.newest is not None:
                # not a guess: the newest power the converter said it applies
                p = self.link.converter_power_w
                what = f'the converter\'s newest report ({p:g} W)'
                self.applied_power_w = p
                if self.updated_last:
                    self.controller.set_applied_power(p)
            else:
                what = 'the requested power'
            self.get_logger().warn(
                f'no applied power for t = {self.awaiting_applied * 1e-9:g} s within '
                f'{self.applied_timeout_s:g} s; taking {what} as applied',
                throttle_duration_sec=10.0)
            self.awaiting_applied = None
            self._process_buffered()

    def _on_temperature(self, msg):
        try:
            stamp = time_to_ns(msg.header.stamp)
        except (TypeError, ValueError, OverflowError):
            return
        self.last_sample_wall_ns = self.wall.now().nanoseconds
        self.wall_stale_reported_ns = None
        if self.last_stamp_ns is not None:
            if stamp == self.last_stamp_ns:
                self.power_pub.publish(self.last_power)   # repeated sample: same answer
                return
            if stamp < self.last_stamp_ns:
                return                                    # out of order: ignored
        if self.buffered and stamp <= self.buffered[-1][0]:
            return                                        # repeated while waiting
        if not self.link.ready:
            self._update_link()
            if not self.link.ready:
                self._wait_link(msg)
                return
        if self.awaiting_applied is not None:
            if self.applied_timeout_s > 0:
                self.buffered.append((stamp, msg, self.wall.now().nanoseconds))
                return
            self.awaiting_applied = None
        self._process(msg)

    def _process(self, msg):
        stamp = time_to_ns(msg.header.stamp)
        verdict = self.supervisor.check_sample(stamp, msg.temperature)
        if verdict.kind in ('duplicate', 'out_of_order'):
            return
        if verdict.use_measurement:
            self._retrigger_stale_timer()
        if verdict.message:
            self.get_logger().warn(verdict.message, throttle_duration_sec=5.0)
        self._note_trip(verdict)
        out = None
        if verdict.use_measurement and self.supervisor.mode == 'run':
            restart = (self.link.take_restart(self.first_acted_ns)
                       if self.link.using_converter and self.started else False)
            if verdict.reinit or self.restart_pending or restart or not self.started:
                # every start and restart from what the converter reports it applies
                # (its watchdog may have taken the heater to 0 Hz meanwhile)
                applied = self.link.restart_power_w()
                if self.stale_failure and not self.link.using_converter:
                    applied = 0.0   # no report: the far side's watchdog has acted
                self.applied_power_w = applied
                if self.started:   # bumpless: the first request equals the applied power
                    self.controller.reset(verdict.measurement_c, applied,
                                          setpoint_c=self.setpoint_c)
                else:              # first start: as closed_loop.simulate does
                    self.controller.reset(verdict.measurement_c, applied)
                if not self.started:
                    self.first_acted_ns = stamp
                    self.link.take_restart()   # the history before this start: not a restart
                self.started = True
                self.restart_pending = False
                self.stale_failure = False
            out = self.controller.update(verdict.measurement_c, self.setpoint_c)
            requested = out.power_w
        else:
            requested = self.last_good_power_w
        power, mode = self.supervisor.power_override(requested, self.last_good_power_w)
        if mode == 'run':
            self.last_good_power_w = power
        self.updated_last = out is not None
        self._answer(msg.header, power, out, mode, verdict)
        self.last_stamp_ns = stamp
        self.awaiting_applied = stamp

    def _answer(self, header, power, out, mode, verdict):
        hp = HeatingPower()
        hp.header = header
        hp.power_w = float(power)
        hp.unlimited_power_w = float(out.unlimited_power_w) if out is not None else float(power)
        hp.limited = bool(out.limited) if out is not None else True
        hp.mode = mode
        self.last_power = hp
        self.power_pub.publish(hp)
        st = ControllerState()
        st.header = header
        st.controller_type = self.kind
        st.mode = mode
        st.setpoint_c = self.setpoint_c
        st.measurement_c = float(verdict.measurement_c)
        if out is not None:
            st.predicted_c = float(out.predicted_c)
            st.observer_states = [float(z) for z in out.observer_states]
            st.total_disturbance = float(out.total_disturbance)
            st.proportional_term_w = float(out.proportional_term_w)
            st.integral_term_w = float(out.integral_term_w)
            st.derivative_term_w = float(out.derivative_term_w)
            st.disturbance_term_w = float(out.disturbance_term_w)
        else:
            nan = float('nan')
            st.predicted_c = st.total_disturbance = nan
        st.power_w = float(power)
        st.applied_power_w = float(self.applied_power_w)
        a = verdict.alarms
        st.alarm_low_temperature = bool(a.low)
        st.alarm_high_temperature = bool(a.high)
        st.alarm_sensor_failure = bool(a.sensor_failure)
        st.trip_over_temperature = bool(a.trip)
        self._fill_link(st)
        self.last_state = st
        self.state_pub.publish(st)
        self.diagnostics.update()

    def _fill_link(self, st):
        st.link_ready = bool(self.link.ready)
        st.converter_feedback = bool(self.link.using_converter)
        st.converter_power_w = float(self.link.converter_power_w)
        st.trip_cause = self.trip_cause if self.supervisor.alarms.trip else ''
        st.trip_temperature_c = (float(self.trip_temperature_c) if self.supervisor.alarms.trip
                                 else float('nan'))

    def _wait_link(self, msg):
        """A sample while the link is not ready: not acted on; said once per sample."""
        try:
            stamp = time_to_ns(msg.header.stamp)
        except (TypeError, ValueError, OverflowError):
            return
        if stamp == self.wait_reported_stamp:
            return
        first = self.wait_reported_stamp is None
        self.wait_reported_stamp = stamp
        if first:
            self.get_logger().info(f'sample at {stamp * 1e-9:g} s not acted on: '
                                   f'{self.link.why_waiting()} (mode wait_link)')
        st = ControllerState()
        st.header = msg.header
        st.controller_type = self.kind
        st.mode = 'wait_link'
        st.setpoint_c = self.setpoint_c
        st.measurement_c = float(msg.temperature) if isinstance(msg.temperature, float) else float('nan')
        st.predicted_c = st.total_disturbance = float('nan')
        st.power_w = float('nan')
        st.applied_power_w = float(self.applied_power_w)
        a = self.supervisor.alarms
        st.alarm_low_temperature = bool(a.low)
        st.alarm_high_temperature = bool(a.high)
        st.alarm_sensor_failure = bool(a.sensor_failure)
        st.trip_over_temperature = bool(a.trip)
        self._fill_link(st)
        self.last_state = st
        self.state_pub.publish(st)
        self.diagnostics.update()

    def _note_trip(self, verdict):
        """Remember what latched the trip (a real measurement) and log it, unthrottled."""
        tripped = bool(verdict.alarms.trip)
        if tripped and not self.trip_cause:
            t = float(verdict.measurement_c)
            limit = float(self.supervisor.config.trip_c)
            self.trip_temperature_c = t
            self.trip_cause = f'over-temperature: measured {t:g} degC >= trip_c {limit:g} degC'
            self.get_logger().error(f'TRIP latched: {self.trip_cause}; 0 W until ~/reset_trip')
        elif not tripped and self.trip_cause:
            self.trip_cause = ''
            self.trip_temperature_c = float('nan')

    def _diagnostic_status(self):
        st = self.last_state
        a = self.supervisor.alarms
        mode = st.mode if st is not None else ('wait_link' if not self.link.ready else
                                               self.supervisor.mode)
        stamp = (st.header.stamp.sec + st.header.stamp.nanosec * 1e-9) if st is not None \
            else float('nan')
        return controller_status(
            self.get_name(), self.diagnostics.circuit, mode=mode,
            measurement_c=st.measurement_c if st is not None else float('nan'),
            setpoint_c=self.setpoint_c, alarm_low=a.low, alarm_high=a.high,
            sensor_failure=a.sensor_failure, trip=a.trip, trip_cause=self.trip_cause,
            trip_temperature_c=self.trip_temperature_c,
            power_w=st.power_w if st is not None else float('nan'),
            applied_power_w=self.applied_power_w, converter_power_w=self.link.converter_power_w,
            converter_feedback=self.link.using_converter, link_ready=self.link.ready,
            stale_data=self.stale_failure, stamp_s=stamp)

    def _check_wall_stale(self):
        """No sample for stale_wall_s of wall time: tell the supervisor the data is stale
        (at the sim time the stamps would have reached), once per stale_wall_s."""
        if not self.stale_wall_s or self.last_sample_wall_ns is None or not self.link.ready:
            return   # (while the link waits, no sample is acted on: nothing goes stale)
        now = self.wall.now().nanoseconds
        since = self.wall_stale_reported_ns or self.last_sample_wall_ns
        if (now - since) * 1e-9 < self.stale_wall_s:
            return
        self.wall_stale_reported_ns = now
        stamp = self.supervisor.last_valid_stamp_ns
        if stamp is None:
            stamp = self.last_stamp_ns or 0
        self._on_stale(self.supervisor.tick(stamp + self.supervisor.config.stale_after_ns + 1),
                       f'no temperature sample for {self.stale_wall_s:g} s of wall time')

    def _retrigger_stale_timer(self):
        if self.stale_polling:
            self.stale_timer.timer_period_ns = self.stale_period_ns
            self.stale_polling = False
        self.stale_timer.reset()

    def _tick(self):
        """Stale data: no valid sample for stale_periods -> safe mode, said on ~/state."""
        if not self.link.ready:
            return   # waiting for the link: samples are not acted on, nothing goes stale
        if not self.stale_polling:
            # first expiry after the last valid sample: poll every h/2 from now on
            self.stale_timer.timer_period_ns = int(self.h * 1e9) // 2
            self.stale_timer.reset()   # next call h/2 from now (not one old period)
            self.stale_polling = True
        self._on_stale(self.supervisor.tick(self.get_clock().now().nanoseconds))

    def _on_stale(self, verdict, why=''):
        if verdict is None or verdict.kind != 'stale':
            return
        self.stale_failure = True
        if verdict.message or why:
            self.get_logger().warn(f'{why or verdict.message}: {self.supervisor.mode}')
        power, mode = self.supervisor.power_override(self.last_good_power_w,
                                                     self.last_good_power_w)
        header = HeatingPower().header
        header.stamp = self.get_clock().now().to_msg()
        # a notice, not the answer to a sample: the applied power of the sample being
        # waited on (if any) still goes to the controller
        self._answer(header, power, None, mode, verdict)

    def _on_reset_trip(self, request, response):
        ok, message = self.supervisor.reset_trip(request.reason)
        response.success = bool(ok)
        response.message = message
        self.get_logger().info(f'reset_trip ({request.reason!r}): {message}')
        return response


def main(args=None):
    return run_node(HeatingController, args, name='ladrc_controller')


if __name__ == '__main__':
    raise SystemExit(main())
