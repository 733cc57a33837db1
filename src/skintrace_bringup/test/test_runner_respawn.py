"""How the process group respawns a node that cannot start, keeps crashing, or was
killed after it had acted (pure: real child processes, no ROS). The processes are
small Python programs; the oracle is the exit codes and the times they were
started again, read from the group and from the processes' own start stamps."""

import os
import sys
import time

import pytest

from skintrace_bringup import runner
from skintrace_bringup.launch_file import NodeSpec
from skintrace_bringup.runner import (CRASH_LOOP_STARTS, EXIT_CONFIG, ProcessGroup,
                                      respawn_delay_s)


@pytest.fixture(autouse=True)
def _python_as_node(monkeypatch):
    # every node's executable is this interpreter; its program comes in spec.args
    monkeypatch.setattr(runner, 'node_executable', lambda package, executable: sys.executable)


def _spec(code, delay_s, name='node'):
    return NodeSpec(package='p', executable=name, args=['-c', code], respawn=True,
                    respawn_delay_s=delay_s)


def _group(tmp_path, *specs):
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    return ProcessGroup(list(specs), env, str(tmp_path)).start()


def _poll_until(group, pred, timeout_s):
    deadline = time.monotonic() + timeout_s
    seen = []
    while time.monotonic() < deadline:
        seen += group.poll()
        if pred(seen):
            return seen
        time.sleep(0.01)
    raise AssertionError(f'not within {timeout_s} s: {[(p.spec.label, p.returncode) for p in seen]}')


def test_the_delay_doubles_with_failed_starts_and_is_bounded():
    assert [respawn_delay_s(1.0, n) for n in (0, 1, 2, 3, 4)] == [1.0, 1.0, 2.0, 4.0, 8.0]
    assert respawn_delay_s(1.0, 12) == runner.RESPAWN_BACKOFF_MAX_S
    assert respawn_delay_s(0.0, 1) == 0.0 and respawn_delay_s(0.0, 2) == 1.0
    assert respawn_delay_s(60.0, 5) == 60.0      # a configured delay above the bound stays


def test_a_configuration_error_before_the_node_ever_ran_is_not_respawned(tmp_path):
    code = ('import sys; print("ctl: error: model file /x/m.yaml does not exist", '
            'file=sys.stderr); sys.exit(2)')
    group = _group(tmp_path, _spec(code, 0.0))
    (p,) = _poll_until(group, lambda seen: seen, 10.0)
    try:
        assert p.returncode == EXIT_CONFIG and p.cannot_start and not p.respawning
        assert group.error_line(p) == 'ctl: error: model file /x/m.yaml does not exist'
        time.sleep(0.2)
        assert group.poll() == [] and p.restarts == 0
    finally:
        group.stop()


def test_a_node_that_keeps_crashing_backs_off_and_is_crash_looping(tmp_path):
    stamps = tmp_path / 'starts.txt'
    code = (f'import time; open({str(stamps)!r}, "a").write(repr(time.monotonic()) + "\\n"); '
            'raise SystemExit(1)')
    group = _group(tmp_path, _spec(code, 0.2))
    try:
        seen = _poll_until(group, lambda s: len(s) >= CRASH_LOOP_STARTS + 1, 30.0)
        p = seen[0]
        assert p.crash_looping and p.failed_starts == CRASH_LOOP_STARTS + 1
        starts = [float(x) for x in stamps.read_text().split()]
        gaps = [b - a for a, b in zip(starts, starts[1:])]
        # 0.2, 0.4, 0.8 s after each exit (plus the interpreter's start): growing
        assert len(gaps) >= CRASH_LOOP_STARTS
        assert gaps[0] >= 0.2 and gaps[1] >= 0.4 and gaps[2] >= 0.8, gaps
        assert gaps[2] > gaps[0] + 0.4, gaps
        assert p.respawn_delay_s == pytest.approx(1.6)
    finally:
        group.stop()


def test_a_node_that_acted_comes_back_after_the_configured_delay_every_time(tmp_path):
    """Killed ten times, each time after it had acted: never crash-looping, and every
    respawn is due after the configured delay."""
    code = 'import time; time.sleep(60)'
    group = _group(tmp_path, _spec(code, 0.1))
    p = group.procs[0]
    try:
        for i in range(10):
            group.note_acted(p)
            group.kill(p)
            (died,) = _poll_until(group, lambda s: s, 10.0)
            assert died is p and p.respawning and not p.crash_looping
            assert p.respawn_delay_s == pytest.approx(0.1), i
            _poll_until(group, lambda s: p.returncode is None, 10.0)
        assert p.restarts == 10 and p.failed_starts == 0
    finally:
        group.stop()


def test_a_configuration_error_after_the_node_had_run_is_respawned(tmp_path):
    """Exit code 2 from a node that had acted once: its configuration was good, so it is
    started again (after the configured delay)."""
    group = _group(tmp_path, _spec('import sys, time; time.sleep(0.5); sys.exit(2)', 0.1))
    p = group.procs[0]
    try:
        group.note_acted(p)
        (died,) = _poll_until(group, lambda s: s, 10.0)
        assert died.returncode == EXIT_CONFIG and not died.cannot_start
        assert died.respawning and died.respawn_delay_s == pytest.approx(0.1)
    finally:
        group.stop()
