"""``./skintrace up --opcua [PORT]``: the OPC UA gateway's options and its one node spec.

``--opcua [PORT]`` (default 4840, on 127.0.0.1), ``--opcua-users FILE``,
``--opcua-pki DIR`` and ``--opcua-allow-anonymous`` are the gateway's
parameters ``port``, ``users_file``, ``pki_dir``, ``allow_anonymous``. A launch
of one circuit (``ros2 launch skintrace_bringup paper.launch.yaml opcua:=true
opcua_port:=4841 opcua_users:=FILE``, or ``up --arg opcua:=true ...``) starts the
gateway from the launch file's own arguments instead.
``up`` starts one gateway beside the launch file's nodes, at the root
namespace, serving every circuit of ``--circuits N`` (its parameter
``circuits``) on the one port (:class:`OpcUaExtension`, one of ``up``'s
extensions). The users file is checked before any node starts (one line,
exit 2).
"""

import os

EXECUTABLE = 'opcua_gateway'


def add_arguments(parser):
    parser.add_argument('--opcua', nargs='?', type=int, const=4840, default=None, metavar='PORT',
                        help='OPC UA server for the DCS on opc.tcp://127.0.0.1:PORT/skintrace '
                             '(default 4840; every circuit of --circuits N in the one server); '
                             'needs --opcua-users')
    parser.add_argument('--opcua-users', metavar='FILE', default=None,
                        help='users and roles of the OPC UA server (skintrace opcua user add)')
    parser.add_argument('--opcua-pki', metavar='DIR', default=None,
                        help='its PKI folder: own/, trusted/certs/, rejected/certs/ '
                             '(default opcua_pki)')
    parser.add_argument('--opcua-allow-anonymous', action='store_true',
                        help='lab only: also offer security None and anonymous login')


def gateway_spec(args, namespaces):
    """The one ``opcua_gateway`` of a run (NodeSpec), or None without ``--opcua``.

    Raises
    ------
    ValueError
        A bad option or users file (one line, before any node starts).
    """
    port = getattr(args, 'opcua', None)
    if port is None:
        for opt in ('opcua_users', 'opcua_pki'):
            if getattr(args, opt, None):
                raise ValueError(f'--{opt.replace("_", "-")} needs --opcua')
        if getattr(args, 'opcua_allow_anonymous', False):
            raise ValueError('--opcua-allow-anonymous needs --opcua')
        return None
    if not 0 <= port < 65536:
        raise ValueError(f'--opcua takes a port 0..65535, got {port}')
    users = args.opcua_users
    if users:
        from .opcua_users import load_users
        load_users(users)     # UserFileError (a ValueError): one line before any node starts
        users = os.path.abspath(users)
    elif not args.opcua_allow_anonymous:
        raise ValueError('--opcua needs --opcua-users FILE (make it with `skintrace opcua user '
                         'add`), or --opcua-allow-anonymous for a lab')
    from .launch_file import NodeSpec
    return NodeSpec(package='skintrace_bringup', executable=EXECUTABLE, name=EXECUTABLE,
                    params={'port': int(port), 'users_file': users or '',
                            'pki_dir': os.path.abspath(args.opcua_pki or 'opcua_pki'),
                            'allow_anonymous': bool(args.opcua_allow_anonymous),
                            'circuits': [ns or '/' for ns in namespaces]},
                    output='log')


class OpcUaExtension:
    """``up``'s hook (the ``UpExtension`` interface of :mod:`.cli.up`)."""

    def add_arguments(self, parser):
        add_arguments(parser)

    def extra_specs(self, args, info):
        spec = gateway_spec(args, [c['namespace'] for c in info])
        self.endpoint = None
        if spec is None:
            return []
        from .opcua_space import endpoint_url
        self.endpoint = endpoint_url('127.0.0.1', spec.params['port'])
        return [spec]

    def attach(self, args, session):
        pass

    def summary(self, args, session):
        return {'opcua_endpoint': self.endpoint} if getattr(self, 'endpoint', None) else {}

    def table_rows(self, summary):
        ep = summary.get('opcua_endpoint')
        return [('OPC UA endpoint', ep, '')] if ep else []
