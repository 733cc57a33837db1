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
(mode ``wait_link`` in ControllerState, ``link_ready`` false); the first start
initialises the controller from the power the converter reports applied, and a
report that the converter's own watchdog acted, or a regained link, asks the
loop for a bumpless restart from it (``converter_feedback``: 'auto',
'converter', 'commander').

The data path is :class:`skintrace_control.supervised_loop.SupervisedLoop`,
the object :func:`skintrace_control.closed_loop.simulate` drives in-process:
the node hands it each sample (``on_sample``), each FrequencyCommand's
``expected_power_w`` (``on_applied``, the power applied over that sample),
its wall timer (``poll``: the applied-power timeout, and the wall-clock stale
check ``on_data_stale``) and its sim-time stale timer (``on_tick``), and
publishes what comes back.

Nothing polls. The link's state comes from the matched events of the power
publisher and of the ``heating/applied`` and ``heating/frequency`` subscriptions
(each re-reads the matched counts), and from the converter's reports and the
samples while the link waits. The wall timer is armed for the nearest wall
deadline only (:meth:`SupervisedLoop.next_deadline_ns`, the applied-power timeout
of a buffered sample; :meth:`WallStaleWatch.due_ns`, ``stale_wall_s`` after the
last sample while the link is ready) and cancelled while none is due: an idle
controller does not wake its executor at all.

Every event the loop files (alarm edges, sensor failure and recovery, trip with
value and cause, mode changes, restarts, applied-power timeouts) is logged
once, unthrottled; per-sample rejections are logged throttled. This node keeps
only I/O, QoS and timing.
"""

from dataclasses import replace

from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Temperature
from skintrace_msgs.msg import AppliedHeating, ControllerState, FrequencyCommand, HeatingPower
from skintrace_msgs.srv import ResetTrip
from skintrace_infra.event_log import log_here
from skintrace_infra.node_main import run_node
from skintrace_infra.params import ParameterValidator, declare, declare_all
from skintrace_infra.qos import COMMAND_PUB_QOS, HISTORY_QOS, LATEST_QOS, STATE_QOS
from skintrace_infra.stamps import ns_to_time, time_to_ns
from skintrace_infra.diagnostics import controller_status
from skintrace_infra.diagnostics_ros import DiagnosticsPublisher
from skintrace_plant.simulator import PlantConfig

from .closed_loop import build
from .converter_link import ConverterLink, FirstStartGate
from .controller_params import LADRC_CONTROLLER, LADRC_TUNABLE, LIMITS, PID_TUNABLE, REFERENCE
from .ladrc import Ladrc
from .pid import Pid
from .supervised_loop import SupervisedLoop, WallStaleWatch, earliest_ns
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
        self.started = False           # the controller has been initialised once
        # the first start waits for the converter's history
        self.first_gate = FirstStartGate(int(round(float(h) * 1e9)), self.applied_timeout_s)
        self.first_acted_ns = None     # stamp of the first sample it acted on
        self.restart_pending = False   # the link was lost: restart when it is back
        self.wait_reported_stamp = None
        self.last_state = None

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
            structural = declare_all(self, P, ('order', 'dead_time_handling', 'delay_samples')
                                     + REFERENCE, derived, self.variant)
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
                                    'recovery_samples', 'low_alarm_below_setpoint_k',
                                    'high_alarm_above_setpoint_k', 'stuck_samples',
                                    'stuck_band_c', 'stuck_power_change_w'))
        sup['hysteresis_c'] = sup.pop('alarm_hysteresis_c')
        self.supervisor = Supervisor(SupervisionConfig(sample_period_s=h, **sup))
        self.stale_wall_s = declare(self, P, 'stale_wall_s')
        self.wall_stale = WallStaleWatch(self.stale_wall_s)
        self.loop = SupervisedLoop(self.controller, self.supervisor, setpoint_c=self.setpoint_c,
                                   applied_power_timeout_s=self.applied_timeout_s)
        self.last_sample_wall_ns = None
        self.frame_id = ''
        self.last_power = None         # the last HeatingPower (re-sent for a repeated sample)
        ParameterValidator(self, P, cross_check=self._cross_check, apply=self._apply,
                           variant=self.variant)
        self.wall = Clock(clock_type=ClockType.STEADY_TIME)
        # the link's three paths: a matched event on any of them re-reads the counts
        # (measured with the wheels' rmw_fastrtps_cpp: delivered at a peer's clean exit
        # within the same ~160 ms as a 20 Hz poll of the counts saw it, and at a SIGKILL
        # when the participant's lease expired, ~20 s, as the poll did; BENCHMARKS.md)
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
        self.diagnostics = DiagnosticsPublisher(self, self._diagnostic_status)
        # the wall deadlines (applied-power timeout, wall-clock stale check): one timer,
        # armed for the nearest one (_arm_wall_timer), cancelled while none is due
        self.timer = self.create_timer(1.0, self._on_wall_deadline, clock=self.wall,
                                       autostart=False)
        self._armed_ns = None          # the wall deadline the timer is armed for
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
        self._update_link()   # whatever matched before the callbacks were in place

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
            self.loop.setpoint_c = self.setpoint_c
        if 'applied_power_timeout_s' in changes:
            self.applied_timeout_s = float(changes['applied_power_timeout_s'])
            self.loop.applied_power_timeout_s = self.applied_timeout_s
            self.first_gate.set_timeout_s(self.applied_timeout_s)
        if 'stale_wall_s' in changes:
            self.stale_wall_s = float(changes['stale_wall_s'])
            self.wall_stale.stale_wall_s = self.stale_wall_s
        if 'applied_power_timeout_s' in changes or 'stale_wall_s' in changes:
            self._arm_wall_timer()   # the deadlines moved

    # --- data path: everything goes through self.loop --------------------------------------
    def _wall_ns(self):
        return self.wall.now().nanoseconds

    def _on_temperature(self, msg):
        try:
            stamp = time_to_ns(msg.header.stamp)
        except (TypeError, ValueError, OverflowError):
            return
        self.last_sample_wall_ns = self._wall_ns()
        self.wall_stale.on_sample(self.last_sample_wall_ns)
        self.frame_id = msg.header.frame_id
        if not self.link.ready or self.link.edge_pending:
            self._update_link()
            if not self.link.ready:
                self._wait_link(msg, stamp)
                return
        if not self.started:
            if self._first_waits(msg, stamp):
                return
            self._first_start(stamp, msg.temperature)
        elif self.link.using_converter and self.link.take_restart(self.first_acted_ns):
            self.loop.request_restart("the converter's own watchdog acted")
        if self.restart_pending:
            self.loop.request_restart('the link to the converter was lost and is back')
            self.restart_pending = False
        self._send(self.loop.on_sample(stamp, msg.temperature, self.last_sample_wall_ns))

    def _first_waits(self, msg, stamp):
        """True (the sample is held) while the converter's history lags the first sample
        (:class:`~skintrace_control.converter_link.FirstStartGate`)."""
        gate = self.first_gate
        verdict = gate.offer(self.link, msg, stamp, self._wall_ns())
        if verdict == gate.LATE:
            self.get_logger().warn(f'first start at t = {stamp * 1e-9:g} s without the '
                                   "converter's full history (it did not arrive within "
                                   f'{gate.limit_ns * 1e-9:g} s)')
        elif verdict == gate.WAIT:
            newest = self.link.newest_interval_ns * 1e-9
            self.get_logger().info(f'first start at t = {stamp * 1e-9:g} s waits for the '
                                   f"converter's history (its reports so far end at "
                                   f't = {newest:g} s)')
        return verdict in (gate.WAIT, gate.HELD)

    def _first_start(self, stamp, temperature):
        """Initialise the controller from the power the converter reports applied (0 W
        at a cold start, as closed_loop.simulate does; the converter's power when this
        controller was restarted beside a heating converter)."""
        try:
            y = float(temperature)
        except (TypeError, ValueError, OverflowError):
            return
        cfg = self.supervisor.config
        if not (y == y and cfg.valid_min_c <= y <= cfg.valid_max_c):
            return   # a bad first sample: the supervisor deals with it
        self.loop.initialise(stamp, y, self.link.restart_power_w())
        self.started = True
        self.first_acted_ns = stamp
        self.link.take_restart()   # the history from before this start is no restart

    def _on_frequency(self, msg):
        self.link.on_echo(time_to_ns(msg.header.stamp), msg.expected_power_w)
        if self.link.using_converter:
            return   # the converter's report is the applied power, not this echo
        self._send(self.loop.on_applied(time_to_ns(msg.header.stamp), msg.expected_power_w,
                                        source='echo', requested_power_w=msg.requested_power_w))

    def _on_applied(self, msg):
        """The converter's report of what it applied over the interval at its stamp."""
        try:
            stamp = time_to_ns(msg.header.stamp)
        except (TypeError, ValueError, OverflowError):
            return
        rep = self.link.on_report(stamp, msg.power_w, msg.frequency_hz, msg.sample_period_s,
                                  msg.watchdog, msg.command_received, msg.limited,
                                  int(msg.command_stamp_ns) if msg.command_received else None)
        if rep is None:
            self.get_logger().warn(f'ignoring converter report at {stamp * 1e-9:g} s: power '
                                   f'{msg.power_w!r} W', throttle_duration_sec=5.0)
            return
        if rep.sample_period_s > 0 and self.link.source != 'commander':
            # every report goes into the history a (re)start fills the dead time from,
            # the ones from before this controller and from a cut link included
            self.loop.note_applied(stamp, self.link.observer_power_w(rep), 'converter')
        if not self.link.ready or self.link.edge_pending:
            # (the first report can make the link ready between two matched events: its
            # edge is taken here, so that it is logged and a later loss is a loss)
            self._update_link()
        if self.link.using_converter and rep.sample_period_s > 0:
            self._send(self.loop.on_applied(stamp, self.link.observer_power_w(rep),
                                            source='converter'))
        if not self.started:
            held = self.first_gate.released(self.link)
            if held is not None:
                self._on_temperature(held)   # the history is complete: start on it

    def _on_matched(self, info):
        """A matched event of one of the link's paths (a peer matched or gone)."""
        self._update_link()

    def _update_link(self):
        """Matched counts -> the link's state; log its edges (and re-arm the wall timer
        at an edge: the stale check runs only while the link is ready)."""
        matched = self.applied_sub.get_publisher_count()
        # the graph query (its cost grows with the whole graph: 50 circuits in a container
        # made it a quarter of the 20 Hz check) only when no converter is matched; with one
        # matched it cannot change the link's answer (ConverterLink.using_converter)
        on_graph = self.count_publishers(self.applied_sub.topic_name) if matched == 0 else matched
        edge = self.link.set_matched(
            self.power_pub.get_subscription_count(), matched,
            self.freq_sub.get_publisher_count(), on_graph)
        if edge == 'ready':
            src = 'the converter (heating/applied)' if self.link.using_converter else \
                "the commander's echo (no converter reports)"
            self.get_logger().info(f'link to the converter matched both ways; applied power '
                                   f'from {src}, restart power {self.link.restart_power_w():g} W')
        elif edge == 'lost':
            self.restart_pending = self.started
            self.get_logger().warn(f'link to the converter lost ({self.link.why_waiting()}); '
                                   'samples wait (mode wait_link)')
        if edge is not None:
            self._arm_wall_timer()
        return edge

    def _wait_link(self, msg, stamp):
        """A sample while the link is not ready: not acted on; said once per sample."""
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
        st.mode_reason = self.link.why_waiting()
        st.setpoint_c = float(self.setpoint_c)
        t = msg.temperature
        st.measurement_c = float(t) if isinstance(t, float) else float('nan')
        st.predicted_c = st.total_disturbance = st.power_w = float('nan')
        st.applied_power_w = float(self.loop.applied_power_w)
        al = self.supervisor.alarms
        st.alarm_low_temperature = bool(al.low)
        st.alarm_high_temperature = bool(al.high)
        st.alarm_sensor_failure = bool(al.sensor_failure)
        st.trip_over_temperature = bool(al.trip)
        st.trip_temperature_c = float(self.supervisor.trip_value_c)
        st.trip_cause = self.supervisor.trip_cause
        low, high = self.supervisor.alarm_limits_c
        st.low_alarm_limit_c, st.high_alarm_limit_c = float(low), float(high)
        self._fill_link(st)
        self.last_state = st
        self.state_pub.publish(st)
        self.diagnostics.update()

    def _fill_link(self, st):
        st.link_ready = bool(self.link.ready)
        st.converter_feedback = bool(self.link.using_converter)
        st.converter_power_w = float(self.link.converter_power_w)

    def _diagnostic_status(self):
        st = self.last_state
        al = self.supervisor.alarms
        stamp = (st.header.stamp.sec + st.header.stamp.nanosec * 1e-9) if st is not None \
            else float('nan')
        return controller_status(
            self.get_name(), self.diagnostics.circuit,
            mode=st.mode if st is not None else ('wait_link' if not self.link.ready
                                                 else self.supervisor.mode),
            measurement_c=st.measurement_c if st is not None else float('nan'),
            setpoint_c=self.setpoint_c, alarm_low=al.low, alarm_high=al.high,
            sensor_failure=al.sensor_failure, trip=al.trip,
            trip_cause=self.supervisor.trip_cause, trip_temperature_c=self.supervisor.trip_value_c,
            power_w=st.power_w if st is not None else float('nan'),
            applied_power_w=self.loop.applied_power_w,
            converter_power_w=self.link.converter_power_w,
            converter_feedback=self.link.using_converter, link_ready=self.link.ready,
            stale_data='stale' in (st.mode_reason if st is not None else ''), stamp_s=stamp)

    # --- wall deadlines: one timer, armed for the nearest one -----------------------------
    def _wall_deadline_ns(self):
        """The nearest wall deadline [ns]: the applied-power timeout of a buffered sample,
        the wall-clock stale check (only while the link is ready: while it waits no
        sample is acted on, nothing goes stale); None when none is due."""
        return earliest_ns(self.loop.next_deadline_ns(),
                           self.wall_stale.due_ns() if self.link.ready else None)

    def _arm_wall_timer(self):
        """(Re)arm the wall timer for the nearest deadline, or cancel it: called after
        everything that can move a deadline (a sample, a report, a link edge, a
        parameter, the timer itself)."""
        due = self._wall_deadline_ns()
        if due is None:
            if self._armed_ns is not None:
                self.timer.cancel()
                self._armed_ns = None
            return
        if due == self._armed_ns:
            return
        # a deadline already past fires at the next wait (1 us: a period of 0 is refused)
        self.timer.timer_period_ns = max(due - self._wall_ns(), 1000)
        self.timer.reset()
        self._armed_ns = due

    def _on_wall_deadline(self):
        self._armed_ns = None   # fired: re-armed below for whatever is due next
        self._check_wall_stale()
        self._send(self.loop.poll(self._wall_ns()))

    def _check_wall_stale(self):
        """No sample for stale_wall_s of wall time: the data is stale, whatever sim time
        says (a cut link also stops /clock); a notice once per stale_wall_s."""
        if not self.link.ready or not self.wall_stale.check(self._wall_ns()):
            return   # (while the link waits no sample is acted on: nothing goes stale)
        self._send([self.loop.on_data_stale(
            f'no temperature sample for {self.stale_wall_s:g} s of wall time',
            now_ns=self.get_clock().now().nanoseconds)])

    def _retrigger_stale_timer(self):
        if self.stale_polling:
            self.stale_timer.timer_period_ns = self.stale_period_ns
            self.stale_polling = False
        self.stale_timer.reset()

    def _tick(self):
        """Sim-time stale check (no valid sample for stale_periods): safe mode, on ~/state."""
        if not self.link.ready:
            return   # waiting for the link: samples are not acted on, nothing goes stale
        if not self.stale_polling:
            # first expiry after the last valid sample: poll every h/2 from now on
            self.stale_timer.timer_period_ns = int(self.h * 1e9) // 2
            self.stale_timer.reset()   # next call h/2 from now (not one old period)
            self.stale_polling = True
        self._send([self.loop.on_tick(self.get_clock().now().nanoseconds)])

    def _send(self, answers):
        """Publish the loop's answers and log its events."""
        for a in answers:
            if a is None:
                continue
            if a.repeated:
                if self.last_power is not None:
                    self.power_pub.publish(self.last_power)   # repeated sample: same answer
                continue
            v = a.verdict
            if v.use_measurement:
                self._retrigger_stale_timer()
            self._publish(a)   # the answer first: each log line below costs 1-2 ms
            edges = {e.message for e in v.events}
            rest = '; '.join(m for m in v.message.split('; ') if m and m not in edges)
            if rest and not a.notice:
                self.get_logger().warn(rest, throttle_duration_sec=5.0)
        self._log_events()
        self._arm_wall_timer()

    def _log_events(self):
        """The loop's events, each once, never throttled; through
        :func:`skintrace_infra.event_log.log_here` (this runs in the callback that answers
        the sample: rclpy's own logger call costs 1-2 ms in finding its caller)."""
        log = self.get_logger()
        for ev in self.loop.take_events():
            level = ev.level if ev.level in ('error', 'warn') else 'info'
            log_here(log, level, ev.message)

    def _publish(self, a):
        header = HeatingPower().header
        header.stamp = ns_to_time(a.stamp_ns)
        header.frame_id = '' if a.notice else self.frame_id
        out = a.output
        hp = HeatingPower()
        hp.header = header
        hp.power_w = float(a.power_w)
        hp.unlimited_power_w = float(out.unlimited_power_w) if out is not None else float(a.power_w)
        hp.limited = bool(out.limited) if out is not None else True
        hp.mode = a.mode
        if not a.notice:
            self.last_power = hp
        self.power_pub.publish(hp)
        st = ControllerState()
        st.header = header
        st.controller_type = self.kind
        st.mode = a.mode
        st.setpoint_c = float(a.setpoint_c)
        st.measurement_c = float(a.verdict.measurement_c)
        if out is not None:
            st.predicted_c = float(out.predicted_c)
            st.observer_states = [float(z) for z in out.observer_states]
            st.total_disturbance = float(out.total_disturbance)
            st.proportional_term_w = float(out.proportional_term_w)
            st.integral_term_w = float(out.integral_term_w)
            st.derivative_term_w = float(out.derivative_term_w)
            st.disturbance_term_w = float(out.disturbance_term_w)
        else:
            st.predicted_c = st.total_disturbance = float('nan')
        st.power_w = float(a.power_w)
        st.applied_power_w = float(a.applied_power_w)
        al = a.verdict.alarms
        st.alarm_low_temperature = bool(al.low)
        st.alarm_high_temperature = bool(al.high)
        st.alarm_sensor_failure = bool(al.sensor_failure)
        st.trip_over_temperature = bool(al.trip)
        st.mode_reason = a.mode_reason
        st.trip_temperature_c = float(a.trip_value_c)
        st.trip_cause = a.trip_cause
        st.low_alarm_limit_c = float(a.low_alarm_limit_c)
        st.high_alarm_limit_c = float(a.high_alarm_limit_c)
        self._fill_link(st)
        self.last_state = st
        self.state_pub.publish(st)
        self.diagnostics.update()

    def _on_reset_trip(self, request, response):
        ok, message = self.loop.reset_trip(request.reason)
        response.success = bool(ok)
        response.message = message
        self.get_logger().info(f'reset_trip ({request.reason!r}): {message}')
        self._log_events()
        return response


def main(args=None):
    return run_node(HeatingController, args, name='ladrc_controller')


if __name__ == '__main__':
    raise SystemExit(main())
