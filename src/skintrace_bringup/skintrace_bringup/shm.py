"""Fast DDS shared-memory files that no process uses any more, and their removal.

Under ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (every skintrace process) the
Jazzy rmw_fastrtps adds a shared-memory transport of its own beside UDPv4 after
it has loaded the XML profile, so every participant opens ``/dev/shm/fastrtps_*``
files whatever ``config/fastdds.xml`` says. Each segment and each port has a lock
file (``..._el`` or ``..._sl``) that its users hold with ``flock`` while they are
alive; a process killed with SIGKILL leaves its files behind with the lock free.
:func:`clean` removes exactly those (the lock file, its segment and, for a port,
its ``sem.<port>_mutex``), the way Fast DDS's own ``fastdds shm clean`` decides;
files in use (their lock held) are never touched. Pure (no rclpy).
"""

import fcntl
import os
import re
import time

SHM_DIR = '/dev/shm'
_LOCK = re.compile(r'^fastrtps_(port\d{1,5}|[0-9a-z]{16})_(el|sl)$')
#: A lock file younger than this is left alone (its owner may be creating it).
MIN_AGE_S = 5.0


def _lock_free(path):
    """True when no process holds a lock on ``path`` (it can be locked exclusively)."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return False
    else:
        fcntl.flock(fd, fcntl.LOCK_UN)
        return True
    finally:
        os.close(fd)


def survey(shm_dir=SHM_DIR, min_age_s=MIN_AGE_S, now=None):
    """``(zombies, in_use)``: the file groups whose lock nobody holds (each a list of
    the paths that exist: lock file, segment, port mutex) and the count of locks held."""
    try:
        names = os.listdir(shm_dir)
    except OSError:
        return [], 0
    now = time.time() if now is None else now
    zombies, in_use = [], 0
    for name in names:
        m = _LOCK.match(name)
        if not m:
            continue
        lock = os.path.join(shm_dir, name)
        try:
            if now - os.stat(lock).st_mtime < min_age_s:
                in_use += 1
                continue
        except OSError:
            continue
        if not _lock_free(lock):
            in_use += 1
            continue
        base = f'fastrtps_{m.group(1)}'
        group = [lock, os.path.join(shm_dir, base)]
        if m.group(1).startswith('port'):
            group.append(os.path.join(shm_dir, f'sem.{base}_mutex'))
        zombies.append([p for p in group if os.path.exists(p)])
    return zombies, in_use


def clean(shm_dir=SHM_DIR, min_age_s=MIN_AGE_S):
    """Remove the shared-memory files nobody uses; returns ``(groups removed, in use)``."""
    zombies, in_use = survey(shm_dir, min_age_s)
    removed = 0
    for group in zombies:
        # the lock is checked again right before: a participant may have taken it over
        if group and not _lock_free(group[0]):
            in_use += 1
            continue
        for path in group:
            try:
                os.remove(path)
            except OSError:
                pass
        removed += 1
    return removed, in_use
