"""launch_testing: tuning a running loop with the real ROS 2 command line.

Start: paper.launch.yaml (real time at 20x, a sample every 0.5 s; duration_s:=0: until
stopped; lockstep under launch_ros is paper_record.launch.py's: a lockstep loop that
runs until stopped steps as fast as the CPU allows, ~200 samples/s, and takes the CPU
the `ros2` calls need. Not 50x: in a full `make test` at load ~10 the controller's
answers came later than the 0.3 s watchdog of the commander, the loop overshot to the
110 C trip and never settled). Active tests,
each with the real `ros2` verbs (--no-daemon, retried to a deadline while discovery
completes):
- `ros2 node list` shows the plant, the controller and the commander;
- `ros2 param set /ladrc_controller setpoint_c 150.0` (above the 110 C trip) is
  refused with the node's reason and nothing changes; `... 60` (an integer, which the
  node takes as 60.0 for its double parameter, docs/running.md) is accepted;
  `ros2 param get` shows 60.0; the loop settles at 60 C;
- `ros2 topic echo --once` of /ladrc_controller/state and /clock prints the
  current value (the newest sample), not the oldest of a history.
Post-shutdown: every exit code 0.
"""

import re
import subprocess
import time
import unittest

import launch_testing
import launch_testing.asserts
import pytest

from realtools import paper_test_description  # noqa: E402  (the tests' helpers)
from rosgraph import Listener  # noqa: E402  (the one test harness)


@pytest.mark.launch_test
def generate_test_description():
    return paper_test_description(duration_s='0', mode='realtime', real_time_factor='20.0')


def ros2(*args, timeout_s=60):
    return subprocess.run(['ros2', *args], capture_output=True, text=True, timeout=timeout_s)


def ros2_until(args, ok, timeout_s, what):
    """Run ``ros2 ARGS`` until ``ok(result)``; the last result, or AssertionError."""
    deadline = time.monotonic() + timeout_s
    while True:
        res = ros2(*args)
        if ok(res):
            return res
        if time.monotonic() > deadline:
            raise AssertionError(f'{what}: ros2 {" ".join(args)} -> {res.returncode}\n'
                                 f'{res.stdout[-2000:]}{res.stderr[-2000:]}')
        time.sleep(0.5)


class TestTuning(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        from skintrace_msgs.msg import PlantState
        cls.graph = Listener('tuning_tester')
        cls.states = {}
        cls.graph.subscribe(PlantState, '/pipe/state',
                            lambda m: cls.states.__setitem__(m.step, m))

    @classmethod
    def tearDownClass(cls):
        cls.graph.close()

    def test_1_node_list(self):
        want = {'/pipe_plant', '/ladrc_controller', '/frequency_commander'}
        # (--spin-time is how long the CLI's own node discovers before it answers: a
        # fixed wait in ros2cli's DirectNode; short, since ros2_until retries anyway)
        ros2_until(['node', 'list', '--no-daemon', '--spin-time', '1'],
                   lambda r: r.returncode == 0 and want <= set(r.stdout.split()), 90,
                   'the three nodes in ros2 node list')

    def test_2_param_set_above_trip_refused_integer_widened(self):
        self.graph.spin_until(lambda: len(self.states) > 20, 120, '20 samples')
        get = ['param', 'get', '--no-daemon', '/ladrc_controller', 'setpoint_c']
        answered = lambda r: 'value is' in r.stdout  # noqa: E731 (a run that found the node)
        res = ros2_until(['param', 'set', '--no-daemon', '/ladrc_controller', 'setpoint_c',
                          '150.0'], lambda r: 'Set' in r.stdout + r.stderr, 60, 'set 150.0')
        self.assertIn('Setting parameter failed', res.stdout + res.stderr)
        self.assertIn('trip', res.stdout + res.stderr)
        res = ros2_until(get, answered, 60, 'get')
        # nothing changed: still the launch file's 80.0 (each ros2 call starts Python and
        # the CLI, ~2-4 s: no separate get before the set, which retries to a deadline)
        self.assertIn('Double value is: 80.0', res.stdout)
        res = ros2_until(['param', 'set', '--no-daemon', '/ladrc_controller', 'setpoint_c',
                          '60'], lambda r: 'Set' in r.stdout + r.stderr, 60,
                         'set 60')
        self.assertIn('Set parameter successful', res.stdout + res.stderr)
        res = ros2_until(get, answered, 60, 'get')
        self.assertIn('Double value is: 60.0', res.stdout)
        self.graph.spin_until(
            lambda: abs(self.states[max(self.states)].true_temperature_c - 60.0) <= 0.02 * 60.0,
            240, 'the loop to settle within 2 % of 60 C')

    def test_3_topic_echo_once_prints_the_current_value(self):
        # /clock keeps only its current value; the state topics keep a transient-local
        # history of 1000 (a recorder that lags loses nothing), so the current value of
        # those is the next sample: --qos-durability volatile
        for topic, field, qos in (('/ladrc_controller/state', 'header.stamp',
                                   ['--qos-durability', 'volatile']), ('/clock', 'clock', [])):
            self.graph.spin_until(lambda: len(self.states) > 30, 120, '30 samples')
            before = max(self.states)
            res = ros2_until(['topic', 'echo', '--once', '--no-daemon', '--spin-time', '1.5']
                             + qos + ['--field', field, topic],
                             lambda r: r.returncode == 0 and 'nanosec' in r.stdout, 60,
                             f'one {topic} message')
            # the message's YAML, without what echo adds on stdout (a lost-message notice)
            sec = int(re.search(r'^sec: (\d+)$', res.stdout, re.M).group(1))
            nanosec = int(re.search(r'^nanosec: (\d+)$', res.stdout, re.M).group(1))
            t_s = sec + nanosec * 1e-9
            # the newest sample when echo started, or one taken while it ran (without
            # --qos-durability volatile the state topic would print its oldest retained)
            step = round(t_s / 10.0)
            self.assertGreaterEqual(step, before - 2, (topic, t_s, before))
            # and no sample from the future: this node sees it too once it has caught up
            self.graph.spin_until(lambda: max(self.states) + 2 >= step, 30,
                                  f'the sample echo printed ({step}) on /pipe/state')


@launch_testing.post_shutdown_test()
class TestAfterShutdown(unittest.TestCase):

    def test_every_process_exited_cleanly(self, proc_info):
        launch_testing.asserts.assertExitCodes(proc_info)
