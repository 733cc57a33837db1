"""launch_testing: kill and restart under `ros2 launch`: SIGKILL the controller of
paper.launch.yaml (real time, 20x, duration_s:=0, i.e. until stopped; the integer 0
is a double by the launch file's `type: float`); launch respawns it after its
respawn_delay and the loop goes on: the plant keeps stepping, the commander's
watchdog answers the silence with 0 Hz, the new controller process commands again.
Post-shutdown: every process (the respawned controller included) exits 0 on SIGINT.
"""

import os
import signal
import unittest

import launch_testing
import launch_testing.asserts
import psutil
import pytest

from realtools import paper_test_description  # noqa: E402  (the tests' helpers)
from rosgraph import Listener  # noqa: E402  (the one test harness)


@pytest.mark.launch_test
def generate_test_description():
    return paper_test_description(duration_s='0', mode='realtime', real_time_factor='20.0')


def controller_pids():
    """PIDs of the ladrc_controller processes this launch started (its children)."""
    me = psutil.Process()
    return [p.pid for p in me.children(recursive=True)
            if any(a.endswith('/ladrc_controller') for a in p.cmdline()[:2])]


class TestRespawn(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        from skintrace_msgs.msg import ControllerState, FrequencyCommand, PlantState
        cls.graph = Listener('respawn_tester')
        cls.states = cls.graph.subscribe(PlantState, '/pipe/state')
        cls.ctrl = cls.graph.subscribe(ControllerState, '/ladrc_controller/state')
        cls.freqs = cls.graph.subscribe(FrequencyCommand, '/heating/frequency')

    @classmethod
    def tearDownClass(cls):
        cls.graph.close()

    def test_sigkill_controller_is_respawned_and_the_loop_goes_on(self):
        wait = self.graph.spin_until
        # five samples acted on (mode 'run'): states of a controller still waiting for its
        # link (mode 'wait_link') do not count: killed then, it never sent the commander
        # a request, and a watchdog that never had one has nothing to time out
        wait(lambda: sum(s.mode == 'run' for s in self.ctrl) >= 5 and controller_pids(), 120,
             'five controller states in mode run')
        old = controller_pids()
        self.assertEqual(len(old), 1, old)
        # the killed controller's last states may still be on their way: the respawned
        # one's are those stamped after every state seen before the kill
        last_ns = max(s.header.stamp.sec * 10**9 + s.header.stamp.nanosec for s in self.ctrl)
        os.kill(old[0], signal.SIGKILL)
        wait(lambda: any(f.watchdog and f.frequency_hz == 0.0 for f in self.freqs), 60,
             'the commander watchdog to command 0 Hz')
        wait(lambda: controller_pids() and controller_pids() != old, 60,
             'launch to respawn the controller')
        wait(lambda: sum(s.header.stamp.sec * 10**9 + s.header.stamp.nanosec > last_ns
                         for s in self.ctrl) > 5, 120,
             'the respawned controller to publish its state')
        steps = [s.step for s in self.states]
        self.assertEqual(steps, list(range(steps[0], steps[0] + len(steps))))


@launch_testing.post_shutdown_test()
class TestAfterShutdown(unittest.TestCase):

    def test_every_process_exited_cleanly(self, proc_info):
        launch_testing.asserts.assertExitCodes(proc_info)
