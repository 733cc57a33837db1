"""`up`'s extension hook (cli.up.UpExtension): an extension adds an argument, a
process of its own beside the launch file's nodes, a tick hook on the run loop
and a summary section, without touching up's own steps. The oracle is the run
itself: the extra process's exit code, the samples the tick hook counted against
the summary's step count."""

import argparse
import sys

import pytest

pytest.importorskip('rclpy')

from skintrace_bringup.cli import up  # noqa: E402
from skintrace_bringup.launch_file import NodeSpec  # noqa: E402

from rosgraph import fresh_domain_id  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.graph]

#: a process that runs until SIGINT and then exits 0 (the runner's stop)
SLEEPER = ('import signal, sys, time; signal.signal(signal.SIGINT, lambda *a: sys.exit(0)); '
           'time.sleep(600)')


class Counting(up.UpExtension):
    def __init__(self):
        self.ticks, self.seen = 0, 0

    def add_arguments(self, parser):
        parser.add_argument('--count-label', default='counted')

    def extra_specs(self, args, info):
        # any executable of the workspace, run through a prefix that replaces it
        return [NodeSpec(package='skintrace_bringup', executable='bag_recorder',
                         name='extra_sleeper', prefix=[sys.executable, '-c', SLEEPER])]

    def attach(self, args, session):
        def tick(s):
            self.ticks += 1
            self.seen = max(self.seen, len(s.circuits[0]['states']))
        session.tick_hooks.append(tick)

    def summary(self, args, session):
        return {args.count_label: {'ticks': self.ticks, 'samples_seen': self.seen}}

    def table_rows(self, summary):
        return [('ticks', summary['counted']['ticks'], '')]


def test_an_extension_adds_a_process_a_tick_hook_and_a_summary_section(tmp_path, monkeypatch,
                                                                      capsys):
    monkeypatch.setenv('ROS_DOMAIN_ID', str(fresh_domain_id()))
    ext = Counting()
    monkeypatch.setattr(up, 'EXTENSIONS', [ext])
    parser = argparse.ArgumentParser()
    up.add_arguments(parser)
    args = parser.parse_args(['--duration-s', '300', '--log-dir', str(tmp_path / 'logs')])
    assert args.count_label == 'counted'
    assert up.run(args) == 0
    out = capsys.readouterr().out
    assert 'ticks' in out                              # the extension's table row
    summary, _, _ = up.execute(parser.parse_args(
        ['--duration-s', '300', '--log-dir', str(tmp_path / 'logs2')]))
    assert summary['ok'], summary['error']
    assert summary['exit_codes']['extra_sleeper'] == 0
    assert summary['counted']['ticks'] > 0
    assert 0 < summary['counted']['samples_seen'] <= summary['steps'] == 30
