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

from ament_index_python.packages import get_package_share_directory
import launch
from launch.actions import IncludeLaunchDescription
from launch.launch_description_sources import AnyLaunchDescriptionSource
import launch_testing
import launch_testing.actions
import launch_testing.asserts
import pytest

STEPS = 30
H_S = 10.0
OUT = pathlib.Path(os.environ.get('SKINTRACE_LT_DIR', '/tmp/skintrace-lt')) / 'paper_record'
TOPICS = ('/pipe/temperature', '/pipe/state', '/heating/power', '/heating/frequency',
          '/ladrc_controller/state', '/clock')


@pytest.mark.launch_test
def generate_test_description():
    paper = os.path.join(get_package_share_directory('skintrace_bringup'), 'launch',
                         'paper.launch.yaml')
    bag = OUT / 'bag'
    return launch.LaunchDescription([
        IncludeLaunchDescription(AnyLaunchDescriptionSource(paper), launch_arguments={
            'duration_s': repr(STEPS * H_S), 'record': 'true', 'record_dir': str(bag)}.items()),
        launch_testing.actions.ReadyToTest(),
    ]), {'bag': bag}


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
        from mcap.reader import make_reader
        from mcap_ros2.decoder import DecoderFactory
        stamps = {}
        (path,) = pathlib.Path(bag).glob('*.mcap')
        with open(path, 'rb') as fh:
            reader = make_reader(fh, decoder_factories=[DecoderFactory()])
            for _schema, channel, _msg, decoded in reader.iter_decoded_messages():
                st = decoded.clock if channel.topic == '/clock' else decoded.header.stamp
                stamps.setdefault(channel.topic, set()).add(st.sec * 10**9 + st.nanosec)
        want = {int(k * H_S * 1e9) for k in range(STEPS)}
        self.assertEqual({t: sorted(stamps.get(t, ())) for t in TOPICS},
                         {t: sorted(want) for t in TOPICS})
