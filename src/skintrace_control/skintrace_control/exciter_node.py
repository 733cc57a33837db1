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

from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rclpy.task import Future
from sensor_msgs.msg import Temperature
from skintrace_msgs.msg import FrequencyCommand
from skintrace_infra.node_main import run_node
from skintrace_infra.params import check_envelope, declare_all
from skintrace_infra.qos import COMMAND_PUB_QOS
from skintrace_infra.stamps import time_to_ns

from .exciter_params import EXCITER
from .experiment import Experiment, ExperimentConfig


class Exciter(Node):
    """See the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('exciter', **kwargs)
        v = declare_all(self, EXCITER)
        check_envelope(self, EXCITER)   # all read-only: judged once, at the start
        cfg = ExperimentConfig(kind=v['experiment'], sample_period_s=v['sample_period_s'],
                               f_max_hz=v['f_max_hz'], setpoint_c=v['setpoint_c'],
                               max_temperature_c=v['max_temperature_c'],
                               max_samples=v['max_samples'], seed=v['seed'])
        self.status_file = v['status_file']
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
            # the experiment ends when this node exits, and with it the commands' history:
            # wait until every reliable reader (the plant, the bag recorder) acknowledged
            # them (a recorder lagging under load lost the last 12 commands of an
            # experiment, and the identification then held the last one recorded)
            if not self.pub.wait_for_all_acked(Duration(seconds=5.0)):
                self.get_logger().warning('not every reader acknowledged the experiment\'s '
                                          'commands within 5 s')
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
