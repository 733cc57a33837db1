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
