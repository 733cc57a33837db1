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


def pytest_collection_modifyitems(session, config, items):
    """Under pytest-xdist (``make test`` runs ``-n 2``): the longest tests first
    (``slow``, then the other ``graph`` tests, then the rest; stable within each),
    so that the soak starts at once on one worker while the other takes the many
    short tests, instead of ending the run alone. Every worker sorts the same way,
    as xdist requires; a run in one process keeps the file order."""
    if not os.environ.get('PYTEST_XDIST_WORKER'):
        return

    def rank(item):
        if item.get_closest_marker('slow'):
            return 0
        return 1 if item.get_closest_marker('graph') else 2

    items.sort(key=rank)
