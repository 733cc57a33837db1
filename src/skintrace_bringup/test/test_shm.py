"""The shared-memory files nobody uses are found and removed; the ones in use (their
lock held) are never touched (pure: files in a temporary directory, locks taken by
this test with flock as Fast DDS takes them)."""

import fcntl
import os

from skintrace_bringup import shm


def _touch(d, name, age_s=60.0):
    p = d / name
    p.write_bytes(b'x')
    t = os.stat(p).st_mtime - age_s
    os.utime(p, (t, t))
    return p


def test_zombies_go_files_in_use_stay(tmp_path):
    # a segment and a port left by a killed process (their locks free)
    for n in ('fastrtps_0123456789abcdef', 'fastrtps_0123456789abcdef_el',
              'fastrtps_port7010', 'fastrtps_port7010_el', 'sem.fastrtps_port7010_mutex'):
        _touch(tmp_path, n)
    # a segment in use: its lock held (shared, as a port's users hold it)
    live = [_touch(tmp_path, n) for n in ('fastrtps_fedcba9876543210',
                                          'fastrtps_fedcba9876543210_el')]
    # a lock file just created: its owner may be about to lock it
    young = [_touch(tmp_path, n, age_s=0.0) for n in ('fastrtps_port7011', 'fastrtps_port7011_el')]
    other = _touch(tmp_path, 'lttng-ust-wait-6')
    fd = os.open(live[1], os.O_RDONLY)
    fcntl.flock(fd, fcntl.LOCK_SH)
    try:
        zombies, in_use = shm.survey(str(tmp_path))
        assert sorted(os.path.basename(g[0]) for g in zombies) == [
            'fastrtps_0123456789abcdef_el', 'fastrtps_port7010_el']
        assert in_use == 2
        assert shm.clean(str(tmp_path)) == (2, 2)
    finally:
        fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == sorted([p.name for p in live + young] + [other.name])


def test_no_directory_is_nothing_to_do(tmp_path):
    assert shm.clean(str(tmp_path / 'none')) == (0, 0)
