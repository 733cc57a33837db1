"""Repository-wide pytest hooks.

``SKINTRACE_REQUIRE_ROS=1`` (set by ``make test``, which CI runs): a test
skipped because ROS 2 or the built workspace is missing (rclpy, the
skintrace_msgs interfaces, the installed executables or .msg files) is
reported as a failure, and the session stops at once if rclpy or the
interfaces do not import. Without it (a bare ``python -m pytest`` on a
machine without ROS) those tests skip, each saying why.
"""

import os
import re
import sys

import pytest

#: Skip reasons that mean "ROS 2 or the built workspace is missing".
_ROS_MISSING = re.compile(r"rclpy|skintrace_msgs|builtin_interfaces|ament_index|rosidl|"
                          r"make build|installed \.msg files", re.IGNORECASE)


def ros_required():
    return os.environ.get('SKINTRACE_REQUIRE_ROS', '').strip() not in ('', '0')


def pytest_sessionstart(session):
    if not ros_required():
        return
    missing = []
    for mod in ('rclpy', 'skintrace_msgs.msg'):
        try:
            __import__(mod)
        except Exception as exc:  # noqa: BLE001 - any failure means the environment is broken
            missing.append(f'{mod} ({type(exc).__name__}: {exc})')
    if missing:
        pytest.exit('SKINTRACE_REQUIRE_ROS=1 but ' + ', '.join(missing) + ' cannot be imported: '
                    'source scripts/env.sh after make build', returncode=3)


def _skip_reason(report):
    longrepr = report.longrepr
    if isinstance(longrepr, tuple) and len(longrepr) == 3:
        return str(longrepr[2])
    return str(longrepr)


def _fail_if_ros_skip(report):
    if report.skipped and ros_required():
        reason = _skip_reason(report)
        if _ROS_MISSING.search(reason):
            report.outcome = 'failed'
            report.longrepr = (f'SKINTRACE_REQUIRE_ROS=1: skipped for missing ROS / built '
                               f'workspace is a failure here: {reason}')


@pytest.hookimpl(hookwrapper=True)
def pytest_make_collect_report(collector):
    outcome = yield
    _fail_if_ros_skip(outcome.get_result())


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    _fail_if_ros_skip(report)
    if report.failed and call.when in ('setup', 'call'):
        item._skintrace_failed = True


#: measured wall seconds (set-up + call + tear-down) of the tests that take more than a
#: fraction of a second (``python bench/bench_suite.py --update-durations``: a make test
#: -n 4, where the upstream ROS tools' tests keep the figures of a run with them); only the order of
#: the tests under pytest-xdist depends on it (nothing is asserted from it)
_DURATIONS = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'tests', 'durations.json')


def _load_durations():
    import json
    try:
        with open(_DURATIONS, encoding='utf-8') as fh:
            return {k: float(v) for k, v in json.load(fh).items()}
    except (OSError, ValueError, AttributeError):
        return {}


def plain_nodeid(nodeid):
    """``nodeid`` without an ``@group`` suffix (pytest-xdist's loadgroup)."""
    at = nodeid.rfind('@')
    return nodeid[:at] if at > nodeid.rfind(']') else nodeid


#: Reruns of a failed ``graph`` test (pytest-rerunfailures' ``flaky`` marker):
#: ``SKINTRACE_GRAPH_RERUNS`` (1 unless set; 0: none). A graph test starts processes
#: that run in wall time on a shared machine (make test: four workers on two cores),
#: where a scheduling stall of seconds can make a sample late; as ROS 2's own CI does
#: (colcon test --retest-until-pass), such a test passes if one of its runs passes.
#: Every rerun is named in the 'graph tests rerun' section of the summary, and a
#: test that fails both times fails the run.
def _graph_reruns():
    try:
        return max(0, int(os.environ.get('SKINTRACE_GRAPH_RERUNS', '1')))
    except ValueError:
        return 1


def _mark_graph_reruns(items):
    n = _graph_reruns()
    if n == 0:
        return
    try:
        import pytest_rerunfailures  # noqa: F401
    except ImportError:
        return   # the plugin is in requirements/; without it no test is rerun
    for item in items:
        if item.get_closest_marker('graph') and not item.get_closest_marker('flaky'):
            item.add_marker(pytest.mark.flaky(reruns=n))


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_logreport(report):
    yield
    # (the controlling process sees every worker's reports: it writes the list alone)
    if getattr(report, 'outcome', '') == 'rerun' and not os.environ.get('PYTEST_XDIST_WORKER'):
        path = os.environ.get('SKINTRACE_LEAK_LEDGER')
        if path:
            with open(path + '.reruns', 'a', encoding='utf-8') as fh:
                fh.write(f'{report.nodeid}\n')


@pytest.hookimpl(trylast=True)
def pytest_collection_modifyitems(items):
    """Under pytest-xdist (``make test``: ``-n 4 --dist loadfile --no-loadscope-reorder``):
    the test files in the order of their measured seconds, longest first
    (tests/durations.json; a test not listed counts 10 s if marked ``slow``, 3 s if
    ``graph``, else 0.05 s), each file's tests together in pytest's order. loadfile
    gives a worker one whole file at a time when it is nearly idle, so a file's
    module-scoped start-up (a shared graph, a recorded bag) happens once, the long
    files start at once and the many short ones fill the gaps: the workers end
    together. (Finer groups, ``--dist loadgroup``, do not work with pytest 9:
    pytest-xdist 3.8 renames the node ids to group them, which pytest 9 ignores, so
    every test would be scheduled on its own and the start-ups repeated.)
    Every worker sorts the same way, as xdist requires; a run in one process keeps
    the file order."""
    _mark_graph_reruns(items)
    if not os.environ.get('PYTEST_XDIST_WORKER'):
        return
    measured = _load_durations()

    def cost(item):
        s = measured.get(plain_nodeid(item.nodeid))
        if s is not None:
            return s
        if item.get_closest_marker('slow'):
            return 10.0
        return 3.0 if item.get_closest_marker('graph') else 0.05

    files, first = {}, {}
    for index, item in enumerate(items):
        key = item.nodeid.split('::', 1)[0]
        files[key] = files.get(key, 0.0) + cost(item)
        first.setdefault(key, index)
    order = {id(item): index for index, item in enumerate(items)}

    def key(item):
        f = item.nodeid.split('::', 1)[0]
        return -files[f], first[f], order[id(item)]
    items.sort(key=key)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    """``SKINTRACE_TEST_TIMELINE=FILE``: one JSON line per test (worker, nodeid, wall
    start and end of its set-up + call + tear-down, and the CPU seconds of the worker and
    of the processes it waited for in that time), for bench/bench_suite.py."""
    path = os.environ.get('SKINTRACE_TEST_TIMELINE')
    if not path:
        yield
        return
    import json
    import resource
    import time

    def cpu_s():
        # this process and its children that have been waited for (the node processes
        # a test starts and stops; not those still running at the end of the test)
        return sum(u.ru_utime + u.ru_stime for u in
                   (resource.getrusage(resource.RUSAGE_SELF),
                    resource.getrusage(resource.RUSAGE_CHILDREN)))
    t0, c0 = time.time(), cpu_s()
    yield
    t1, c1 = time.time(), cpu_s()
    line = json.dumps({'worker': os.environ.get('PYTEST_XDIST_WORKER', 'main'),
                       'nodeid': plain_nodeid(item.nodeid), 'start': t0, 'end': t1,
                       'cpu_s': round(c1 - c0, 3)})
    with open(path, 'a', encoding='utf-8') as fh:
        fh.write(line + '\n')


# --- every node stop of the run (within 2 s of SIGINT, never escalated) ---------------
# The process supervisors append each stop to the file SKINTRACE_STOP_LEDGER names
# (skintrace_bringup.stop_ledger); the controlling pytest process creates it before the
# workers start (they inherit the environment), prints the summary at the end, and the
# run fails when a node needed the escalation (SIGTERM/SIGKILL) after SIGINT.

def pytest_configure(config):
    # every process a test starts inherits this mark (the pytest process's own
    # /proc/PID/environ does not show it: it is set after the exec)
    os.environ['SKINTRACE_TEST_OWNER'] = str(os.getpid())
    if os.environ.get('PYTEST_XDIST_WORKER') or os.environ.get('SKINTRACE_STOP_LEDGER'):
        return
    import tempfile
    fd, path = tempfile.mkstemp(prefix='skintrace-stops-', suffix='.jsonl')
    os.close(fd)
    os.environ['SKINTRACE_STOP_LEDGER'] = path
    config._skintrace_stop_ledger = path
    fd, path = tempfile.mkstemp(prefix='skintrace-leaks-', suffix='.txt')
    os.close(fd)
    os.environ['SKINTRACE_LEAK_LEDGER'] = path
    config._skintrace_leak_ledger = path


# --- processes left running by a test file -------------------------------------------
# A node a test started (directly, or through ./skintrace up, whose nodes run in
# sessions of their own) and did not stop would keep publishing on its ROS domain,
# which a later test of the same worker can draw again (tests/rosgraph.py
# fresh_domain_id): its samples would mix into that test's graph. After the last test
# of each file (its module fixtures torn down), every process still carrying this
# pytest process's mark is killed and named in the 'processes left running' section.

def _marked_processes():
    mark = f'SKINTRACE_TEST_OWNER={os.getpid()}'.encode()
    out = []
    for pid in filter(str.isdigit, os.listdir('/proc')):
        try:
            with open(f'/proc/{pid}/environ', 'rb') as fh:
                if mark not in fh.read().split(b'\0'):
                    continue
            with open(f'/proc/{pid}/stat', 'rb') as fh:
                stat = fh.read()
            with open(f'/proc/{pid}/cmdline', 'rb') as fh:
                cmd = fh.read().split(b'\0')
        except OSError:
            continue
        if stat[stat.rfind(b')') + 2:][:1] == b'Z':
            continue   # exited, not yet reaped by its parent
        words = [c.decode(errors='replace') for c in cmd if c]
        out.append((int(pid), ' '.join(os.path.basename(w) for w in words[:3])))
    return out


def _sweep(where, keep=()):
    import signal
    leaked = [(pid, what) for pid, what in _marked_processes() if pid not in keep]
    for pid, _ in leaked:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    path = os.environ.get('SKINTRACE_LEAK_LEDGER')
    if leaked and path:
        with open(path, 'a', encoding='utf-8') as fh:
            for _, what in leaked:
                fh.write(f'{where}: {what}\n')


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_setup(item):
    # a graph test's processes are those started after this (a failed run's are killed at
    # its tear-down, before a rerun starts its own beside them)
    item._skintrace_failed = False
    if sys.platform.startswith('linux') and item.get_closest_marker('graph'):
        item._skintrace_before = {pid for pid, _ in _marked_processes()}
    yield


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_teardown(item, nextitem):
    yield
    if not sys.platform.startswith('linux'):
        return
    before = getattr(item, '_skintrace_before', None)
    if before is not None and getattr(item, '_skintrace_failed', False):
        _sweep(item.nodeid + ' (after its failure)', keep=before)
    if nextitem is None or nextitem.nodeid.split('::', 1)[0] != item.nodeid.split('::', 1)[0]:
        _sweep(item.nodeid.split('::', 1)[0])


def _stop_summary(config):
    path = getattr(config, '_skintrace_stop_ledger', None)
    if not path:
        return None, []
    try:
        from skintrace_bringup.stop_ledger import read, summarise
    except ImportError:
        return None, []
    return summarise(read(path))


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    path = getattr(config, '_skintrace_leak_ledger', None)
    if path and os.path.exists(path + '.reruns'):
        with open(path + '.reruns', encoding='utf-8') as fh:
            reruns = fh.read().splitlines()
        if reruns:
            terminalreporter.section('graph tests rerun after a failure (SKINTRACE_GRAPH_RERUNS)')
            for line in reruns:
                terminalreporter.write_line(line)
    if path and os.path.exists(path):
        with open(path, encoding='utf-8') as fh:
            leaks = fh.read().splitlines()
        if leaks:
            terminalreporter.section('processes left running after their test file (killed)')
            for line in leaks:
                terminalreporter.write_line(line)
    summary, lines = _stop_summary(config)
    if summary is None or not summary['stops']:
        return
    terminalreporter.section('node stops')
    for line in lines:
        terminalreporter.write_line(line)


def pytest_sessionfinish(session, exitstatus):
    summary, lines = _stop_summary(session.config)
    if summary is not None and summary['escalated'] and session.exitstatus == 0:
        session.exitstatus = 1   # a node that did not stop on SIGINT is a safety fault
