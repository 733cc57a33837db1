"""``pipe_plant``: the simulated pipe as a ROS 2 node (a thin shell over
:class:`skintrace_plant.simulator.PlantSimulator`).

Publishes
    ``/clock`` (rosgraph_msgs/Clock): the plant owns sim time, t_k = k h.
    ``/pipe/temperature`` (sensor_msgs/Temperature, sensor-data QoS): the
    measured temperature at t_k, stamped t_k.
    ``/pipe/state`` (skintrace_msgs/PlantState, reliable): ground truth of each
    completed sample.
Subscribes
    ``/heating/frequency`` (skintrace_msgs/FrequencyCommand, reliable).

Modes (parameter ``mode``):
    ``lockstep``: after publishing sample k the plant waits for the command
    stamped t_k, applies it over [t_k, t_k + h) and advances. While it waits it
    re-publishes sample k every ``republish_period_s`` of wall time (so a node
    that starts late, or restarts, picks the loop up); after
    ``command_timeout_s`` it logs a warning and keeps holding (sim time does
    not advance without a command). Deterministic whatever the load.
    ``realtime``: a wall timer ticks every h / ``real_time_factor``; each tick
    applies the newest command received and advances.

The sequencing (when to publish, apply, advance, warn) is the pure
:class:`skintrace_plant.stepper.PlantStepper`; this node keeps the
parameters, the topics and the timers and carries out its actions.
"""

import math

from rclpy.clock import Clock, ClockType
from rclpy.task import Future
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Temperature
from skintrace_msgs.msg import AppliedHeating, FrequencyCommand, PlantState

from skintrace_infra.node_main import run_node
from skintrace_infra.params import ParameterValidator, declare, declare_all
from skintrace_infra.qos import CLOCK_QOS, COMMAND_PUB_QOS, COMMAND_QOS, STATE_QOS
from skintrace_infra.stamps import ns_to_time, seconds_to_ns, time_to_ns

from .plant_params import PIPE_PLANT
from .presets import get_preset
from .simulator import PlantConfig, PlantSimulator
from .stepper import Emit, Finished, Log, PlantStepper, Record
from skintrace_infra.diagnostics import converter_status
from skintrace_infra.diagnostics_ros import DiagnosticsPublisher


class PipePlant(Node):
    """The pipe plant node; see the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('pipe_plant', **kwargs)
        P = PIPE_PLANT
        self.preset_name = declare(self, P, 'preset')
        preset = get_preset(self.preset_name)
        v = declare_all(self, P, defaults={'flow_velocity_m_s': preset.nominal_velocity_m_s,
                                           'ambient_c': float(preset.ambient_c)},
                        names=[n for n in P.names() if n != 'preset'])
        self.h = v['sample_period_s']
        v0 = v['flow_velocity_m_s']
        disturbance, noise, seed = v['disturbance'], v['noise_std_c'], v['noise_seed']
        self.mode = v['mode']
        self.rtf = v['real_time_factor']
        self.timeout_s = v['command_timeout_s']
        self.republish_s = v['republish_period_s']
        self.duration_s = v['duration_s']
        self.publish_clock = v['publish_clock']
        self.min_temp_subs = v['min_temperature_subscribers']
        self.cmd_watchdog = v['command_watchdog_periods']
        self.paused = v['paused']
        self.sensor_nan_samples = v['sensor_nan_samples']
        self._nan_stamp = None

        self.config = PlantConfig.from_node_parameters(dict(v, preset=self.preset_name))
        self.sim = PlantSimulator(self.config, preset=preset)
        if v['resume_step'] >= 0:   # a plant restarted beside a live loop goes on
            self.sim.resume(v['resume_step'], v['resume_temperature_c'], v['resume_power_w'],
                            v['resume_powers_w'])
        self.h_ns = seconds_to_ns(self.h)
        self.max_steps = int(round(self.duration_s / self.h)) if self.duration_s > 0 else None
        self.stepper = PlantStepper(self.sim, self.h_ns, self.mode, self.timeout_s,
                                    self.republish_s, self.cmd_watchdog, self.max_steps)
        self.stepper.set_paused(self.paused)
        self.done = Future()

        ParameterValidator(self, P, apply=self._apply_params)

        self.clock_pub = self.create_publisher(ClockMsg, '/clock', CLOCK_QOS) if self.publish_clock else None
        self.temp_pub = self.create_publisher(Temperature, 'pipe/temperature', qos_profile_sensor_data)
        self.state_pub = self.create_publisher(PlantState, 'pipe/state', STATE_QOS)
        self.applied_pub = self.create_publisher(AppliedHeating, 'heating/applied', COMMAND_PUB_QOS)
        self.last_applied = None
        self.diagnostics = DiagnosticsPublisher(self, self._diagnostic_status)
        self._publish_applied(None)         # the converter's idle state, before any interval
        self.cmd_sub = self.create_subscription(FrequencyCommand, 'heating/frequency',
                                                self._on_command, COMMAND_QOS)
        self.wall = Clock(clock_type=ClockType.STEADY_TIME)
        if self.mode == 'lockstep':
            self.timer = self.create_timer(min(self.republish_s, self.timeout_s) / 2,
                                           self._lockstep_watch, clock=self.wall)
        else:
            self.timer = self.create_timer(self.h / self.rtf, self._realtime_tick, clock=self.wall)
        if not self.paused:
            self._start()
        self.get_logger().info(
            f'pipe_plant: preset {self.preset_name}, h {self.h:g} s, mode {self.mode}, '
            f'disturbance {disturbance}, noise {noise:g} K (seed {seed}), v {v0:g} m/s')

    @property
    def finished(self):
        return self.stepper.finished

    @property
    def timeouts(self):
        """Lockstep samples whose command came after command_timeout_s."""
        return self.stepper.timeouts

    def _wall_ns(self):
        return self.wall.now().nanoseconds

    def _start(self):
        """Publish sample 0, once the temperature publisher has its subscribers."""
        if self.stepper.started:
            return
        if self.temp_pub.get_subscription_count() < self.min_temp_subs:
            return   # retried by the timer
        self._do(self.stepper.start(self._wall_ns()))

    # --- parameters -----------------------------------------------------------
    def _apply_params(self, changes):
        if 'command_watchdog_periods' in changes:
            self.cmd_watchdog = float(changes['command_watchdog_periods'])
            self.stepper.command_watchdog_periods = self.cmd_watchdog
        if 'min_temperature_subscribers' in changes:
            self.min_temp_subs = int(changes['min_temperature_subscribers'])
        if 'sensor_nan_samples' in changes:
            self.sensor_nan_samples = int(changes['sensor_nan_samples'])
        if 'paused' in changes:
            self.paused = bool(changes['paused'])
            self.stepper.set_paused(self.paused)
            if not self.paused:
                self._start()
            elif self.mode == 'lockstep':
                self.get_logger().info('paused')
        if 'flow_velocity_m_s' in changes:
            self.sim.set_flow_velocity(changes['flow_velocity_m_s'])
        if 'command_timeout_s' in changes:
            self.timeout_s = float(changes['command_timeout_s'])
            self.stepper.command_timeout_s = self.timeout_s
        if 'republish_period_s' in changes:
            self.republish_s = float(changes['republish_period_s'])
            self.stepper.republish_period_s = self.republish_s
        if 'real_time_factor' in changes:
            self.rtf = float(changes['real_time_factor'])
            if self.mode == 'realtime':
                self.timer.cancel()
                self.destroy_timer(self.timer)
                self.timer = self.create_timer(self.h / self.rtf, self._realtime_tick, clock=self.wall)

    # --- carrying out the stepper's actions -------------------------------------------
    def stamp_ns(self, step=None):
        return (self.sim.step_index if step is None else step) * self.h_ns

    def _do(self, actions):
        records = []   # their PlantState and diagnostics are off the loop's path: sent last
        for act in actions:
            if isinstance(act, Emit):
                self._emit(act)
            elif isinstance(act, Record):
                self._publish_applied(act, diagnostics=False)
                records.append(act)
            elif isinstance(act, Log):   # one call site per severity and throttle (rclpy)
                log = self.get_logger()
                if act.throttle_s > 0:
                    log.warn(act.message, throttle_duration_sec=act.throttle_s)
                elif act.level == 'warn':
                    log.warn(act.message)
                else:
                    log.info(act.message)
            elif isinstance(act, Finished):
                self.done.set_result(act.steps)
                self.get_logger().info(f'duration {self.duration_s:g} s reached after '
                                       f'{act.steps} steps')
        for act in records:
            self.state_pub.publish(self._plant_state(act))
            self.diagnostics.update()

    def _emit(self, act):
        """Publish /clock = t_k and the measurement stamped t_k."""
        t = ns_to_time(act.stamp_ns)
        if self.clock_pub is not None:
            self.clock_pub.publish(ClockMsg(clock=t))
        msg = Temperature()
        msg.header.stamp = t
        msg.header.frame_id = 'pipe'
        msg.temperature = act.measurement_c
        if self.sensor_nan_samples > 0:     # fault injection: a failed sensor
            if act.stamp_ns != self._nan_stamp:
                self._nan_stamp = act.stamp_ns
                self.sensor_nan_samples -= 1
            msg.temperature = float('nan')
        msg.variance = float(self.config.noise_std_c) ** 2
        self.temp_pub.publish(msg)

    def _publish_applied(self, act, diagnostics=True):
        """``/heating/applied`` for the interval a Record covers (None: the idle state
        at construction, before any interval: 0 Hz, ``sample_period_s`` 0); then the
        diagnostics (``diagnostics`` False: the caller updates them)."""
        msg = AppliedHeating()
        msg.header.frame_id = 'pipe'
        if act is None:
            msg.header.stamp = ns_to_time(self.stamp_ns())
            msg.step = self.sim.step_index
            msg.power_w = float(self.sim.nonlinearity.power_w(0.0))
            msg.commanded_frequency_hz = float('nan')
        else:
            rec = act.record
            msg.header.stamp = ns_to_time(act.stamp_ns)
            msg.step = rec.step
            msg.sample_period_s = float(self.h)
            msg.frequency_hz = float(rec.frequency_hz)
            msg.power_w = float(rec.power_w)
            msg.commanded_frequency_hz = float(rec.commanded_frequency_hz)
            msg.limited = bool(rec.clipped)
            msg.command_received = act.command_stamp_ns is not None
            msg.command_stamp_ns = int(act.command_stamp_ns or 0)
            msg.watchdog = bool(act.watchdog)
        self.applied_pub.publish(msg)
        self.last_applied = msg
        if act is not None and diagnostics:
            self.diagnostics.update()

    def _diagnostic_status(self):
        a = self.last_applied
        return converter_status(
            self.get_name(), self.diagnostics.circuit, started=self.stepper.started,
            watchdog=self.stepper.watchdog_tripped, waiting_command=self.stepper._warned,
            frequency_hz=a.frequency_hz if a is not None else 0.0,
            power_w=a.power_w if a is not None else 0.0,
            temperature_c=self.sim.true_temperature_c(),
            limited=bool(a.limited) if a is not None else False,
            command_timeouts=self.stepper.timeouts, stamp_s=self.stamp_ns() * 1e-9)

    def _plant_state(self, act):
        rec = act.record
        st = PlantState()
        st.header.stamp = ns_to_time(act.stamp_ns)
        st.header.frame_id = 'pipe'
        st.step = rec.step
        st.true_temperature_c = rec.true_temperature_c
        st.measured_temperature_c = rec.measured_temperature_c
        st.frequency_hz = rec.frequency_hz
        st.applied_power_w = rec.power_w
        st.effective_power_w = rec.effective_power_w
        st.disturbance_power_w = rec.effective_power_w - rec.power_w
        st.flow_velocity_m_s = rec.flow_velocity_m_s
        st.ambient_c = self.sim.ambient_c
        st.command_timeout = act.timed_out
        return st

    # --- commands and timers ----------------------------------------------------------
    def _on_command(self, msg):
        if self.finished or not self.stepper.started:
            return
        f = msg.frequency_hz
        if not math.isfinite(f):
            self.get_logger().warn(f'ignoring non-finite frequency command {f!r}',
                                   throttle_duration_sec=5.0)
            return
        self._do(self.stepper.on_command(time_to_ns(msg.header.stamp), f, self._wall_ns(),
                                         watchdog=msg.watchdog))

    def _lockstep_watch(self):
        if self.finished or self.paused:
            return
        if not self.stepper.started:
            self._start()
            return
        self._do(self.stepper.poll(self._wall_ns()))

    def flush(self, timeout_s=5.0):
        """Wait until reliable subscribers acknowledged what was published (before exit)."""
        from rclpy.duration import Duration
        for pub in (self.state_pub, self.clock_pub):
            if pub is not None:
                pub.wait_for_all_acked(Duration(seconds=timeout_s))

    def _realtime_tick(self):
        if self.finished or self.paused:
            return
        if not self.stepper.started:
            self._start()
            return
        self._do(self.stepper.tick(self._wall_ns()))


def main(args=None):
    return run_node(PipePlant, args, name='pipe_plant')


if __name__ == '__main__':
    raise SystemExit(main())
