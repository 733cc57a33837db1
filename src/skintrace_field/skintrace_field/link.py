"""The bridges' Modbus TCP link: a pymodbus client with reconnect backoff, causes
instead of exceptions, and the link's statistics (no rclpy).

Every call returns data or a cause (a string), never raises: an exception
response is ``'exception 2 (illegal data address)'`` and the connection stays;
a timeout, a broken connection or a malformed answer closes the connection
(a late answer must not be taken for the next request's) and the link
reconnects on a later call, waiting ``backoff_min_s`` first and doubling the wait
after each failed attempt up to ``backoff_max_s``. :attr:`ModbusLink.stats`
counts requests, errors and reconnects and keeps the newest round-trip times.
"""

from collections import deque
from dataclasses import dataclass, field
import logging
import time

EXCEPTION_TEXT = {1: 'illegal function', 2: 'illegal data address', 3: 'illegal data value',
                  4: 'server device failure', 5: 'acknowledge', 6: 'server device busy',
                  10: 'gateway path unavailable', 11: 'gateway target failed to respond'}


@dataclass
class LinkStats:
    """Counters of one link."""

    requests: int = 0
    errors: int = 0
    reconnects: int = 0
    connects: int = 0
    round_trips_s: deque = field(default_factory=lambda: deque(maxlen=2000))
    last_error: str = ''

    def percentile_ms(self, q):
        """The ``q`` percentile (0..100) of the kept round-trip times [ms] (None: none)."""
        xs = sorted(self.round_trips_s)
        if not xs:
            return None
        i = min(len(xs) - 1, max(0, int(round(q / 100.0 * (len(xs) - 1)))))
        return 1000.0 * xs[i]


class ModbusLink:
    """See the module doc.

    Parameters
    ----------
    host : str
    port : int
    unit_id : int
    timeout_s : float
        Wait for an answer [s, wall].
    backoff_min_s, backoff_max_s : float
        Reconnect waits [s, wall].
    clock : callable
        Monotonic wall clock [s] (tests pass their own).
    """

    def __init__(self, host, port, unit_id=1, timeout_s=0.5, backoff_min_s=0.1,
                 backoff_max_s=5.0, clock=time.monotonic):
        from pymodbus.client import ModbusTcpClient
        logging.getLogger('pymodbus').setLevel(logging.CRITICAL)   # causes are ours to report
        self.host, self.port, self.unit_id = host, int(port), int(unit_id)
        self.timeout_s = float(timeout_s)
        self.backoff_min_s, self.backoff_max_s = float(backoff_min_s), float(backoff_max_s)
        self.clock = clock
        self.client = ModbusTcpClient(host, port=self.port, timeout=self.timeout_s, retries=0,
                                      reconnect_delay=0, reconnect_delay_max=0)
        self.stats = LinkStats()
        self.up = False
        self._next_try = 0.0
        self._wait = self.backoff_min_s
        self._ever_up = False

    def _connect(self):
        if self.up:
            return True
        now = self.clock()
        if now < self._next_try:
            return False
        try:
            ok = bool(self.client.connect())
        except Exception as exc:  # noqa: BLE001 - whatever the socket says is a cause
            ok = False
            self.stats.last_error = f'connect: {exc}'
        if ok:
            self.up = True
            self.stats.connects += 1
            if self._ever_up:
                self.stats.reconnects += 1
            self._ever_up = True
            self._wait = self.backoff_min_s
            return True
        self.stats.last_error = self.stats.last_error or 'connect failed'
        self._next_try = now + self._wait
        self._wait = min(self.backoff_max_s, self._wait * 2.0)
        return False

    def drop(self, cause):
        """Close the connection (reconnect after the backoff)."""
        try:
            self.client.close()
        except Exception:  # noqa: BLE001 - closing a broken socket
            pass
        if self.up:
            self._next_try = self.clock() + self._wait
        self.up = False
        self.stats.last_error = cause

    def close(self):
        self.drop('closed')

    def _call(self, what, fn):
        if not self._connect():
            return None, f'link down ({self.stats.last_error or "not connected"})'
        self.stats.requests += 1
        t0 = time.monotonic()
        try:
            rr = fn()
        except Exception as exc:  # noqa: BLE001 - timeouts, resets, malformed answers
            self.stats.errors += 1
            text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            cause = f'{what}: no valid answer ({text[:120]})'
            self.drop(cause)
            return None, cause
        self.stats.round_trips_s.append(time.monotonic() - t0)
        if rr is None:
            self.stats.errors += 1
            return None, f'{what}: no answer'
        if rr.isError():
            self.stats.errors += 1
            code = getattr(rr, 'exception_code', None)
            cause = f'{what}: exception {code} ({EXCEPTION_TEXT.get(code, "unknown")})'
            self.stats.last_error = cause
            return None, cause
        return rr, ''

    def read(self, table, address, count):
        """``(words, '')`` or ``(None, cause)`` of a read of ``count`` registers."""
        fn = (self.client.read_holding_registers if table == 'holding'
              else self.client.read_input_registers)
        rr, cause = self._call(f'read {table} {address}+{count}',
                               lambda: fn(address, count=count, device_id=self.unit_id))
        if rr is None:
            return None, cause
        words = list(getattr(rr, 'registers', []) or [])
        if len(words) != count:
            self.stats.errors += 1
            return None, f'read {table} {address}+{count}: {len(words)} registers answered'
        return words, ''

    def write(self, address, words):
        """``''`` or the cause of a write of ``words`` from ``address`` (holding)."""
        rr, cause = self._call(f'write {address}+{len(words)}', lambda: self.client.write_registers(
            address, list(words), device_id=self.unit_id))
        return cause
