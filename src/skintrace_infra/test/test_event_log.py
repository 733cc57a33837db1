"""log_here writes the line rclpy's own logger writes (the oracle): same severity,
logger name, message, the caller's function and line, the logger's level respected.

Runs in a child interpreter: rcutils writes to the process's stderr, in the format
RCUTILS_CONSOLE_OUTPUT_FORMAT gives."""

import os
import subprocess
import sys
import textwrap

import pytest

pytest.importorskip('rclpy')

CHILD = textwrap.dedent('''
    import rclpy
    from rclpy.logging import LoggingSeverity
    from skintrace_infra.event_log import log_here
    rclpy.init()
    node = rclpy.create_node('log_probe')
    log = node.get_logger()

    def by_rclpy(level, message):
        # (one call site per severity: rclpy fixes the severity of a call site)
        if level == 'info':
            log.info(message)
        elif level == 'warn':
            log.warn(message)
        else:
            log.error(message)

    def by_log_here(level, message):
        log_here(log, level, message)       # line B

    for level in ('info', 'warn', 'error'):
        by_rclpy(level, f'rclpy {level} message')
        by_log_here(level, f'log_here {level} message')
    log.set_level(LoggingSeverity.WARN)
    print('enabled', log_here(log, 'info', 'below the level'), log_here(log, 'warn', 'above'),
          flush=True)
    node.destroy_node()
    rclpy.shutdown()
''')


def test_log_here_writes_what_rclpy_writes():
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               RCUTILS_CONSOLE_OUTPUT_FORMAT='[{severity}] [{name}] {function_name}:'
                                             '{line_number}: {message}',
               RCUTILS_COLORIZED_OUTPUT='0')
    res = subprocess.run([sys.executable, '-c', CHILD], env=env, capture_output=True, text=True,
                         timeout=60)
    assert res.returncode == 0, res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith('[')]
    src = CHILD.splitlines()
    line_b = next(i for i, s in enumerate(src, 1) if '# line B' in s)
    for level, sev in (('info', 'INFO'), ('warn', 'WARN'), ('error', 'ERROR')):
        line_a = next(i for i, s in enumerate(src, 1) if f'log.{level}(message)' in s)
        want = f'[{sev}] [log_probe] by_rclpy:{line_a}: rclpy {level} message'
        got = f'[{sev}] [log_probe] by_log_here:{line_b}: log_here {level} message'
        assert want in lines, (want, lines)
        assert got in lines, (got, lines)
    # the logger's level holds: the INFO line below WARN is not written
    assert 'enabled False True' in res.stdout
    assert not any('below the level' in ln for ln in lines)
    assert any(ln.endswith(': above') and ln.startswith('[WARN]') for ln in lines)


def test_log_here_rejects_an_unknown_level():
    from skintrace_infra.event_log import log_here
    with pytest.raises(KeyError):
        log_here(None, 'loud', 'x')
