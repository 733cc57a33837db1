"""``pipe_plant``: the simulated pipe as a ROS 2 node (a thin shell over
:class:`skintrace_plant.simulator.PlantSimulator`).

Publishes
    ``/clock`` (rosgraph_msgs/Clock): the plant owns sim time, t_k = k h.
    ``/pipe/temperature`` (sensor_msgs/Temperature, sensor-data QoS): measured at t_k.
    ``/pipe/state`` (skintrace_msgs/PlantState, reliable): ground truth per sample.
    ``/pipe/flow`` (skintrace_msgs/FlowMeasurement): the flow over sample k, stamped t_k.
    ``/heating/applied`` (AppliedHeating): each interval applied, current, leakage, enable.
    ``/limiter/inputs`` (skintrace_msgs/LimiterInputs): the limiter's own sensor at
    t_k and the converter's readings of the interval before.
Subscribes
    ``/heating/frequency`` (skintrace_msgs/FrequencyCommand, reliable);
    ``/heating/enable`` (skintrace_msgs/HeatingEnable): the limiter's enable lease
    (honoured when ``enable_lease_beats`` > 0; :mod:`skintrace_plant.converter`).

Modes (parameter ``mode``, :mod:`skintrace_plant.stepper` has the details):
``lockstep`` waits for the command (and the enable beat) stamped t_k, applies it over
[t_k, t_k + h) and advances: deterministic. ``realtime`` ticks every h / real_time_factor.

The sequencing (publish, apply, advance, warn) is the pure :class:`.stepper.PlantStepper`, the
converter's enable, readings and faults the pure :class:`.converter.Converter`, the messages
:mod:`.plant_messages`; this node keeps parameters, topics and timers and does what they say.
"""

import math

from rclpy.clock import Clock, ClockType
from rclpy.task import Future
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Temperature
from skintrace_msgs.msg import AppliedHeating, FlowMeasurement, FrequencyCommand, HeatingEnable
from skintrace_msgs.msg import LimiterInputs, PlantState

from skintrace_infra.node_main import run_node
from skintrace_infra.params import ParameterValidator, declare, declare_all
from skintrace_infra.qos import CLOCK_QOS, COMMAND_PUB_QOS, COMMAND_QOS, STATE_QOS
from skintrace_infra.diagnostics_ros import DiagnosticsPublisher
from skintrace_infra.enable_lease import Beat
from skintrace_infra.event_log import log_here
from skintrace_infra.stamps import ns_to_time, seconds_to_ns, time_to_ns

from . import plant_messages as pm
from .converter import Converter
from .plant_params import PIPE_PLANT
from .plant_runtime import apply_changes
from .presets import get_preset
from .simulator import PlantConfig, PlantSimulator
from .stepper import Emit, Finished, Log, PlantStepper, Record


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
        self.mode = v['mode']
        self.duration_s = v['duration_s']
        self.paused = v['paused']
        self.live = v                       # the parameters' present values (_apply_params)
        self._nan_stamp = None
        self.config = PlantConfig.from_node_parameters(dict(v, preset=self.preset_name))
        self.sim = PlantSimulator(self.config, preset=preset)
        if v['resume_step'] >= 0:   # a plant restarted beside a live loop goes on
            self.sim.resume(v['resume_step'], v['resume_temperature_c'], v['resume_power_w'],
                            v['resume_powers_w'])
        self.h_ns = seconds_to_ns(self.h)
        self.max_steps = int(round(self.duration_s / self.h)) if self.duration_s > 0 else None
        self.converter = Converter.from_node_parameters(self.sim.nonlinearity, self.h_ns, v)
        self.stepper = PlantStepper(self.sim, self.h_ns, self.mode, v['command_timeout_s'],
                                    v['republish_period_s'], v['command_watchdog_periods'],
                                    self.max_steps, converter=self.converter)
        self.stepper.set_paused(self.paused)
        self.done = Future()

        ParameterValidator(self, P, apply=self._apply_params, cross_check=preset.flow_check)

        self.clock_pub = self.create_publisher(ClockMsg, '/clock', CLOCK_QOS) if v['publish_clock'] else None
        self.temp_pub = self.create_publisher(Temperature, 'pipe/temperature', qos_profile_sensor_data)
        self.state_pub = self.create_publisher(PlantState, 'pipe/state', STATE_QOS)
        self.applied_pub = self.create_publisher(AppliedHeating, 'heating/applied', COMMAND_PUB_QOS)
        self.limiter_pub = self.create_publisher(LimiterInputs, 'limiter/inputs', COMMAND_PUB_QOS)
        self.flow_pub = self.create_publisher(FlowMeasurement, 'pipe/flow', STATE_QOS)
        self.last_applied = None
        self.diagnostics = DiagnosticsPublisher(self, self._diagnostic_status)
        self._publish_applied(None)         # the converter's idle state, before any interval
        self.cmd_sub = self.create_subscription(FrequencyCommand, 'heating/frequency',
                                                self._on_command, COMMAND_QOS)
        self.enable_sub = self.create_subscription(HeatingEnable, 'heating/enable',
                                                   self._on_enable, COMMAND_QOS)
        self.wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.timer = None
        self._retime(min(v['republish_period_s'], v['command_timeout_s']) / 2
                     if self.mode == 'lockstep' else self._period_s())
        if not self.paused:
            self._start()
        self.get_logger().info(
            f"pipe_plant: preset {self.preset_name}, h {self.h:g} s, mode {self.mode}, disturbance "
            f"{v['disturbance']}, noise {v['noise_std_c']:g} K (seed {v['noise_seed']}), v "
            f"{v['flow_velocity_m_s']:g} m/s, enable lease {v['enable_lease_beats'] or 'off'}")

    @property
    def finished(self):
        return self.stepper.finished

    def _wall_ns(self):
        return self.wall.now().nanoseconds

    def _start(self):
        """Publish sample 0, once the temperature publisher has its subscribers."""
        if self.stepper.started:
            return
        if self.temp_pub.get_subscription_count() < self.live['min_temperature_subscribers'] or (
                self.converter.enable_required and not self.limiter_pub.get_subscription_count()):
            return   # retried by the timer (with a lease: once the limiter listens)
        self._do(self.stepper.start(self._wall_ns()))

    # --- parameters -----------------------------------------------------------
    def _apply_params(self, changes):
        todo = apply_changes(changes, self.stepper, self.converter, self.sim)
        self.live.update(changes)
        self.paused = self.stepper.paused
        delay_s, realtime = self.live['start_delay_s'], self.mode == 'realtime'
        if 'start' in todo and realtime and delay_s > 0 and not self.stepper.started:
            self._retime(delay_s)   # its tick starts the plant (_timer_tick)
        elif 'start' in todo:
            self._start()
        if 'paused' in todo and not realtime:
            self.get_logger().info('paused')
        if 'retime' in todo and realtime:
            self._retime(self._period_s())

    def _period_s(self):
        return self.stepper.realtime_tick_s(self.h / self.live['real_time_factor'])

    def _retime(self, period_s):
        """The wall timer anew: its first tick one ``period_s`` from now."""
        if self.timer is not None:
            self.timer.cancel()
            self.destroy_timer(self.timer)
        self.timer = self.create_timer(period_s, self._timer_tick, clock=self.wall)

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
            elif isinstance(act, Log) and act.throttle_s > 0:   # rclpy keeps its call site
                self.get_logger().warn(act.message, throttle_duration_sec=act.throttle_s)
            elif isinstance(act, Log):
                log_here(self.get_logger(), 'warn' if act.level == 'warn' else 'info', act.message)
            elif isinstance(act, Finished):
                self.done.set_result(act.steps)
                self.get_logger().info(f'duration {self.duration_s:g} s reached after {act.steps} steps')
        for act in records:
            self.state_pub.publish(pm.plant_state_msg(act, self.sim.ambient_c))
            self.diagnostics.update()

    def _emit(self, act):
        """Publish /clock = t_k and the measurement stamped t_k."""
        if act.limiter_only:                # paused: the limiter's sensor only
            return self.limiter_pub.publish(pm.limiter_inputs_msg(act.stamp_ns, act.limiter))
        if self.clock_pub is not None:
            self.clock_pub.publish(ClockMsg(clock=ns_to_time(act.stamp_ns)))
        self.flow_pub.publish(pm.flow_msg(act.stamp_ns, self.sim.flow_reading()))
        value = act.measurement_c
        if self.live['sensor_nan_samples'] > 0:     # fault injection: a failed sensor
            if act.stamp_ns != self._nan_stamp:
                self._nan_stamp = act.stamp_ns
                self.live['sensor_nan_samples'] -= 1
            value = float('nan')
        if act.limiter is not None:         # the limiter's sample first: its beat gates the step
            self.limiter_pub.publish(pm.limiter_inputs_msg(act.stamp_ns, act.limiter))
        self.temp_pub.publish(pm.temperature_msg(act.stamp_ns, value, self.config.noise_std_c))

    def _publish_applied(self, act, diagnostics=True):
        """``/heating/applied`` of a Record (None: the idle state), then the diagnostics."""
        if act is None:
            msg = pm.idle_applied_msg(self.stamp_ns(), self.sim.step_index,
                                      self.sim.nonlinearity.power_w(0.0), self.converter)
        else:
            msg = pm.applied_msg(act, self.h)
        self.applied_pub.publish(msg)
        self.last_applied = msg
        if act is not None and diagnostics:
            self.diagnostics.update()

    def _diagnostic_status(self):
        return pm.converter_diagnostics(self.get_name(), self.diagnostics.circuit, self.stepper,
                                        self.last_applied, self.sim.true_temperature_c(),
                                        self.stamp_ns() * 1e-9)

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

    def _on_enable(self, msg):
        beat = Beat(time_to_ns(msg.header.stamp), bool(msg.enable), int(msg.sequence), msg.reason)
        self._do(self.stepper.on_beat(beat, self._wall_ns()))

    def _timer_tick(self):
        """Lockstep: pending commands, warnings, re-publication; real time: one step."""
        if self.finished or (self.paused and not self.stepper.started):
            return
        if not self.stepper.started:
            self._start()
            if self.stepper.started and self.mode == 'realtime':
                self._retime(self._period_s())   # the sample clock runs from sample 0
            return
        wall = self._wall_ns()
        self._do(self.stepper.poll(wall) if self.mode == 'lockstep' else self.stepper.tick(wall))

    def flush(self, timeout_s=5.0):
        """Wait until reliable subscribers acknowledged what was published (before exit)."""
        from rclpy.duration import Duration
        for pub in (self.state_pub, self.clock_pub):
            if pub is not None:
                pub.wait_for_all_acked(Duration(seconds=timeout_s))


def main(args=None):
    return run_node(PipePlant, args, name='pipe_plant')


if __name__ == '__main__':
    raise SystemExit(main())
