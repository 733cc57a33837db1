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
    _fail_if_ros_skip(outcome.get_result())


# tests/ (the graph-test harness, tests/rosgraph.py) is importable from every test,
# also the package tests under src/*/test: one domain allocator for all of them
# (rosgraph.fresh_domain_id: SKINTRACE_TEST_DOMAINS, split between xdist workers)
import sys  # noqa: E402

_TESTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'tests')
if _TESTS not in sys.path:
    sys.path.insert(0, _TESTS)


#: measured wall seconds (set-up + call + tear-down) of the tests that take more than a
#: fraction of a second (``python bench/bench_suite.py --update-durations``; the file of
#: 2026-12-16 17:17 UTC: a make test -n 3 without the upstream ROS tools, whose tests
#: (test_launch_testing, test_real_cli) keep the figures of 08:20 UTC); only the order of
#: the tests under pytest-xdist depends on it (nothing is asserted from it)
_DURATIONS = os.path.join(_TESTS, 'durations.json')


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


@pytest.hookimpl(trylast=True)
def pytest_collection_modifyitems(items):
    """Under pytest-xdist (``make test``: ``-n 3 --dist loadfile --no-loadscope-reorder``):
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


# --- every node stop of the run (issue 14: within 2 s of SIGINT, never escalated) -----
# The process supervisors append each stop to the file SKINTRACE_STOP_LEDGER names
# (skintrace_bringup.stop_ledger); the controlling pytest process creates it before the
# workers start (they inherit the environment), prints the summary at the end, and the
# run fails when a node needed the escalation (SIGTERM/SIGKILL) after SIGINT.

def pytest_configure(config):
    if os.environ.get('PYTEST_XDIST_WORKER') or os.environ.get('SKINTRACE_STOP_LEDGER'):
        return
    import tempfile
    fd, path = tempfile.mkstemp(prefix='skintrace-stops-', suffix='.jsonl')
    os.close(fd)
    os.environ['SKINTRACE_STOP_LEDGER'] = path
    config._skintrace_stop_ledger = path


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
