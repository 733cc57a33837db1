"""launch_testing: paper.launch.yaml recording, as `ros2 launch` runs it.

Start: the four nodes of paper.launch.yaml with record:=true. Ready: at once
(ReadyToTest); the active tests wait with deadlines. Run: lockstep, 30 samples.
Exit: the plant ends at duration_s and its on_exit: shutdown ends the launch by
itself. Post-shutdown: every exit code 0 (SIGINT), and the recorder's bag complete
(every topic, every sample, from sample 0: the plant waited for the recorder's
temperature subscription), decoded by mcap-ros2-support. Run by tests/test_launch_testing.py (`launch_test`), with
ROS_DOMAIN_ID and SKINTRACE_LT_DIR (a scratch folder) from it.
"""

import os
import pathlib
import unittest

import launch_testing
import launch_testing.asserts
import pytest

from realtools import paper_test_description  # noqa: E402  (the tests' helpers)
from rosgraph import mcap_stamps  # noqa: E402  (the one test harness)

STEPS = 30
H_S = 10.0
OUT = pathlib.Path(os.environ.get('SKINTRACE_LT_DIR', '/tmp/skintrace-lt')) / 'paper_record'
TOPICS = ('/pipe/temperature', '/pipe/state', '/heating/power', '/heating/frequency',
          '/ladrc_controller/state', '/clock')


@pytest.mark.launch_test
def generate_test_description():
    bag = OUT / 'bag'
    return paper_test_description(duration_s=repr(STEPS * H_S), record='true',
                                  record_dir=str(bag)), {'bag': bag}


class TestRun(unittest.TestCase):

    def test_plant_reaches_its_duration_and_ends(self, proc_output):
        # the plant's own line, then its exit: its on_exit: shutdown ends the launch
        proc_output.assertWaitFor(f'duration {STEPS * H_S:g} s reached after {STEPS} steps',
                                  process='pipe_plant', timeout=240, stream='stderr')
        self.proc_info.assertWaitForShutdown('pipe_plant', timeout=30)


@launch_testing.post_shutdown_test()
class TestAfterShutdown(unittest.TestCase):

    def test_every_process_exited_cleanly(self, proc_info):
        launch_testing.asserts.assertExitCodes(proc_info)

    def test_bag_is_complete(self, bag):
        # decoded message by message with mcap-ros2-support (independent of the project's
        # bag layer): every topic holds every sample 0..STEPS-1 by its stamp (a lockstep
        # sample still waiting for its command after republish_period_s is published, and
        # answered, again: a second copy with the same stamp is the loop's, not a loss)
        stamps = {t: set(v) for t, v in mcap_stamps(bag).items()}
        want = {int(k * H_S * 1e9) for k in range(STEPS)}
        self.assertEqual({t: sorted(stamps.get(t, ())) for t in TOPICS},
                         {t: sorted(want) for t in TOPICS})
