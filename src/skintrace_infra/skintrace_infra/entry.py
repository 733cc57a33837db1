"""Console-script entry of every skintrace node: a SIGINT or SIGTERM that arrives
while the node is still importing is kept for later, not raised in the middle
of an import.

Why: a node process spends its first 0.5-3 s (more under load) importing numpy,
scipy, rclpy and loading the DDS libraries. Python's default SIGINT handler
raises KeyboardInterrupt wherever the main thread happens to be. Measured with
``bench/bench_stop.py --hog --hog-procs 6`` (SIGINT 3 s after the start, most
nodes still importing): every node stopped quickly, but it exited with -2 (an
unhandled KeyboardInterrupt, traceback in its log) or with 1 and rclpy's
misleading "The C extension ... isn't present" (the interrupt arrived inside
the C extension's import). ``ros2 launch`` and launch_testing's exit-code check
count both as failures, although the node did just what it was told.

:func:`main` installs its own handler for SIGINT and SIGTERM (pure Python,
nothing imported yet), imports the node module and calls its ``main``. While
the imports run, a signal ends the process at once with exit code 0: no ROS
entity exists yet, nothing is to be cleaned up or told to peers. Once
:func:`skintrace_infra.node_main.run_node` is about to call ``rclpy.init`` it
calls :func:`hold`: from then a signal is only remembered; right after
``rclpy.init`` (whose handler chains to this one) it calls :func:`release`: a
signal raises KeyboardInterrupt from then on (SIGTERM too, a clean stop like
SIGINT), and one remembered meanwhile ends the node through the same clean path
as any later SIGINT (exit code 0). A signal in the few
milliseconds before :func:`main` runs (the console script's own imports) is
still Python's default behaviour.

A node stops once: the first stop signal in the 'raise' mode raises KeyboardInterrupt
and puts the handler back in the 'hold' mode, and :func:`stopping` (called by the
teardown) does the same, so that a later signal is only remembered. Under
``ros2 launch``, a Ctrl-C in its terminal reaches every node twice: the terminal
sends SIGINT to the whole foreground process group (launch and the nodes it
started, which stay in launch's group), and launch passes the SIGINT on to each
process. The second came while the node tore down and raised KeyboardInterrupt in
``destroy_node``: a traceback and exit code -2 for every node, every time (the
project's runner starts each node in its own session: one SIGINT). The teardown
stays bounded (``node_main.STOP_DEADLINE_S``), so a stop signal that is only
remembered never keeps a node alive.

This module imports nothing heavy (``signal`` and ``importlib`` only).
"""

import importlib
import signal

_pending = []
_installed = False
#: What a stop signal does now: 'exit' (importing), 'hold' (ROS initialising),
#: 'raise' (running: KeyboardInterrupt, Python's default for SIGINT; once only, then
#: 'hold' again: the node is stopping).
_mode = 'exit'


_signalled = []


def stop_requested():
    """True once a stop signal (SIGINT, SIGTERM) has reached this process's handler."""
    return bool(_signalled)


def _on_signal(signum, frame):
    global _mode
    _signalled.append(signum)
    if _mode == 'exit':
        import os
        os._exit(0)
    if _mode == 'hold':
        _pending.append(signum)
        return
    _mode = 'hold'      # stopping: a second signal must not interrupt the teardown
    raise KeyboardInterrupt(f'signal {signum}')


def defer():
    """Take SIGINT and SIGTERM over: exit 0 at once on one (the imports), remember it
    after :func:`hold`, raise KeyboardInterrupt after :func:`release`."""
    global _installed, _mode
    _mode = 'exit'
    signal.signal(signal.SIGINT, _on_signal)
    signal.signal(signal.SIGTERM, _on_signal)
    _installed = True


def hold():
    """From now until :func:`release`, remember a stop signal instead of exiting
    (ROS is being initialised: a later stop must go through the clean path)."""
    global _mode
    if _installed:
        _mode = 'hold'


def release():
    """From now on a stop signal raises KeyboardInterrupt in the main thread (what
    Python's default SIGINT handler does; SIGTERM the same); if one came while
    held, raise it here (the caller's clean stop). A no-op unless :func:`defer` ran
    (a node started otherwise, e.g. in a test's process).

    The handler is not replaced here: ``rclpy.init`` has installed its own, which
    wakes the executors and then calls the handler it found, this one.

    Raises
    ------
    KeyboardInterrupt
        When a SIGINT or SIGTERM arrived between :func:`hold` and now.
    """
    global _mode
    if not _installed:
        return
    _mode = 'raise'
    if _pending:
        raise KeyboardInterrupt(f'signal {_pending[0]} during start-up')


def stopping():
    """The node is stopping (its teardown runs): from now on a stop signal is only
    remembered, never raised (a no-op unless :func:`defer` ran). The teardown is
    bounded by itself (``node_main.run_node``); a second SIGINT, as ``ros2 launch``
    sends one after the terminal's, must not break it."""
    global _mode
    if _installed:
        _mode = 'hold'


def main(module, func='main'):
    """Defer the stop signals, import ``module`` and return ``module.func()``."""
    defer()
    return getattr(importlib.import_module(module), func)()
