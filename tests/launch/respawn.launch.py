"""launch_testing: kill and restart under `ros2 launch`: SIGKILL the controller of
paper.launch.yaml (real time, 20x, duration_s:=0, i.e. until stopped; the integer 0
is a double by the launch file's `type: float`); launch respawns it after its
respawn_delay and the loop goes on: the plant keeps stepping, the commander's
watchdog answers the silence with 0 Hz, the new controller process commands again.
Post-shutdown: every process (the respawned controller included) exits 0 on SIGINT.
"""

import os
import signal
import sys
import unittest

from ament_index_python.packages import get_package_share_directory
import launch
from launch.actions import IncludeLaunchDescription
from launch.launch_description_sources import AnyLaunchDescriptionSource
import launch_testing
import launch_testing.actions
import launch_testing.asserts
import psutil
import pytest

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from rosgraph import wait_for  # noqa: E402  (the one test harness)


@pytest.mark.launch_test
def generate_test_description():
    paper = os.path.join(get_package_share_directory('skintrace_bringup'), 'launch',
                         'paper.launch.yaml')
    return launch.LaunchDescription([
        IncludeLaunchDescription(AnyLaunchDescriptionSource(paper), launch_arguments={
            'duration_s': '0', 'mode': 'realtime', 'real_time_factor': '20.0'}.items()),
        launch_testing.actions.ReadyToTest(),
    ])


def controller_pids():
    """PIDs of the ladrc_controller processes this launch started (its children)."""
    me = psutil.Process()
    return [p.pid for p in me.children(recursive=True)
            if any(a.endswith('/ladrc_controller') for a in p.cmdline()[:2])]


class TestRespawn(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from skintrace_bringup.graph import STATE_READER_QOS
        from skintrace_msgs.msg import ControllerState, FrequencyCommand, PlantState
        cls.rclpy = rclpy
        cls.ctx = rclpy.Context()
        rclpy.init(context=cls.ctx)
        cls.node = rclpy.create_node('respawn_tester', context=cls.ctx)
        cls.ex = SingleThreadedExecutor(context=cls.ctx)
        cls.ex.add_node(cls.node)
        cls.states, cls.ctrl, cls.freqs = [], [], []
        cls.node.create_subscription(PlantState, '/pipe/state', cls.states.append, STATE_READER_QOS)
        cls.node.create_subscription(ControllerState, '/ladrc_controller/state', cls.ctrl.append,
                                     STATE_READER_QOS)
        cls.node.create_subscription(FrequencyCommand, '/heating/frequency', cls.freqs.append,
                                     STATE_READER_QOS)

    @classmethod
    def tearDownClass(cls):
        cls.ex.shutdown()
        cls.node.destroy_node()
        cls.rclpy.try_shutdown(context=cls.ctx)

    def wait(self, pred, timeout_s, what):
        wait_for(pred, timeout_s, spin=lambda: self.ex.spin_once(timeout_sec=0.05), what=what)

    def test_sigkill_controller_is_respawned_and_the_loop_goes_on(self):
        # five samples acted on (mode 'run'): states of a controller still waiting for its
        # link (mode 'wait_link') do not count: killed then, it never sent the commander
        # a request, and a watchdog that never had one has nothing to time out
        self.wait(lambda: sum(s.mode == 'run' for s in self.ctrl) >= 5 and controller_pids(),
                  120, 'five controller states in mode run')
        old = controller_pids()
        self.assertEqual(len(old), 1, old)
        # the killed controller's last states may still be on their way: the respawned
        # one's are those stamped after every state seen before the kill
        last_ns = max(s.header.stamp.sec * 10**9 + s.header.stamp.nanosec for s in self.ctrl)
        os.kill(old[0], signal.SIGKILL)
        self.wait(lambda: any(f.watchdog and f.frequency_hz == 0.0 for f in self.freqs), 60,
                  'the commander watchdog to command 0 Hz')
        self.wait(lambda: controller_pids() and controller_pids() != old, 60,
                  'launch to respawn the controller')
        self.wait(lambda: sum(s.header.stamp.sec * 10**9 + s.header.stamp.nanosec > last_ns
                              for s in self.ctrl) > 5, 120,
                  'the respawned controller to publish its state')
        steps = [s.step for s in self.states]
        self.assertEqual(steps, list(range(steps[0], steps[0] + len(steps))))


@launch_testing.post_shutdown_test()
class TestAfterShutdown(unittest.TestCase):

    def test_every_process_exited_cleanly(self, proc_info):
        launch_testing.asserts.assertExitCodes(proc_info)
