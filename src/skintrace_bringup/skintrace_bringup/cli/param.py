"""``skintrace param list|get|set|describe NODE [NAME] [VALUE]``: a thin client over
the standard parameter services (the same services ``ros2 param`` uses).

A rejected set prints the node's reason and exits 1; nothing changes on the node.

Offline, from the parameter schemas (no ROS graph):
``skintrace param docs [--out FILE]`` prints (or writes) ``docs/parameters.md``;
``skintrace param check FILE`` checks a parameter file (values against their
specs, loop-wide values agreeing across the nodes): exit 0, or 1 with one line
per problem.
"""

import sys

from .output import print_json


def add_arguments(parser):
    parser.add_argument('action', choices=('list', 'get', 'set', 'describe', 'docs', 'check'))
    parser.add_argument('node', nargs='?',
                        help='fully qualified node name, e.g. /ladrc_controller (check: the '
                             'parameter FILE)')
    parser.add_argument('name', nargs='?', help='parameter name')
    parser.add_argument('value', nargs='?', help='new value (YAML syntax, as ros2 param set)')
    parser.add_argument('--timeout-s', type=float, default=10.0,
                        help='deadline for finding the node and its answer [s]')
    parser.add_argument('--json', action='store_true')
    parser.add_argument('--out', metavar='FILE', default=None,
                        help='docs: write the Markdown to FILE instead of stdout')


def run(args):
    if args.action == 'docs':
        return _docs(args)
    if args.action == 'check':
        return _check(args)
    if not args.node:
        raise ValueError(f'param {args.action} needs a NODE')
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from rcl_interfaces.msg import ParameterType

    from ..graph import ParamClient, parse_value
    node_name = args.node if args.node.startswith('/') else '/' + args.node
    if args.action in ('get', 'set', 'describe') and not args.name:
        raise ValueError(f'param {args.action} needs a parameter NAME')
    if args.action == 'set' and args.value is None:
        raise ValueError('param set needs a VALUE')
    ctx = rclpy.Context()
    rclpy.init(args=[], context=ctx)
    node = rclpy.create_node('skintrace_param_client', context=ctx,
                             start_parameter_services=False)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    try:
        try:
            client = ParamClient(node, ex, node_name, timeout_s=args.timeout_s)
        except TimeoutError as exc:
            print(f'skintrace param: {exc}', file=sys.stderr)
            return 2
        if args.action == 'list':
            names = client.list()
            if args.json:
                print_json({'node': node_name, 'parameters': names})
            else:
                print('\n'.join(names))
            return 0
        if args.action in ('get', 'set', 'describe') \
                and args.name not in client.describe([args.name]):
            print(f'skintrace param: {node_name} has no parameter {args.name!r}',
                  file=sys.stderr)
            return 1
        if args.action == 'get':
            value = client.get([args.name]).get(args.name)
            if value is None:
                print(f'skintrace param: {node_name} has no parameter {args.name!r}', file=sys.stderr)
                return 1
            if args.json:
                print_json({'node': node_name, 'name': args.name, 'value': _plain(value)})
            else:
                print(_plain(value))
            return 0
        if args.action == 'describe':
            d = client.describe([args.name])[args.name]
            info = {'node': node_name, 'name': d.name, 'type': type_name(d.type),
                    'description': d.description, 'read_only': d.read_only,
                    'additional_constraints': d.additional_constraints,
                    'floating_point_range': [(r.from_value, r.to_value) for r in d.floating_point_range],
                    'integer_range': [(r.from_value, r.to_value) for r in d.integer_range]}
            if args.json:
                print_json(info)
            else:
                for k, v in info.items():
                    print(f'{k}: {v}')
            return 0
        value = parse_value(args.value)
        d = client.describe([args.name])[args.name]
        if d.type == ParameterType.PARAMETER_DOUBLE and isinstance(value, int) \
                and not isinstance(value, bool):
            value = float(value)   # '5' for a double parameter means 5.0
        elif d.type == ParameterType.PARAMETER_STRING and not isinstance(value, str):
            value = args.value
        ok, reason = client.set({args.name: value})[args.name]
        if args.json:
            print_json({'node': node_name, 'name': args.name, 'value': _plain(value),
                        'successful': ok, 'reason': reason})
        elif ok:
            print('Set parameter successful')
        else:
            print(f'Setting parameter failed: {reason}')
        return 0 if ok else 1
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def type_name(code):
    """The name of an rcl_interfaces ParameterType code ('double' for 3), as ros2 param
    describe prints it."""
    from rcl_interfaces.msg import ParameterType
    for attr in dir(ParameterType):
        if attr.startswith('PARAMETER_') and getattr(ParameterType, attr) == code:
            return attr[len('PARAMETER_'):].lower().replace('_', ' ')
    return f'unknown ({code})'


def _plain(v):
    if hasattr(v, 'tolist'):
        return v.tolist()
    if isinstance(v, (list, tuple)):
        return list(v)
    return v


def _docs(args):
    from ..parameters import render_docs
    text = render_docs()
    if args.out:
        with open(args.out, 'w', encoding='utf-8') as fh:
            fh.write(text)
        print(f'wrote {args.out}')
    else:
        sys.stdout.write(text)
    return 0


def _check(args):
    from ..parameters import check_param_file
    if not args.node:
        raise ValueError('param check needs a parameter FILE')
    found = check_param_file(args.node)
    if args.json:
        print_json({'file': args.node, 'ok': not found, 'problems': found})
    else:
        for line in found:
            print(f'{args.node}: {line}', file=sys.stderr)
        if not found:
            print(f'{args.node}: ok')
    return 1 if found else 0
