"""``exciter``: the commissioning experiment as a ROS 2 node (a thin shell over
:class:`skintrace_control.experiment.Experiment`).

It takes the controller's and the commander's place for the experiment:
subscribes ``/pipe/temperature`` (sensor-data QoS) and publishes
``/heating/frequency`` (FrequencyCommand, stamped with the sample it answers,
``expected_power_w`` NaN: the static curve is not known yet). A repeated
sample (same stamp: the lockstep plant re-publishing while it waits) gets the
cached command. When the experiment ends (done, or aborted: the limit
reached, no response) it commands 0 Hz for the sample, writes its status as
JSON to ``status_file`` (written to a temporary name and renamed) and exits
with code 0; the commissioning CLI then stops the graph.
"""

import json
import math
import os

from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rclpy.task import Future
from sensor_msgs.msg import Temperature
from skintrace_msgs.msg import FrequencyCommand
from skintrace_infra.rosutil import COMMAND_PUB_QOS, declare, run_node, time_to_ns

from .experiment import EXPERIMENTS, Experiment, ExperimentConfig


class Exciter(Node):
    """See the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('exciter', **kwargs)
        cfg = ExperimentConfig(
            kind=declare(self, 'experiment', 'open_loop', 'Open loop (multi-level signal) or '
                         'closed loop (conservative PI with a PRBS dither)', choices=EXPERIMENTS,
                         read_only=True),
            sample_period_s=declare(self, 'sample_period_s', 10.0, 'Sample period h', 's',
                                    0.001, 3600.0, read_only=True),
            f_max_hz=declare(self, 'f_max_hz', 300.0, 'Converter frequency limit', 'Hz', 1.0,
                             10000.0, read_only=True),
            setpoint_c=declare(self, 'setpoint_c', 80.0, 'Operating temperature', 'degC',
                               -20.0, 200.0, read_only=True),
            max_temperature_c=declare(self, 'max_temperature_c', 90.0,
                                      'Limit: reaching it aborts the experiment (0 Hz)', 'degC',
                                      -20.0, 250.0, read_only=True),
            max_samples=declare(self, 'max_samples', 150, 'Length of the experiment',
                                'samples', 30, 100000, read_only=True),
            seed=declare(self, 'seed', 0, 'Seed of the level order and the dither', lo=0,
                         hi=2**31 - 1, read_only=True))
        self.status_file = declare(self, 'status_file', '', 'Where the status JSON goes at the end',
                                   read_only=True)
        self.exp = Experiment(cfg)
        self.done = Future()
        self.last_stamp = None
        self.last_cmd = None
        self.pub = self.create_publisher(FrequencyCommand, 'heating/frequency', COMMAND_PUB_QOS)
        self.create_subscription(Temperature, 'pipe/temperature', self._on_temperature,
                                 qos_profile_sensor_data)
        self.get_logger().info(f'exciter: {cfg}')

    def _on_temperature(self, msg):
        stamp = time_to_ns(msg.header.stamp)
        if self.last_stamp is not None and stamp <= self.last_stamp:
            if stamp == self.last_stamp and self.last_cmd is not None:
                self.pub.publish(self.last_cmd)
            return
        f = self.exp.update(msg.temperature)
        cmd = FrequencyCommand()
        cmd.header = msg.header
        cmd.frequency_hz = float(f)
        cmd.expected_power_w = math.nan
        cmd.requested_power_w = math.nan
        cmd.limited = False
        cmd.watchdog = False
        self.last_stamp, self.last_cmd = stamp, cmd
        self.pub.publish(cmd)
        if self.exp.finished and not self.done.done():
            st = self.exp.status()
            if self.exp.phase == 'aborted':
                self.get_logger().error(f'experiment aborted: {self.exp.reason}')
            else:
                self.get_logger().info(f'experiment done after {self.exp.k} samples')
            if self.status_file:
                tmp = self.status_file + '.tmp'
                with open(tmp, 'w', encoding='utf-8') as fh:
                    json.dump(st, fh)
                os.replace(tmp, self.status_file)
            self.done.set_result(True)


def main(args=None):
    return run_node(Exciter, args, name='exciter')


if __name__ == '__main__':
    raise SystemExit(main())
