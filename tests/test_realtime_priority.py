"""realtime_priority: every thread of a node process under SCHED_FIFO, or a warning.

The node is the frequency commander (no plant or controller needed). Whether
this machine permits SCHED_FIFO is found out on a child `sleep` first; the
test then checks the applied policy of every thread (/proc/<pid>/task) or, when
not permitted, the warning and normal scheduling.
"""

import os
import subprocess

import pytest

from rosgraph import NodeProcess, fresh_domain_id, ros_env, wait_for

pytest.importorskip('rclpy')


def _fifo_permitted():
    child = subprocess.Popen(['sleep', '5'])
    try:
        os.sched_setscheduler(child.pid, os.SCHED_FIFO, os.sched_param(1))
        return True
    except PermissionError:
        return False
    finally:
        child.kill()
        child.wait()


@pytest.mark.parametrize('prio', [0, 7])
def test_realtime_priority_applies_to_every_thread(tmp_path, prio):
    node = NodeProcess('skintrace_control', 'frequency_commander', ros_env(fresh_domain_id()),
                       tmp_path, params={'realtime_priority': prio})
    try:
        # the priority is applied right after the node is built and said in its log
        # (for 0: the node's start line is enough)
        said = (('frequency_commander:',) if prio == 0 else
                ('SCHED_FIFO priority', f'realtime_priority {prio} not applied'))
        wait_for(lambda: any(w in node.output() for w in said) or node.poll() is not None,
                 30.0, what='the commander to start and apply its priority')
        assert node.poll() is None, node.output()
        tids = [int(t) for t in os.listdir(f'/proc/{node.proc.pid}/task')]
        assert len(tids) > 1   # the executor thread and the DDS threads
        policies = {os.sched_getscheduler(t) for t in tids}
        if prio == 0:
            assert policies == {os.SCHED_OTHER}
        elif _fifo_permitted():
            assert f'SCHED_FIFO priority {prio} for all threads' in node.output()
            assert policies == {os.SCHED_FIFO}
            assert {os.sched_getparam(t).sched_priority for t in tids} == {prio}
        else:
            assert f'realtime_priority {prio} not applied' in node.output()
            assert policies == {os.SCHED_OTHER}
    finally:
        code = node.stop()
    assert code == 0, node.output()


def test_realtime_priority_out_of_range_is_rejected(tmp_path):
    node = NodeProcess('skintrace_control', 'frequency_commander', ros_env(fresh_domain_id()),
                       tmp_path, params={'realtime_priority': 120})
    code = node.wait(30.0)
    out = node.output()
    node.stop()
    assert code == 2, out
    # one line that names the parameter and its range, no traceback
    assert 'frequency_commander: error:' in out and 'realtime_priority' in out, out
    assert 'Min: 0, Max: 99' in out and 'Traceback' not in out, out
