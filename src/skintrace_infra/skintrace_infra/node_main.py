"""The process side of every skintrace node: the Jazzy ``main()`` shape
(:func:`run_node`), the exit without interpreter teardown (:func:`end_process`),
the stack dump on SIGUSR1 and the SCHED_FIFO priority every node process can
take (parameter ``realtime_priority``).

rclpy is imported inside the functions: the parameter spec below is read by the
documentation generator without ROS.
"""

from .params import PARAMETER_STORE, NodeSchema, ParamSpec, declare, restore_parameters

#: The parameter every node process has (declared by :func:`run_node`).
REALTIME_PRIORITY = ParamSpec(
    'realtime_priority', 'int', 0,
    'SCHED_FIFO priority of all threads of this node process (0: normal scheduling); '
    'for real-time mode', 'priority', 0, 99, read_only=True)

#: Parameters of every node that runs through :func:`run_node`.
NODE_MAIN = NodeSchema('every skintrace node', '', (REALTIME_PRIORITY, PARAMETER_STORE),
                       summary='Declared by the shared node main (run_node) on every node '
                               '(parameter_store: by every node with run-time parameters).')


def enable_stack_dump():
    """SIGUSR1 dumps every thread's Python stack to stderr (the node's log), and so
    does a crash (SIGSEGV, SIGABRT, SIGBUS, SIGFPE, SIGILL: faulthandler.enable).

    The runner sends SIGUSR1 to a node that has not stopped within its SIGINT
    deadline, before escalating to SIGTERM, so a hang says where it hangs; a
    node killed by a signal in C code says which Python line called into it.
    """
    import faulthandler
    import signal
    faulthandler.enable(all_threads=True)
    faulthandler.register(signal.SIGUSR1, all_threads=True)


def apply_realtime_priority(node):
    """Declare ``realtime_priority`` on ``node`` and apply it to every thread of the process.

    0 (the default) keeps the normal scheduler. 1..99 puts all threads of the
    process (the executor's and the DDS threads that receive and signal data)
    under SCHED_FIFO with that priority, as a real-time control loop runs; meant
    for real-time mode (a lockstep loop runs flat out and would starve the rest
    of the machine up to the kernel's RT throttling). Not permitted (no
    CAP_SYS_NICE): a warning, and the node runs with normal scheduling.

    Returns
    -------
    int
        The priority in effect (0 when none).
    """
    import os
    prio = declare(node, NODE_MAIN, 'realtime_priority')
    if not prio:
        return 0
    try:
        for tid in os.listdir('/proc/self/task'):
            os.sched_setscheduler(int(tid), os.SCHED_FIFO, os.sched_param(int(prio)))
    except (PermissionError, OSError, AttributeError) as exc:
        node.get_logger().warning(f'realtime_priority {prio} not applied ({exc}); running '
                                  'with normal scheduling')
        return 0
    node.get_logger().info(f'SCHED_FIFO priority {prio} for all threads')
    return int(prio)


def end_process(code):
    """Exit the node process now with ``code``, skipping interpreter teardown.

    Called once every ROS entity is destroyed and rclpy is shut down (the DDS
    participant goes with the last node, so peers are told). What is skipped is
    only the teardown of the interpreter and of the C++ libraries' static
    objects: a node process was seen to hang there (10 s after SIGINT, killed by
    the SIGUSR1 meant for a stack dump, i.e. after faulthandler had already been
    finalized). Standard streams are flushed first.
    """
    import os
    import sys
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(int(code))


#: Longest wait after a stop signal for rclpy's signal thread to have handled it
#: (:func:`settle_stop_signal`) [s]; it normally takes milliseconds.
SIGNAL_SETTLE_S = 0.5


def settle_stop_signal(context=None, timeout_s=SIGNAL_SETTLE_S):
    """After SIGINT/SIGTERM, wait until rclpy's signal thread is done with it, at most ``timeout_s``.

    Why: rclpy (Jazzy) handles a stop signal on a native thread of its own: it
    triggers every executor's SIGINT guard condition, reading a global list
    without a lock, then shuts every context down. The KeyboardInterrupt in the
    main thread comes from the same signal and is not ordered with that thread.
    Under load the thread can run late, while the main thread is already
    tearing down: shutting the executor down unregisters its guard condition
    (the list is swapped and freed) and destroys it, so the late thread touches
    freed memory. Seen once in a fresh-clone CI run: the bag recorder ended with
    SIGSEGV (exit -11) while it wrote the bag's metadata, its Python stack in
    pure YAML code, i.e. the crash on another, native thread.

    The thread shuts the contexts down *after* it has triggered the guard
    conditions, so a context that is no longer ``ok()`` says it is done.

    Parameters
    ----------
    context : rclpy.context.Context, optional
        The context to watch (the default context when None).
    timeout_s : float
        Longest wait [s]; the teardown goes on after it anyway (bounded stop).

    Returns
    -------
    bool
        True when the context is shut down (the signal handled), False at the timeout.
    """
    import time

    from rclpy.utilities import get_default_context
    ctx = context if context is not None else get_default_context()
    deadline = time.monotonic() + float(timeout_s)
    while ctx.ok():
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.002)
    return True


def uninstall_rclpy_signal_handlers():
    """Take rclpy's SIGINT and SIGTERM handlers out before the teardown: rclpy joins its
    signal thread and puts back the handler it found (``skintrace_infra.entry``'s, which
    only remembers a signal once the node is stopping).

    Why: under ``ros2 launch`` a Ctrl-C reaches a node twice (the terminal's SIGINT to
    the process group, then launch's own). :func:`settle_stop_signal` waits for rclpy's
    signal thread to be done with the first; the second would run that thread again
    beside ``executor.shutdown()``, the race :func:`settle_stop_signal` describes.
    """
    from rclpy.signals import uninstall_signal_handlers
    uninstall_signal_handlers()


#: Longest teardown (executor shutdown, destroy_node, rclpy shutdown) after the spin
#: ended before the process dumps its stacks and exits (code 1): every node stops
#: within 2 s of SIGINT [s].
STOP_DEADLINE_S = 1.5


def run_node(node_class, args=None, name=None):
    """The Jazzy ``main()`` shape, once for every skintrace node.

    init; build the node; call ``node.start()`` if it has one (a node with a worker
    thread, the bag player); spin it with :func:`skintrace_infra.executor.make_executor`
    (until ``node.done`` completes, if the node has such a future; then
    ``node.flush()`` if it has one, and the exit code is ``node.exit_code`` if set); KeyboardInterrupt / ExternalShutdownException end it
    cleanly; so does a RuntimeError raised by rclpy *after* the context was
    shut down (SIGINT arriving while a message is being taken); a ValueError
    or rclpy ParameterException from the node's configuration (e.g. a parameter
    out of its descriptor's range) is one line on stderr and exit code 2;
    finally ``node.stop()`` (if it has one), destroy_node and try_shutdown; then the process ends with the exit
    code (:func:`end_process`: no interpreter teardown).
    """
    import sys

    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.executors import ExternalShutdownException

    from .executor import make_executor
    from .entry import hold, release, stop_requested, stopping
    enable_stack_dump()
    hold()      # a stop signal from here on is kept for the clean path (entry.py)
    rclpy.init(args=args)
    node = None
    executor = None
    signalled = False
    code = 0
    try:
        release()   # a SIGINT during the imports ends the node here, cleanly (entry.py)
        executor = make_executor()
        node = node_class()
        restore_parameters(node)   # a respawn keeps what the operator set (parameter_store)
        apply_realtime_priority(node)
        if hasattr(node, 'start'):
            node.start()
        done = getattr(node, 'done', None)
        if done is not None:
            rclpy.spin_until_future_complete(node, done, executor=executor)
            if hasattr(node, 'flush'):
                node.flush()
            code = int(getattr(node, 'exit_code', 0) or 0)
        else:
            rclpy.spin(node, executor=executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        signalled = True
    except RuntimeError:
        # after a stop signal any RuntimeError of the spin is the stop: the
        # KeyboardInterrupt the signal raises can surface inside a pybind11 call as
        # "Unable to convert call argument" (seen once at SIGINT, exit 1)
        if rclpy.ok() and not stop_requested():
            raise
    except (ValueError, ParameterException) as exc:
        # a bad configuration (a parameter out of its range, of the wrong type, a
        # file that does not exist...): one line, exit code 2
        print(f'{name or node_class.__name__}: error: {exc}', file=sys.stderr, flush=True)
        code = 2
    finally:
        stopping()   # a later stop signal (ros2 launch passes a Ctrl-C on) is only kept
        if signalled or stop_requested():
            settle_stop_signal()   # rclpy's signal thread first, then the teardown
        # bounded stop: should the teardown hang (seen once in destroy_node under
        # load), faulthandler's own C thread (it needs no GIL) dumps every thread's
        # stack into the log and ends the process with exit code 1 after this long
        import faulthandler
        faulthandler.dump_traceback_later(STOP_DEADLINE_S, exit=True)
        uninstall_rclpy_signal_handlers()   # a later signal never wakes that thread again
        if executor is not None:
            executor.shutdown()
        if node is not None:
            if hasattr(node, 'stop'):
                node.stop()
            node.destroy_node()
        rclpy.try_shutdown()
        faulthandler.cancel_dump_traceback_later()
    end_process(code)
