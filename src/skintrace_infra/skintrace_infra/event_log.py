"""Log lines from a node's sample path at the cost of the rcutils call alone.

rclpy's ``RcutilsLogger.log`` (Jazzy) finds its caller on every call with
``inspect.getframeinfo`` and ``os.path.realpath`` on each frame it walks: 1-2 ms a
call on this project's 2-core machine and about 40 ms for the first call of a process,
against 0.02 ms here (``python bench/investigations/bench_log_cost.py``; bench/investigations/README.md). A controller logs its
supervision events (alarms, mode changes) in the callback that answers the sample; in
the node container, where a circuit's controller and commander share one thread, the
commander's answer waits for those lines. :func:`log_here` hands the same line to the
same rcutils function rclpy ends in (severity, logger name, message, and the caller's
function, file and line, taken from the calling frame without ``inspect``), so the line,
its format, its /rosout copy and the logger's level behave as with ``logger.info`` and
friends. Throttling and the other rclpy filters are not offered: for lines that are
logged once each. Where the rclpy in use has no such function, the logger's own method
is called.
"""

import os
import sys

from rclpy.impl.logging_severity import LoggingSeverity

try:
    from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
    _RCUTILS_LOG = getattr(_rclpy, 'rclpy_logging_rcutils_log', None)
except ImportError:   # pragma: no cover - an rclpy without the pybind11 module
    _RCUTILS_LOG = None

#: the severities this module logs with (the names of the logger's methods)
SEVERITIES = {'debug': LoggingSeverity.DEBUG, 'info': LoggingSeverity.INFO,
              'warn': LoggingSeverity.WARN, 'error': LoggingSeverity.ERROR,
              'fatal': LoggingSeverity.FATAL}


def log_here(logger, level, message, depth=1):
    """Log ``message`` on rclpy ``logger`` at ``level`` ('debug', 'info', 'warn',
    'error', 'fatal'); the caller ``depth`` frames up is named as its origin.

    Returns True when the line was logged (the logger is enabled for the level).
    Raises KeyError for an unknown level.
    """
    severity = SEVERITIES[level]
    if _RCUTILS_LOG is None:
        return getattr(logger, level)(message)
    if not logger.is_enabled_for(severity):
        return False
    frame = sys._getframe(depth)
    _RCUTILS_LOG(severity, logger.name, str(message), frame.f_code.co_name,
                 os.path.abspath(frame.f_code.co_filename), frame.f_lineno)
    return True


__all__ = ['log_here', 'SEVERITIES']
