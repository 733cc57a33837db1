"""``skintrace reset-trip [NODE] [--reason TEXT]``: clear a controller's latched
over-temperature trip through its ``~/reset_trip`` service (skintrace_msgs/ResetTrip),
the same service Foxglove calls. ``skintrace reset-trip --limiter [LIMITER]``: clear the
independent temperature limiter's latched trip through its ``~/reset`` service
(skintrace_msgs/ResetLimiter), with the operator credential read from standard input.

The node decides: the controller refuses while the temperature is not back below
``trip_c - alarm_hysteresis_c``; the limiter refuses without its credential, while its
own reading is not below ``limit_c - hysteresis_k``, while the earth leakage is at or
above its trip level, and while it is locked out after repeated wrong credentials. The
verb prints the node's message.

The limiter needs its own credential, so it is reached only with ``--limiter``; the
credential is never a flag (it would show in the process list and the shell's
history): it is the first line of standard input, or typed at a prompt that does not
echo when standard input is a terminal. Without ``--limiter`` the verb does not touch
the limiter; when the limiter of the controller's namespace is tripped (so the heating
stays off whatever the controller does), it says so and how to reset it.

Exit 0: cleared (or no trip was latched); 1: the node refused; 2: bad usage, no
credential, or no such service within ``--timeout-s``.
"""

import math
import sys

from .output import print_json

DEFAULT_NODE = '/ladrc_controller'
DEFAULT_LIMITER = '/temperature_limiter'
#: how long the verb listens for the limiter's latched state after a controller reset [s],
#: and after how long it stops early when nothing publishes that state [s]
LIMITER_LOOK_S = 10.0
LIMITER_ABSENT_S = 5.0


def add_arguments(parser):
    parser.add_argument('node', nargs='?', default=None,
                        help=f'fully qualified controller name ({DEFAULT_NODE}; '
                             'e.g. /circuit_2/ladrc_controller)')
    parser.add_argument('--limiter', nargs='?', const=DEFAULT_LIMITER, default=None,
                        metavar='LIMITER',
                        help='reset the independent temperature limiter instead (default '
                             f'{DEFAULT_LIMITER}); its credential is read from standard input')
    parser.add_argument('--reason', default='skintrace reset-trip',
                        help='who and why, for the node\'s log (default "skintrace reset-trip")')
    parser.add_argument('--timeout-s', type=float, default=10.0,
                        help='deadline for finding the service and its answer [s] (10)')
    parser.add_argument('--json', action='store_true',
                        help='print one JSON object {node, success, message} (with --limiter: '
                             'also "target": "limiter"; without it: "limiter_tripped" and '
                             '"limiter_cause" when the limiter was seen)')


def _full_name(node, suffix):
    from rclpy.validate_full_topic_name import validate_full_topic_name
    from rclpy.exceptions import InvalidTopicNameException
    name = node if node.startswith('/') else '/' + node
    name = name.rstrip('/') + suffix
    try:
        validate_full_topic_name(name)
    except InvalidTopicNameException:
        raise ValueError(f'{node!r} is not a valid node name') from None
    return name


def service_name(node):
    """The reset service of the controller called ``node`` (a ROS node name)."""
    return _full_name(node, '/reset_trip')


def limiter_service_name(node):
    """The reset service of the limiter called ``node`` (a ROS node name)."""
    return _full_name(node, '/reset')


def namespace_of(node):
    """The namespace of a fully qualified node name ('' for the root namespace)."""
    name = node if node.startswith('/') else '/' + node
    return name.rstrip('/').rsplit('/', 1)[0]


def limiter_of(controller):
    """(limiter node, its state topic) in the namespace of ``controller``."""
    ns = namespace_of(controller)
    return f'{ns}{DEFAULT_LIMITER}', f'{ns}/limiter/state'


def read_credential(stdin=None, prompt=None):
    """The credential: the first line of ``stdin`` (without its line end), or typed at a
    non-echoing prompt when it is a terminal. ValueError when there is none."""
    stdin = sys.stdin if stdin is None else stdin
    if prompt is None:
        import getpass
        prompt = getpass.getpass
    if stdin is None:
        raise ValueError('no standard input to read the limiter credential from')
    if stdin.isatty():
        line = prompt('limiter credential: ')
    else:
        line = stdin.readline()
    line = line.rstrip('\r\n') if line else ''
    if not line:
        raise ValueError('no limiter credential on standard input (give it as its first '
                         'line, e.g. from a file or a password manager; never as a flag)')
    return line


class _Ros:
    """A private context, node and executor for one verb run."""

    def __init__(self):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.rclpy = rclpy
        self.ctx = rclpy.Context()
        rclpy.init(args=[], context=self.ctx)
        self.node = rclpy.create_node('skintrace_reset_trip', context=self.ctx,
                                      start_parameter_services=False)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)

    def call(self, srv_type, name, request, timeout_s, what):
        """The service's answer, or None after printing why (no service, no answer)."""
        import time
        from ..graph import spin_until
        client = self.node.create_client(srv_type, name)
        deadline = time.monotonic() + timeout_s
        while not client.service_is_ready():
            if time.monotonic() > deadline:
                print(f'skintrace reset-trip: no service {name} within {timeout_s:g} s '
                      f'(is the {what} running, in this ROS domain?)', file=sys.stderr)
                return None
            self.ex.spin_once(timeout_sec=0.05)
        try:   # the answer within what is left of the same deadline
            return spin_until(self.ex, client.call_async(request),
                              max(deadline - time.monotonic(), 0.0))
        except TimeoutError:
            print(f'skintrace reset-trip: {name} did not answer within '
                  f'{timeout_s:g} s', file=sys.stderr)
            return None

    def watch_limiter(self, topic):
        """Subscribe the limiter's (latched) state on ``topic``; :meth:`latest_limiter_state`
        returns the newest one (subscribed early: discovery runs during the service call)."""
        import time
        from skintrace_infra.qos import LATEST_QOS
        from skintrace_msgs.msg import LimiterState
        self._limiter_states, self._limiter_topic = [], topic
        self._watch_t0 = time.monotonic()
        self.node.create_subscription(LimiterState, topic, self._limiter_states.append,
                                      LATEST_QOS)

    def latest_limiter_state(self, look_s):
        """The limiter's newest state, or None when none arrived within ``look_s`` from
        now (or nothing publishes it ``LIMITER_ABSENT_S`` after the subscription)."""
        import time
        got, topic, t0 = self._limiter_states, self._limiter_topic, self._watch_t0
        t_look = time.monotonic()
        while not got and time.monotonic() - t_look < look_s:
            if time.monotonic() - t0 > LIMITER_ABSENT_S and \
                    self.node.count_publishers(topic) == 0:
                break
            self.ex.spin_once(timeout_sec=0.05)
        # the latched history arrives in order: let the rest of it in
        t1 = time.monotonic()
        while got and time.monotonic() - t1 < 0.2:
            self.ex.spin_once(timeout_sec=0.05)
        return got[-1] if got else None

    def close(self):
        self.ex.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.ctx)


def _report(args, node, res, extra=None):
    if args.json:
        print_json({'node': node, 'success': bool(res.success), 'message': res.message,
                    **(extra or {})})
    elif res.success:
        print(f'{node}: {res.message}')
    else:
        print(f'{node}: refused: {res.message}', file=sys.stderr)
    return 0 if res.success else 1


def run(args):
    if not (math.isfinite(args.timeout_s) and 0.0 < args.timeout_s <= 3600.0):
        raise ValueError(f'--timeout-s must lie in (0, 3600] s, got {args.timeout_s}')
    if args.limiter is not None and args.node is not None:
        raise ValueError('give either a controller NODE or --limiter [LIMITER], not both: '
                         'the two trips are reset separately')
    if args.limiter is not None:
        return _run_limiter(args)
    return _run_controller(args)


def _run_limiter(args):
    name = limiter_service_name(args.limiter)
    credential = read_credential()     # before ROS starts: a missing one costs nothing
    from skintrace_msgs.srv import ResetLimiter
    ros = _Ros()
    try:
        res = ros.call(ResetLimiter, name, ResetLimiter.Request(
            credential=credential, reason=str(args.reason)), args.timeout_s, 'limiter')
        if res is None:
            return 2
        return _report(args, args.limiter, res, {'target': 'limiter'})
    finally:
        ros.close()


def _run_controller(args):
    node = args.node or DEFAULT_NODE
    name = service_name(node)
    limiter, topic = limiter_of(node)
    from skintrace_msgs.srv import ResetTrip
    ros = _Ros()
    try:
        ros.watch_limiter(topic)
        res = ros.call(ResetTrip, name, ResetTrip.Request(reason=str(args.reason)),
                       args.timeout_s, 'controller')
        state = ros.latest_limiter_state(min(LIMITER_LOOK_S, args.timeout_s))
        extra = {}
        if state is not None:
            extra = {'limiter_tripped': state.mode == 'tripped', 'limiter_cause': state.cause}
            if state.mode == 'tripped':
                print(f'skintrace reset-trip: the independent limiter {limiter} is tripped '
                      f'({state.cause}): the heating stays off whatever the controller does. '
                      'This verb did not reset it; it needs its own credential: '
                      f'skintrace reset-trip --limiter {limiter} (the credential on standard '
                      'input)', file=sys.stderr)
        if res is None:
            return 2
        return _report(args, node, res, extra)
    finally:
        ros.close()
