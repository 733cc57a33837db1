"""``skintrace opcua user add|list``: the users file of the OPC UA gateway.

``user add --users FILE --name NAME --role viewer|operator`` reads the password
from standard input (one line; asked twice without echo on a terminal) and
stores a salted PBKDF2 hash only, never the password
(:mod:`skintrace_bringup.opcua_users`). The file is created with mode 0600. An
existing user is replaced (a new password or role). ``user list`` prints the
names and roles.
"""

import getpass
import sys

from .output import print_json


def add_arguments(parser):
    parser.add_argument('what', choices=('user',))
    parser.add_argument('action', choices=('add', 'list'))
    parser.add_argument('--users', metavar='FILE', required=True, help='the users file (YAML)')
    parser.add_argument('--name', help='user name (add)')
    parser.add_argument('--role', choices=('viewer', 'operator'), help='role (add)')
    parser.add_argument('--iterations', type=int, default=None,
                        help='PBKDF2 iterations of the hash (default 600000)')
    parser.add_argument('--json', action='store_true')


def _read_password():
    if sys.stdin.isatty():
        first = getpass.getpass('password: ')
        if getpass.getpass('again: ') != first:
            raise ValueError('the two passwords differ')
        return first
    line = sys.stdin.readline()
    return line[:-1] if line.endswith('\n') else line


def run(args):
    from ..opcua_users import DEFAULT_ITERATIONS, add_user, load_users
    if args.action == 'list':
        users = load_users(args.users)
        if args.json:
            print_json({'users': [{'name': n, 'role': r} for n, (r, _) in sorted(users.items())]})
        else:
            for name, (role, _) in sorted(users.items()):
                print(f'{name}\t{role}')
        return 0
    if not args.name or not args.role:
        raise ValueError('user add needs --name and --role')
    iterations = args.iterations or DEFAULT_ITERATIONS
    if iterations < 1000:
        raise ValueError(f'--iterations {iterations}: at least 1000')
    password = _read_password()
    role, _ = add_user(args.users, args.name, args.role, password, iterations)
    if args.json:
        print_json({'users_file': args.users, 'name': args.name, 'role': role})
    else:
        print(f'{args.name} ({role}) stored in {args.users} (salted hash only)')
    return 0
