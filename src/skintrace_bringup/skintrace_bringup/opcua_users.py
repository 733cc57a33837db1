"""Users, roles and login throttling of the OPC UA gateway (pure: stdlib only).

The users file is YAML, one entry per user name::

    users:
      alice: {role: operator, password: "pbkdf2_sha256$600000$<salt b64>$<hash b64>"}

Only the salted hash is stored (PBKDF2-HMAC-SHA256, a random 16-byte salt per
user, the iteration count in the entry so that it can be raised later). The
file is written with mode 0600 and replaced atomically.

Roles (:data:`ROLES`): ``viewer`` reads, browses and subscribes; ``operator``
also writes the setpoint and calls ``ResetTrip``. Nobody may add or delete
nodes or references (:func:`may`). asyncua knows only its own Admin, User and
Anonymous roles and passes no caller to a method handler, so the gateway keeps
the role by user name and checks it on every write and every call.

:class:`LoginThrottle` counts failed logins and slows guessing down: after the
n-th failure in a row for a user name, every login of that name within
``base_delay_s * 2**(n-1)`` (capped at ``max_delay_s``) is refused without
checking the password (and counted as a failure). A success resets the name.
"""

import base64
import hashlib
import hmac
import os
import re
import secrets
import tempfile

import yaml

VIEWER = 'viewer'
OPERATOR = 'operator'
ROLES = (VIEWER, OPERATOR)

#: PBKDF2 iterations of a new hash (OWASP's figure for PBKDF2-HMAC-SHA256).
DEFAULT_ITERATIONS = 600_000
_SCHEME = 'pbkdf2_sha256'
_NAME = re.compile(r'^[A-Za-z0-9_.@-]{1,64}$')

#: What each role may do besides reading, browsing and subscribing.
_ACTIONS = {
    VIEWER: frozenset({'read', 'browse', 'subscribe'}),
    OPERATOR: frozenset({'read', 'browse', 'subscribe', 'write', 'call'}),
}


class UserFileError(ValueError):
    """A users file that cannot be read or a user that cannot be added (one line)."""


def hash_password(password, iterations=DEFAULT_ITERATIONS, salt=None):
    """The stored form of ``password``: ``pbkdf2_sha256$<iterations>$<salt>$<hash>``."""
    if not password:
        raise UserFileError('the password is empty')
    salt = secrets.token_bytes(16) if salt is None else salt
    digest = hashlib.pbkdf2_hmac('sha256', password.encode('utf-8'), salt, int(iterations))
    b64 = base64.b64encode
    return f'{_SCHEME}${int(iterations)}${b64(salt).decode()}${b64(digest).decode()}'


def check_password(password, stored):
    """True when ``password`` matches the stored hash (constant-time comparison)."""
    try:
        scheme, iterations, salt, digest = stored.split('$')
        if scheme != _SCHEME:
            return False
        expected = base64.b64decode(digest)
        got = hashlib.pbkdf2_hmac('sha256', (password or '').encode('utf-8'),
                                  base64.b64decode(salt), int(iterations))
    except (ValueError, AttributeError):
        return False
    return hmac.compare_digest(got, expected)


def load_users(path):
    """{name: (role, stored hash)} from a users file.

    Raises
    ------
    UserFileError
        Missing, unreadable or malformed file, an unknown role, or an entry
        without a hash (never a plain password).
    """
    try:
        with open(path, encoding='utf-8') as fh:
            data = yaml.safe_load(fh) or {}
    except FileNotFoundError:
        raise UserFileError(f'users file {path} does not exist') from None
    except (OSError, yaml.YAMLError) as exc:
        raise UserFileError(f'users file {path} cannot be read ({exc})') from None
    users = data.get('users') if isinstance(data, dict) else None
    if users is None:
        users = {}
    if not isinstance(users, dict):
        raise UserFileError(f'users file {path}: "users" must be a mapping of name to entry')
    out = {}
    for name, entry in users.items():
        if not isinstance(entry, dict):
            raise UserFileError(f'users file {path}: user {name!r} is not a mapping')
        role, stored = entry.get('role'), entry.get('password')
        if role not in ROLES:
            raise UserFileError(f'users file {path}: user {name!r} has role {role!r}; '
                                f'expected one of {", ".join(ROLES)}')
        if not isinstance(stored, str) or not stored.startswith(_SCHEME + '$'):
            raise UserFileError(f'users file {path}: user {name!r} has no {_SCHEME} hash')
        out[str(name)] = (role, stored)
    return out


def add_user(path, name, role, password, iterations=DEFAULT_ITERATIONS):
    """Add or replace ``name`` in the users file (created if missing); returns the entry.

    The file is written to a temporary file beside it (mode 0600) and renamed
    over the old one, so a reader never sees half a file.
    """
    if not isinstance(name, str) or not _NAME.match(name):
        raise UserFileError(f'user name {name!r}: 1-64 letters, digits or _.@-')
    if role not in ROLES:
        raise UserFileError(f'role {role!r}: expected one of {", ".join(ROLES)}')
    users = load_users(path) if os.path.exists(path) else {}
    users[name] = (role, hash_password(password, iterations))
    data = {'users': {n: {'role': r, 'password': h} for n, (r, h) in sorted(users.items())}}
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix='.users.', dir=folder)
    try:
        os.fchmod(fd, 0o600)
        with os.fdopen(fd, 'w', encoding='utf-8') as fh:
            yaml.safe_dump(data, fh, sort_keys=True)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return users[name]


#: A hash checked for unknown user names, so that they cost as much as a wrong password.
_DUMMY = None


def authenticate(users, name, password):
    """The role of ``name`` when ``password`` is right, else None."""
    global _DUMMY
    entry = users.get(name) if isinstance(name, str) else None
    if entry is None:
        if _DUMMY is None:
            _DUMMY = hash_password('-', DEFAULT_ITERATIONS)
        check_password(password, _DUMMY)
        return None
    role, stored = entry
    return role if check_password(password, stored) else None


def may(role, action):
    """True when ``role`` may do ``action`` (read, browse, subscribe, write, call).

    Adding or deleting nodes or references is allowed to no role.
    """
    return action in _ACTIONS.get(role, frozenset())


class LoginThrottle:
    """Failed-login counter and slow-down (see the module docstring).

    Parameters
    ----------
    base_delay_s : float
        Refusal window after the first failure of a name [s].
    max_delay_s : float
        Longest window [s].
    """

    def __init__(self, base_delay_s=0.25, max_delay_s=10.0):
        self.base_delay_s = float(base_delay_s)
        self.max_delay_s = float(max_delay_s)
        self.failed_total = 0       # every refused login (wrong, unknown or throttled)
        self.throttled_total = 0    # refused unchecked, inside a window
        self.last_failed_user = ''
        self._streak = {}           # name -> consecutive failures
        self._until = {}            # name -> monotonic time the window ends [s]

    def delay_s(self, name):
        """Length of the window that the next failure of ``name`` opens [s]."""
        n = self._streak.get(name, 0) + 1
        return min(self.max_delay_s, self.base_delay_s * 2.0 ** (n - 1))

    def blocked(self, name, now_s):
        """True while ``name`` is inside its refusal window at ``now_s`` (monotonic) [s]."""
        return now_s < self._until.get(name, float('-inf'))

    def attempt(self, name, now_s, check):
        """Run one login: ``check()`` -> bool unless blocked; True when admitted."""
        key = name if isinstance(name, str) else ''
        if self.blocked(key, now_s):
            self.throttled_total += 1
            self._fail(key, now_s, extend=False)
            return False
        if check():
            self._streak.pop(key, None)
            self._until.pop(key, None)
            return True
        self._fail(key, now_s, extend=True)
        return False

    def _fail(self, key, now_s, extend):
        self.failed_total += 1
        self.last_failed_user = key
        if extend:
            self._until[key] = now_s + self.delay_s(key)
            self._streak[key] = self._streak.get(key, 0) + 1

    def streak(self, name):
        """Consecutive failures of ``name`` since its last success."""
        return self._streak.get(name, 0)
