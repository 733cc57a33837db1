"""The operator credential a limiter reset needs, checked against a salted hash.

The limiter's configuration holds ``scrypt$N$R$P$SALT_HEX$HASH_HEX`` (never the
credential itself): :func:`hash_credential` writes it (``skintrace`` has no
verb for it yet; ``python -m skintrace_protection.credential`` prints one for a
credential read from stdin), :func:`verify_credential` checks a candidate in
constant time. scrypt (``hashlib.scrypt``) is a memory-hard key-derivation
function: a leaked configuration file does not give the credential away
cheaply. :class:`CredentialGuard` locks the check out after repeated wrong
credentials (each lockout twice as long as the one before, up to a ceiling), so
that guessing costs wall time and shows on ``/diagnostics``. Pure (hashlib,
hmac, os only; the guard is given the wall time).
"""

import hashlib
import hmac
import os

SCHEME = 'scrypt'
#: scrypt cost parameters: N (CPU/memory cost, a power of 2), r (block size), p.
DEFAULT_N, DEFAULT_R, DEFAULT_P = 2 ** 14, 8, 1
_DKLEN = 32


def _derive(secret, salt, n, r, p):
    return hashlib.scrypt(secret.encode('utf-8'), salt=salt, n=n, r=r, p=p, dklen=_DKLEN,
                          maxmem=128 * r * (n + p + 2) + 1024 * 1024)


def hash_credential(secret, salt=None, n=DEFAULT_N, r=DEFAULT_R, p=DEFAULT_P):
    """The stored form of ``secret`` (str): ``'scrypt$N$R$P$SALT_HEX$HASH_HEX'``.

    ``salt`` (bytes): random 16 bytes when None.
    """
    if not isinstance(secret, str) or not secret:
        raise ValueError('a credential must be a non-empty string')
    salt = os.urandom(16) if salt is None else bytes(salt)
    digest = _derive(secret, salt, n, r, p)
    return f'{SCHEME}${n}${r}${p}${salt.hex()}${digest.hex()}'


def parse_stored(stored):
    """(n, r, p, salt, digest) of a stored hash; ValueError with the reason."""
    parts = str(stored).split('$')
    if len(parts) != 6 or parts[0] != SCHEME:
        raise ValueError("a credential hash is 'scrypt$N$R$P$SALT_HEX$HASH_HEX'")
    try:
        n, r, p = (int(x) for x in parts[1:4])
        salt, digest = bytes.fromhex(parts[4]), bytes.fromhex(parts[5])
    except ValueError:
        raise ValueError('credential hash: N, R, P must be integers and SALT, HASH hex') from None
    if n < 2 or n & (n - 1) or r < 1 or p < 1 or len(salt) < 8 or len(digest) != _DKLEN:
        raise ValueError('credential hash: N a power of 2, R, P >= 1, a salt of >= 8 bytes '
                         f'and a {_DKLEN}-byte hash')
    return n, r, p, salt, digest


def verify_credential(candidate, stored):
    """True when ``candidate`` (str) matches the stored hash (constant-time compare)."""
    if not isinstance(candidate, str) or not candidate:
        return False
    n, r, p, salt, digest = parse_stored(stored)
    return hmac.compare_digest(_derive(candidate, salt, n, r, p), digest)


class CredentialGuard:
    """Count wrong credentials; lock the check out after every ``attempts`` in a row.

    The n-th lockout lasts ``min(lockout_s * 2 ** (n - 1), max_lockout_s)`` of wall time;
    while locked out every attempt is refused without being checked (the right
    credential too, so that guessing on through a lockout gains nothing) and is not
    counted. A right credential outside a lockout clears the count and the doubling.

    Parameters
    ----------
    attempts : int >= 1
        Wrong credentials in a row that start a lockout [-].
    lockout_s : float > 0
        Duration of the first lockout [s].
    max_lockout_s : float >= lockout_s
        Longest lockout [s].
    """

    def __init__(self, attempts=3, lockout_s=30.0, max_lockout_s=900.0):
        attempts = int(attempts)
        lockout_s, max_lockout_s = float(lockout_s), float(max_lockout_s)
        if attempts < 1:
            raise ValueError(f'reset_lockout_attempts must be >= 1, got {attempts}')
        if not (0.0 < lockout_s <= max_lockout_s < float('inf')):
            raise ValueError('need 0 < reset_lockout_s <= reset_lockout_max_s (finite), got '
                             f'{lockout_s!r}, {max_lockout_s!r}')
        self.attempts, self.lockout_s, self.max_lockout_s = attempts, lockout_s, max_lockout_s
        self.failures = 0           # wrong credentials since the last right one [-]
        self.wrong_total = 0        # wrong credentials since start [-]
        self.lockouts = 0           # lockouts since the last right credential [-]
        self.locked_until_s = None  # wall time the present lockout ends [s]; None: none

    def remaining_s(self, now_s):
        """Wall time left of the present lockout [s] (0.0: not locked out)."""
        if self.locked_until_s is None:
            return 0.0
        return max(self.locked_until_s - float(now_s), 0.0)

    def check(self, candidate, stored, now_s):
        """(accepted, reason): the credential against the stored hash at wall time
        ``now_s`` [s]; ``reason`` '' when accepted."""
        left = self.remaining_s(now_s)
        if left > 0.0:
            return False, (f'locked out for {left:.0f} s more after {self.failures} wrong '
                           'credentials in a row (no credential is checked until then)')
        if verify_credential(candidate, stored):
            self.failures = self.lockouts = 0
            self.locked_until_s = None
            return True, ''
        self.failures += 1
        self.wrong_total += 1
        if self.failures % self.attempts == 0:
            self.lockouts += 1
            dur = min(self.lockout_s * 2.0 ** (self.lockouts - 1), self.max_lockout_s)
            self.locked_until_s = float(now_s) + dur
            return False, (f'credential refused; {self.failures} wrong in a row: locked out '
                           f'for {dur:g} s')
        left_n = self.attempts - self.failures % self.attempts
        return False, f'credential refused ({left_n} more before a lockout)'


if __name__ == '__main__':   # pragma: no cover - an operator's tool
    import sys
    print(hash_credential(sys.stdin.readline().rstrip('\n')))


__all__ = ['hash_credential', 'verify_credential', 'parse_stored', 'CredentialGuard']
