"""``pipe_plant``: the simulated pipe as a ROS 2 node (a thin shell over
:class:`skintrace_plant.simulator.PlantSimulator`).

Publishes
    ``/clock`` (rosgraph_msgs/Clock): the plant owns sim time, t_k = k h.
    ``/pipe/temperature`` (sensor_msgs/Temperature, sensor-data QoS): the
    measured temperature at t_k, stamped t_k.
    ``/pipe/state`` (skintrace_msgs/PlantState, reliable): ground truth of each
    completed sample.
    ``/heating/applied`` (skintrace_msgs/AppliedHeating, reliable, transient
    local): what the converter really applied over each sample interval
    [t_k, t_k + h), stamped t_k, published before sample k+1; and once at
    construction the converter's idle state (step 0, ``sample_period_s`` 0,
    0 Hz), so a controller that (re)starts knows the applied power before it
    acts. The controller's observer and every restart use it.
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
"""

import math

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.task import Future
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Temperature
from skintrace_msgs.msg import AppliedHeating, FrequencyCommand, PlantState

from skintrace_infra.node_main import run_node
from skintrace_infra.params import ParameterValidator, declare, declare_all
from skintrace_infra.qos import CLOCK_QOS, COMMAND_QOS, STATE_QOS
from skintrace_infra.stamps import ns_to_time, seconds_to_ns, time_to_ns

from .plant_params import PIPE_PLANT
from .presets import get_preset
from .simulator import PlantConfig, PlantSimulator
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
        resume_step = v['resume_step']
        resume_t, resume_p = v['resume_temperature_c'], v['resume_power_w']

        self.config = PlantConfig.from_node_parameters(dict(v, preset=self.preset_name))
        self.sim = PlantSimulator(self.config, preset=preset)
        if resume_step >= 0:
            self.sim.resume(resume_step, resume_t, resume_p)
        self.h_ns = seconds_to_ns(self.h)
        self.max_steps = int(round(self.duration_s / self.h)) if self.duration_s > 0 else None
        self.finished = False
        self.done = Future()

        ParameterValidator(self, P, apply=self._apply_params)

        self.clock_pub = self.create_publisher(ClockMsg, '/clock', CLOCK_QOS) if self.publish_clock else None
        self.temp_pub = self.create_publisher(Temperature, 'pipe/temperature', qos_profile_sensor_data)
        self.state_pub = self.create_publisher(PlantState, 'pipe/state', STATE_QOS)
        self.applied_pub = self.create_publisher(AppliedHeating, 'heating/applied', STATE_QOS)
        self.cmd_sub = self.create_subscription(FrequencyCommand, 'heating/frequency',
                                                self._on_command, COMMAND_QOS)
        self.wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.last_command = None          # newest FrequencyCommand (realtime mode, and hold)
        self.last_command_step = 0
        self.cmd_watchdog_tripped = False
        self.pending = {}                 # lockstep: stamp_ns -> frequency for a future step
        self.waiting_since_ns = None
        self.warned = False
        self.timeouts = 0
        self.started = False
        self.last_command_stamp_ns = None   # stamp of the command applied last
        self.last_applied = None            # the newest AppliedHeating
        self.diagnostics = DiagnosticsPublisher(self, self._diagnostic_status)
        self._publish_applied(None)         # the converter's idle state, before any interval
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

    def _start(self):
        """Publish sample 0, once the temperature publisher has its subscribers."""
        if self.started:
            return
        if self.temp_pub.get_subscription_count() < self.min_temp_subs:
            return   # retried by the timer
        self.started = True
        self._publish_sample()

    # --- parameters -----------------------------------------------------------
    def _apply_params(self, changes):
        if 'sensor_nan_samples' in changes:
            self.sensor_nan_samples = int(changes['sensor_nan_samples'])
        if 'command_watchdog_periods' in changes:
            self.cmd_watchdog = float(changes['command_watchdog_periods'])
        if 'min_temperature_subscribers' in changes:
            self.min_temp_subs = int(changes['min_temperature_subscribers'])
        if 'paused' in changes:
            self.paused = bool(changes['paused'])
            if not self.paused:
                self._start()
            elif self.mode == 'lockstep':
                self.get_logger().info('paused')
        if 'flow_velocity_m_s' in changes:
            self.sim.set_flow_velocity(changes['flow_velocity_m_s'])
        if 'command_timeout_s' in changes:
            self.timeout_s = float(changes['command_timeout_s'])
        if 'republish_period_s' in changes:
            self.republish_s = float(changes['republish_period_s'])
        if 'real_time_factor' in changes:
            self.rtf = float(changes['real_time_factor'])
            if self.mode == 'realtime':
                self.timer.cancel()
                self.destroy_timer(self.timer)
                self.timer = self.create_timer(self.h / self.rtf, self._realtime_tick, clock=self.wall)

    # --- publishing --------------------------------------------------------------
    def stamp_ns(self, step=None):
        return (self.sim.step_index if step is None else step) * self.h_ns

    def _emit(self):
        """Publish /clock = t_k and the measurement stamped t_k."""
        t = ns_to_time(self.stamp_ns())
        if self.clock_pub is not None:
            self.clock_pub.publish(ClockMsg(clock=t))
        msg = Temperature()
        msg.header.stamp = t
        msg.header.frame_id = 'pipe'
        msg.temperature = float(self.sim.measurement())
        if self.sensor_nan_samples > 0:
            if self.stamp_ns() != getattr(self, '_nan_stamp', None):   # once per sample
                self._nan_stamp = self.stamp_ns()
                self.sensor_nan_samples -= 1
            msg.temperature = float('nan')
        msg.variance = float(self.config.noise_std_c) ** 2
        self.temp_pub.publish(msg)
        self.last_publish_ns = self.wall.now().nanoseconds

    def _publish_sample(self):
        self._emit()
        self.waiting_since_ns = self.last_publish_ns
        self.warned = False

    def _publish_applied(self, rec, command_stamp_ns=None, watchdog=False):
        """``/heating/applied`` for the interval ``rec`` covered (None: the idle state
        at construction, before any interval: 0 Hz, ``sample_period_s`` 0)."""
        msg = AppliedHeating()
        msg.header.frame_id = 'pipe'
        if rec is None:
            msg.header.stamp = ns_to_time(self.stamp_ns())
            msg.step = self.sim.step_index
            msg.sample_period_s = 0.0
            msg.frequency_hz = 0.0
            msg.power_w = float(self.sim.nonlinearity.power_w(0.0))
            msg.commanded_frequency_hz = float('nan')
        else:
            msg.header.stamp = ns_to_time(rec.step * self.h_ns)
            msg.step = rec.step
            msg.sample_period_s = float(self.h)
            msg.frequency_hz = float(rec.frequency_hz)
            msg.power_w = float(rec.power_w)
            msg.commanded_frequency_hz = float(rec.commanded_frequency_hz)
            msg.limited = bool(rec.clipped)
        msg.command_received = command_stamp_ns is not None
        msg.command_stamp_ns = int(command_stamp_ns or 0)
        msg.watchdog = bool(watchdog)
        self.applied_pub.publish(msg)
        self.last_applied = msg
        if rec is not None:
            self.diagnostics.update()

    def _diagnostic_status(self):
        a = self.last_applied
        return converter_status(
            self.get_name(), self.diagnostics.circuit, started=self.started,
            watchdog=self.cmd_watchdog_tripped, waiting_command=self.warned,
            frequency_hz=a.frequency_hz if a is not None else 0.0,
            power_w=a.power_w if a is not None else 0.0,
            temperature_c=self.sim.true_temperature_c(), limited=bool(a.limited) if a else False,
            command_timeouts=self.timeouts, stamp_s=self.stamp_ns() * 1e-9)

    def _advance(self, frequency_hz, timed_out=False, command_stamp_ns=None, watchdog=False):
        rec = self.sim.step(frequency_hz)
        # what the converter applied over [t_k, t_k + h), before sample k+1 (the
        # controller needs it to process that sample)
        self._publish_applied(rec, command_stamp_ns, watchdog)
        st = PlantState()
        st.header.stamp = ns_to_time(rec.step * self.h_ns)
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
        st.command_timeout = timed_out
        if rec.clipped:
            self.get_logger().warn(f'command {rec.commanded_frequency_hz:g} Hz clipped to '
                                   f'{rec.frequency_hz:g} Hz', throttle_duration_sec=10.0)
        if self.max_steps is not None and self.sim.step_index >= self.max_steps:
            self.state_pub.publish(st)
            self.finished = True
            self.done.set_result(self.sim.step_index)
            self.get_logger().info(f'duration {self.duration_s:g} s reached after '
                                   f'{self.sim.step_index} steps')
            return
        # the next sample first (the loop waits for it), the record of this step after
        self._publish_sample()
        self.state_pub.publish(st)

    # --- commands ------------------------------------------------------------------
    def _valid_frequency(self, msg):
        f = msg.frequency_hz
        if not math.isfinite(f):
            self.get_logger().warn(f'ignoring non-finite frequency command {f!r}',
                                   throttle_duration_sec=5.0)
            return None
        return f

    def _on_command(self, msg):
        if self.finished or not self.started:
            return
        f = self._valid_frequency(msg)
        if f is None:
            return
        if self.mode != 'lockstep':
            stamp = time_to_ns(msg.header.stamp)
            if self.last_command_stamp_ns is not None and stamp < self.last_command_stamp_ns:
                return   # an older command overtaken by a newer one
            self.last_command_stamp_ns = stamp
            # the watchdog counts from the sample the command answers, not from its
            # arrival: 0 Hz within command_watchdog_periods of the controller's last
            # answer, however late the answers come
            self.last_command_step = min(self.sim.step_index, stamp // self.h_ns)
        else:
            self.last_command_step = self.sim.step_index
        self.last_command = f
        if self.mode != 'lockstep':
            fresh = self.sim.step_index - self.last_command_step < self.cmd_watchdog
            if self.cmd_watchdog_tripped and fresh:
                self.cmd_watchdog_tripped = False
                self.get_logger().info('frequency commands are back')
            return
        stamp = time_to_ns(msg.header.stamp)
        current = self.stamp_ns()
        if self.paused:
            if stamp >= current:
                self.pending[stamp] = f
            return
        if stamp == current:
            self._advance(f, command_stamp_ns=stamp)
            # a command for the next step may already be waiting (re-ordering)
            while not self.finished and self.stamp_ns() in self.pending:
                k_ns = self.stamp_ns()
                self._advance(self.pending.pop(k_ns), command_stamp_ns=k_ns)
        elif stamp > current:
            self.pending[stamp] = f
        # stamps < current are duplicates of answered samples: ignored

    def _lockstep_watch(self):
        if self.finished or self.paused:
            return
        if not self.started:
            self._start()
            return
        if self.stamp_ns() in self.pending:  # arrived while paused
            k_ns = self.stamp_ns()
            self._advance(self.pending.pop(k_ns), command_stamp_ns=k_ns)
            return
        now = self.wall.now().nanoseconds
        waited_s = (now - self.waiting_since_ns) * 1e-9
        if waited_s > self.timeout_s and not self.warned:
            self.timeouts += 1
            self.warned = True
            self.get_logger().warn(
                f'no frequency command for t = {self.stamp_ns() * 1e-9:g} s after '
                f'{waited_s:.2f} s wall time; holding the loop (sim time stopped)')
            self.diagnostics.update()
        if (now - self.last_publish_ns) * 1e-9 >= self.republish_s:
            self._emit()

    def flush(self, timeout_s=5.0):
        """Wait until reliable subscribers acknowledged what was published (before exit)."""
        from rclpy.duration import Duration
        for pub in (self.state_pub, self.clock_pub):
            if pub is not None:
                pub.wait_for_all_acked(Duration(seconds=timeout_s))

    def _realtime_tick(self):
        if self.finished or self.paused:
            return
        if not self.started:
            self._start()
            return
        f = 0.0 if self.last_command is None else self.last_command
        stale = self.sim.step_index - self.last_command_step >= self.cmd_watchdog
        if self.last_command is not None and stale:
            if not self.cmd_watchdog_tripped:
                self.get_logger().warn(f'no frequency command for {self.cmd_watchdog:g} sample '
                                       'periods: converter to 0 Hz')
                self.cmd_watchdog_tripped = True
            f = 0.0
        fresh = self.last_command is not None and not stale
        self._advance(f, timed_out=not fresh,
                      command_stamp_ns=self.last_command_stamp_ns if fresh else None,
                      watchdog=self.last_command is not None and stale)


def main(args=None):
    return run_node(PipePlant, args, name='pipe_plant')


if __name__ == '__main__':
    raise SystemExit(main())
