"""``temperature_limiter``: the independent temperature limiter as a ROS 2 node (a thin shell
over :class:`skintrace_protection.limiter.TemperatureLimiter`).

Its own process, its own input and its own path to the converter: it talks to
neither the controller nor the commander, and nothing they publish reaches it.

Subscribes (``io: topic``)
    ``limiter/inputs`` (skintrace_msgs/LimiterInputs, reliable): its own sensor at
    t_k and the converter's electrical readings of the interval before.
Reads (``io: modbus``)
    the same over its own Modbus TCP connection every ``io_period_s`` of wall time
    (:mod:`.field_io`); a failed read is no sample (no beat; ``sensor_stale`` after
    ``stale_timeout_s``), never an exception.
Publishes
    ``heating/enable`` (skintrace_msgs/HeatingEnable): one beat per sample (the enable
    lease; through an :class:`~.enable_output.EnableOutput`), stamped t_k; with
    ``io: modbus`` the beat is the heartbeat in the drive's ``limiter_enable`` instead;
    ``limiter/state`` (skintrace_msgs/LimiterState): mode, cause, alarms, readings,
    what the controller and an operator may see;
    ``/diagnostics``: its status (every trip, alarm and reset also goes to its log).
Services
    ``~/reset`` (skintrace_msgs/ResetLimiter): clear a latched trip with the operator
    credential (refused with the reason otherwise; repeated wrong credentials lock it
    out for a doubling wall time);
    ``~/test_ground_fault`` (skintrace_msgs/ResetTrip): the ground-fault test button.

Every parameter is read-only (its configuration file); a run-time change is
refused. A wall-clock watchdog (``state_period_s``) trips ``sensor_stale`` when
the inputs stop for ``stale_timeout_s`` and re-sends the newest beat. The
latch survives a restart when ``state_file`` is set (:mod:`.latch_store`).
"""

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from skintrace_msgs.msg import HeatingEnable, LimiterInputs as InputsMsg, LimiterState
from skintrace_msgs.srv import ResetLimiter, ResetTrip

from skintrace_infra.diagnostics_ros import DiagnosticsPublisher
from skintrace_infra.enable_lease import Beat
from skintrace_infra.node_main import run_node
from skintrace_infra.params import ParameterValidator, declare_all
from skintrace_infra.qos import COMMAND_PUB_QOS, COMMAND_QOS, STATE_QOS
from skintrace_infra.stamps import ns_to_time, time_to_ns

from .enable_output import EnableOutput
from .latch_store import LatchStore
from .limiter import LimiterInputs, TemperatureLimiter
from .limiter_params import TEMPERATURE_LIMITER, config_from_values
from .limiter_status import limiter_status


class TopicEnableOutput(EnableOutput):
    """The enable as ``heating/enable`` messages (the simulated converter's input)."""

    def __init__(self, node):
        self.pub = node.create_publisher(HeatingEnable, 'heating/enable', COMMAND_PUB_QOS)

    def write(self, beat):
        msg = HeatingEnable(enable=bool(beat.enable), sequence=int(beat.sequence),
                            reason=beat.reason)
        msg.header.stamp = ns_to_time(beat.stamp_ns)
        msg.header.frame_id = 'pipe'
        self.pub.publish(msg)


class TemperatureLimiterNode(Node):
    """The limiter node; see the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('temperature_limiter', **kwargs)
        v = declare_all(self, TEMPERATURE_LIMITER)
        self.config = config_from_values(v)      # a bad configuration: the node says why, exit 2
        ParameterValidator(self, TEMPERATURE_LIMITER)   # read-only: every change is refused
        self.limiter = TemperatureLimiter(self.config)
        self.store = LatchStore(v['state_file'])
        carried = self.store.load()
        if carried is not None:
            self.limiter.latch(0, carried)
        self.io = None
        if v['io'] == 'modbus':
            from .field_io import open_field_io
            self.output, self.io = open_field_io(v)     # a bad profile: exit 2, why
        else:
            self.output = TopicEnableOutput(self)
        self.state_pub = self.create_publisher(LimiterState, 'limiter/state', STATE_QOS)
        self.diagnostics = DiagnosticsPublisher(self, self._status)
        self.wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.sequence = 0
        self.beat = None
        self.last_input_ns = None
        if self.io is None:
            self.create_subscription(InputsMsg, 'limiter/inputs', self._on_inputs, COMMAND_QOS)
        else:
            self.create_timer(v['io_period_s'], self._on_read, clock=self.wall)
        self.create_service(ResetLimiter, '~/reset', self._on_reset)
        self.create_service(ResetTrip, '~/test_ground_fault', self._on_test)
        self.create_timer(v['state_period_s'], self._watchdog, clock=self.wall)
        self._log_events()
        self.get_logger().info(
            f'temperature_limiter: limit {self.config.limit_c:g} C (reset below '
            f'{self.config.limit_c - self.config.hysteresis_k:g} C), ground fault alarm '
            f'{self.config.ground_fault_alarm_ma:g} mA / trip {self.config.ground_fault_trip_ma:g}'
            f' mA, reset {"by credential" if self.config.credential_hash else "impossible (no credential_hash)"}'
            + (f', started latched: {carried}' if carried else '')
            + (f', io modbus {v["host"]}:{v["port"]} (own connection, profile '
               f'{v["profile"]})' if self.io is not None else ''))

    # --- inputs -------------------------------------------------------------------
    def _on_inputs(self, msg):
        self._decide(LimiterInputs(time_to_ns(msg.header.stamp), msg.temperature_c,
                                   msg.leakage_ma, msg.current_a, msg.voltage_v,
                                   bool(msg.output_on)))

    def _on_read(self):
        """io modbus: one sample over its own connection (a failed read: no sample)."""
        inputs, cause = self.io.sample()
        if inputs is None:
            self.get_logger().warn(f'no reading from its input: {cause}',
                                   throttle_duration_sec=5.0)
            return
        self._decide(inputs)
        if self.output.last_cause:
            self.get_logger().warn(f'enable not written: {self.output.last_cause}',
                                   throttle_duration_sec=5.0)

    def _decide(self, inputs):
        self.last_input_ns = self.wall.now().nanoseconds
        was = self.limiter.mode
        d = self.limiter.step(inputs)
        self._send(Beat(inputs.stamp_ns, d.enable, self._next(), d.reason))
        self._after(was)

    def _next(self):
        self.sequence += 1
        return self.sequence

    def _send(self, beat):
        self.beat = beat
        self.output.write(beat)

    def _after(self, was):
        """State, diagnostics, log and the latch file after a decision."""
        mode = self.limiter.mode
        if mode != was:
            if mode == 'tripped':
                self.store.tripped(self.limiter.trips[-1].cause)
            elif mode == 'armed':
                self.store.armed()
        self._publish_state()
        self.diagnostics.update()
        self._log_events()

    def _watchdog(self):
        """Wall clock: a silent sensor trips; the newest beat is sent again."""
        now = self.wall.now().nanoseconds
        if self.last_input_ns is not None:
            silent_s = (now - self.last_input_ns) * 1e-9
            stamp = self.beat.stamp_ns if self.beat is not None else 0
            was = self.limiter.mode
            if self.limiter.on_silence(stamp, silent_s):
                self._send(Beat(stamp, False, self._next(), self.limiter.last.reason))
                self._after(was)
                return
        if self.beat is not None:
            b = self.beat
            self._send(Beat(b.stamp_ns, b.enable and self.limiter.mode == 'armed',
                            self._next(), b.reason))

    # --- services -------------------------------------------------------------------
    def _on_reset(self, request, response):
        was = self.limiter.mode
        stamp = self.beat.stamp_ns if self.beat is not None else 0
        ok, message = self.limiter.reset(request.credential, stamp, self._wall_s())
        who = request.reason or 'no reason given'
        self.get_logger().info(f'reset requested ({who}): {"accepted" if ok else "refused"}: '
                               f'{message}')
        response.success, response.message = bool(ok), message
        self._after(was)
        return response

    def _on_test(self, request, response):
        self.limiter.request_ground_fault_test()
        response.success = True
        response.message = (f'test leakage {self.config.test_leakage_ma:g} mA injected on the '
                            'next sample: the limiter trips (cause ground_fault_test)')
        self._log_events()
        return response

    # --- reporting -------------------------------------------------------------------
    def _publish_state(self):
        L, c = self.limiter, self.config
        d = L.last
        st = LimiterState(mode=L.mode, enable=bool(d.enable) if d else False,
                          cause=(d.cause if d else '') or '', test=bool(d.test) if d else False,
                          alarms=list(d.alarms) if d else [],
                          temperature_c=float(d.temperature_c) if d else float('nan'),
                          limit_c=c.limit_c, hysteresis_k=c.hysteresis_k,
                          leakage_ma=float(d.leakage_ma) if d else float('nan'),
                          ground_fault_alarm_ma=c.ground_fault_alarm_ma,
                          ground_fault_trip_ma=c.ground_fault_trip_ma,
                          resistance_ohm=float(d.resistance_ohm) if d else float('nan'),
                          trips=len(L.trips), reset_failures=L.guard.failures,
                          reset_locked_s=L.guard.remaining_s(self._wall_s()))
        st.header.stamp = ns_to_time(d.stamp_ns if d else 0)
        st.header.frame_id = 'pipe'
        self.state_pub.publish(st)

    def _status(self):
        link = (self.io.link.up, self.io.link.stats) if self.io is not None else None
        return limiter_status(self.get_name(), self.diagnostics.circuit, self.limiter,
                              self.sequence, self._wall_s(), link)

    def _wall_s(self):
        return self.wall.now().nanoseconds * 1e-9

    def _log_events(self):
        log = self.get_logger()
        for level, message in self.limiter.take_events():
            if level == 'error':
                log.error(message)
            elif level == 'warn':
                log.warn(message)
            else:
                log.info(message)

    def stop(self):
        """A clean stop: the latch file keeps a trip, an armed limiter leaves none."""
        self.store.clean_stop(self.limiter.mode)
        if self.io is not None:     # io modbus: a clean stop takes the enable away at once
            self._send(Beat(self.beat.stamp_ns if self.beat else 0, False, self._next(), 'stop'))
        self.output.close()


def main(args=None):
    return run_node(TemperatureLimiterNode, args, name='temperature_limiter')


if __name__ == '__main__':
    raise SystemExit(main())
