"""Small rclpy helpers shared by the skintrace nodes (this module imports rclpy;
the model modules of this package do not).

- :func:`declare` declares a parameter with a full descriptor: description with
  units, a floating-point or integer range where one exists, ``read_only`` for
  structural parameters, and (for strings) the allowed choices in the text.
- :class:`ParameterValidator` runs per-parameter checks and one cross-check in
  the on-set callback, rejecting the whole set with the reason (the old values
  stay) — the generate_parameter_library pattern.
- stamp helpers convert between integer nanoseconds and builtin_interfaces/Time.
"""

import math

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType, SetParametersResult)
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from .stamps import ns_to_time, seconds_to_ns, time_to_ns  # noqa: F401  (re-exported for the nodes)

# --- QoS of the skintrace graph ------------------------------------------------
# Temperatures use sensor-data QoS (best effort). Everything else is reliable.
# Publishers of commands and per-sample state keep a transient-local history of
# 1000 samples: a reader that matches late (a recorder whose discovery with
# this publisher finished after the loop started) still gets every sample,
# the way rosbag2 records transient-local topics. Subscribers in the loop use
# volatile QoS, so a restarted node never acts on stale history.

#: Subscriptions to commands: reliable, volatile.
COMMAND_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         history=HistoryPolicy.KEEP_LAST, durability=DurabilityPolicy.VOLATILE)
#: Publishers of commands (HeatingPower, FrequencyCommand) and of per-sample
#: state (PlantState, ControllerState, /clock); also what analysis subscribers
#: (recorder, monitor, tests) request, to receive the history.
STATE_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                       history=HistoryPolicy.KEEP_LAST,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
COMMAND_PUB_QOS = STATE_QOS
#: Subscriptions of the controller (to FrequencyCommand) and the commander (to
#: HeatingPower): reliable, transient-local, depth 10. A subscription that
#: matches late, or after a restart, receives the latest few commands; stale
#: ones are then ignored by their stamps. (Depth 1 lost a request when two
#: arrived between two takes.)
LATEST_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                        history=HistoryPolicy.KEEP_LAST,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)
CLOCK_QOS = STATE_QOS

_TYPES = {
    bool: ParameterType.PARAMETER_BOOL,
    int: ParameterType.PARAMETER_INTEGER,
    float: ParameterType.PARAMETER_DOUBLE,
    str: ParameterType.PARAMETER_STRING,
}


def declare(node, name, default, description, units='', lo=None, hi=None, read_only=False,
            choices=None, step=0.0, type_=None):
    """Declare ``name`` on ``node`` with a descriptor; returns the current value.

    Parameters
    ----------
    node : rclpy.node.Node
    name : str
    default : bool, int, float, str or list
    description : str
        What it is; the units and choices are appended.
    units : str
        Physical units, e.g. ``'rad/s'``, ``'degC'``.
    lo, hi : number, optional
        Inclusive range (floating point or integer by the default's type).
    read_only : bool
        Structural parameter, fixed after start.
    choices : sequence of str, optional
        Allowed string values (checked by :class:`ParameterValidator`).
    """
    text = description
    if units:
        text += f' [{units}]'
    if choices:
        text += ' (one of: ' + ', '.join(choices) + ')'
    kind = type_ or type(default)
    desc = ParameterDescriptor(name=name, description=text, read_only=read_only)
    if kind in _TYPES:
        desc.type = _TYPES[kind]
    if lo is not None and hi is not None:
        if kind is float:
            desc.floating_point_range = [FloatingPointRange(
                from_value=float(lo), to_value=float(hi), step=float(step))]
        elif kind is int:
            desc.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=int(step))]
    if choices:
        desc.additional_constraints = 'one of: ' + ', '.join(choices)
    return node.declare_parameter(name, default, desc).value


class ParameterValidator:
    """Checks for an on-set-parameters callback.

    ``checks[name](value) -> str | None`` returns a reason to reject, and
    ``cross_check(candidate: dict) -> str | None`` sees the full candidate set of
    values (current ones updated with the request). ``apply(changes: dict)`` is
    called only after everything passed, and may itself raise ValueError with a
    reason (e.g. a controller that refuses a retune); then nothing changes.
    """

    def __init__(self, node, checks=None, cross_check=None, apply=None):
        self._node = node
        self.checks = dict(checks or {})
        self.cross_check = cross_check
        self.apply = apply
        node.add_on_set_parameters_callback(self._on_set)

    def current(self):
        return {n: p.value for n, p in self._node._parameters.items()}  # noqa: SLF001

    def _on_set(self, params):
        candidate = self.current()
        changes = {}
        for p in params:
            value = p.value
            check = self.checks.get(p.name)
            if check is not None:
                reason = check(value)
                if reason:
                    return SetParametersResult(successful=False, reason=f'{p.name}: {reason}')
            candidate[p.name] = value
            changes[p.name] = value
        if self.cross_check is not None:
            reason = self.cross_check(candidate)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        if self.apply is not None and changes:
            try:
                self.apply(changes)
            except ValueError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)


def finite_in(lo, hi):
    """A check: value is a finite number in [lo, hi]."""
    def check(value):
        try:
            x = float(value)
        except (TypeError, ValueError):
            return f'must be a number, got {value!r}'
        if not math.isfinite(x):
            return f'must be finite, got {x!r}'
        if x < lo or x > hi:
            return f'must lie in [{lo:g}, {hi:g}], got {x:g}'
        return None
    return check


def one_of(*choices):
    def check(value):
        if value not in choices:
            return f'must be one of {", ".join(choices)}, got {value!r}'
        return None
    return check


def enable_stack_dump():
    """SIGUSR1 dumps every thread's Python stack to stderr (the node's log).

    The runner sends it to a node that has not stopped within its SIGINT
    deadline, before escalating to SIGTERM, so a hang says where it hangs.
    """
    import faulthandler
    import signal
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
    prio = declare(node, 'realtime_priority', 0,
                   'SCHED_FIFO priority of all threads of this node process (0: normal '
                   'scheduling); for real-time mode', 'priority', 0, 99, read_only=True)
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


#: Longest teardown (executor shutdown, destroy_node, rclpy shutdown) after the spin
#: ended before the process dumps its stacks and exits (code 1): every node stops
#: within 2 s of SIGINT [s].
STOP_DEADLINE_S = 1.5


def run_node(node_class, args=None, name=None):
    """The Jazzy ``main()`` shape, once for every skintrace node.

    init; build the node; spin it with :func:`skintrace_infra.executor.make_executor`
    (until ``node.done`` completes, if the node has
    such a future); KeyboardInterrupt / ExternalShutdownException end it
    cleanly; so does a RuntimeError raised by rclpy *after* the context was
    shut down (SIGINT arriving while a message is being taken); a ValueError
    or rclpy ParameterException from the node's configuration (e.g. a parameter
    out of its descriptor's range) is one line on stderr and exit code 2;
    finally destroy_node and try_shutdown; then the process ends with the exit
    code (:func:`end_process`: no interpreter teardown).
    """
    import sys

    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.executors import ExternalShutdownException

    from .executor import make_executor
    enable_stack_dump()
    rclpy.init(args=args)
    node = None
    executor = None
    code = 0
    try:
        executor = make_executor()
        node = node_class()
        apply_realtime_priority(node)
        done = getattr(node, 'done', None)
        if done is not None:
            rclpy.spin_until_future_complete(node, done, executor=executor)
            if hasattr(node, 'flush'):
                node.flush()
        else:
            rclpy.spin(node, executor=executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        if rclpy.ok():
            raise
    except (ValueError, ParameterException) as exc:
        # a bad configuration (a parameter out of its range, of the wrong type, a
        # file that does not exist...): one line, exit code 2
        print(f'{name or node_class.__name__}: error: {exc}', file=sys.stderr, flush=True)
        code = 2
    finally:
        # bounded stop: should the teardown hang (seen once in destroy_node under
        # load), faulthandler's own C thread (it needs no GIL) dumps every thread's
        # stack into the log and ends the process with exit code 1 after this long
        import faulthandler
        faulthandler.dump_traceback_later(STOP_DEADLINE_S, exit=True)
        if executor is not None:
            executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        faulthandler.cancel_dump_traceback_later()
    end_process(code)


def declare_ranged(node, name, default, description, read_only=False, unit=None,
                   int_range=None, float_range=None, ptype=None):
    """:func:`declare` in the (unit, int_range, float_range) spelling used by the bag
    recorder and player; ``default`` may be a ``Parameter.Type`` (declared by type,
    no value). A string-array parameter comes back as a list of str."""
    from rclpy.parameter import Parameter
    text = description + (f' [{unit}]' if unit else '')
    desc = ParameterDescriptor(name=name, description=text, read_only=read_only)
    if ptype is not None:
        desc.type = ptype
    if int_range is not None:
        desc.integer_range = [IntegerRange(from_value=int_range[0], to_value=int_range[1],
                                           step=0)]
    if float_range is not None:
        desc.floating_point_range = [FloatingPointRange(
            from_value=float(float_range[0]), to_value=float(float_range[1]), step=0.0)]
    value = node.declare_parameter(name, default, desc).value
    if isinstance(default, (list, Parameter.Type)):
        return [str(v) for v in (value or [])]
    return value
