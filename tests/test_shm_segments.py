"""What the docs say about shared memory is what the nodes do: under
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST the rmw opens /dev/shm/fastrtps_* files for
its own transport (config/fastdds.xml cannot turn that off); a node killed with
SIGKILL leaves them behind with their locks free, and the next run's start removes
them (skintrace_bringup.shm.clean, run by the graph session)."""

import os
import signal

import pytest

pytest.importorskip('rclpy', reason='rclpy (ROS 2) is not installed: shared memory test NOT '
                                    'RUN')

from skintrace_bringup import shm  # noqa: E402

from rosgraph import NodeProcess, fresh_domain_id, ros_env, wait_for  # noqa: E402

pytestmark = [pytest.mark.ros]


def _shm_files_of(pid):
    out = set()
    for fd in os.listdir(f'/proc/{pid}/fd'):
        try:
            target = os.readlink(f'/proc/{pid}/fd/{fd}')
        except OSError:
            continue
        if target.startswith('/dev/shm/fastrtps_'):
            out.add(target)
    return out


def _own_locks(pid):
    return [p for p in _shm_files_of(pid) if p.endswith(('_el', '_sl')) and 'port' not in p]


def test_a_killed_node_leaves_shm_files_the_next_start_removes(tmp_path):
    node = NodeProcess('skintrace_control', 'frequency_commander', ros_env(fresh_domain_id()),
                       tmp_path)
    try:
        # its own segment's lock (fastrtps_<16 hex>_el: one per participant), which the
        # rmw opens a moment after its port files
        wait_for(lambda: _own_locks(node.proc.pid), 30.0,
                 what="the node to open its own segment's lock file")
        own = _own_locks(node.proc.pid)
    finally:
        node.stop(signal.SIGKILL)
    # the files of this test's node only are aged past the cleaner's grace (a file
    # just created by another participant is left alone for MIN_AGE_S)
    for p in own:
        for f in (p, p[:-3]):
            t = os.stat(f).st_mtime - 2 * shm.MIN_AGE_S
            os.utime(f, (t, t))
    zombies, _ = shm.survey()
    stale = {g[0] for g in zombies}
    assert set(own) <= stale, (own, sorted(stale)[:10])
    shm.clean()
    for p in own:
        assert not os.path.exists(p) and not os.path.exists(p[:-3])
