"""Stamp conversion between integer nanoseconds and ROS time, in one place.

Pure: imports nothing of ROS at module level. ``builtin_interfaces/Time`` is
built only by :func:`ns_to_time`; :func:`time_to_ns` reads any object with
``sec`` and ``nanosec`` (a rclpy message, a rosbags or mcap-decoded message).
"""


def sec_nanosec_to_ns(sec: int, nanosec: int) -> int:
    """Integer nanoseconds from the two fields of builtin_interfaces/Time."""
    return int(sec) * 1_000_000_000 + int(nanosec)


def time_to_ns(stamp) -> int:
    """Integer nanoseconds from anything with ``sec`` and ``nanosec`` (builtin_interfaces/Time)."""
    return sec_nanosec_to_ns(stamp.sec, stamp.nanosec)


def ns_to_sec_nanosec(t_ns: int):
    """``(sec, nanosec)`` of integer nanoseconds (floor division for negative times).

    For message classes other than rclpy's (rosbags, mcap) that take the two fields.
    """
    return divmod(int(t_ns), 1_000_000_000)


def ns_to_time(t_ns: int):
    """builtin_interfaces/Time from integer nanoseconds (floor division for negative times)."""
    from builtin_interfaces.msg import Time
    sec, nanosec = ns_to_sec_nanosec(t_ns)
    return Time(sec=sec, nanosec=nanosec)


def seconds_to_ns(t_s: float) -> int:
    """Integer nanoseconds from seconds, rounded to the nearest ns."""
    return int(round(float(t_s) * 1e9))


def ns_to_seconds(t_ns: int) -> float:
    """Seconds (float) from integer nanoseconds."""
    return int(t_ns) * 1e-9


#: Consecutive stamps before the newest one seen after which a sender's time is
#: taken to have started over (the sender restarted behind its receiver: a
#: simulated plant resumed or respawned, a bag replayed from its start). One or
#: two are late duplicates, ignored.
TIME_BACK_STAMPS = 3


class StampOrder:
    """The order of one stream's stamps, for a receiver that ignores old ones.

    :meth:`classify` says what a stamp is against the newest accepted one: 'new'
    (later), 'same', 'old' (earlier: ignore it), or 'back' (the
    ``back_after``-th earlier stamp in a row: the sender's time started over).
    :meth:`accept` makes a stamp the newest (a 'back' stamp included).

    Parameters
    ----------
    back_after : int >= 1
        Earlier stamps in a row that mean 'back' (default :data:`TIME_BACK_STAMPS`).
    """

    def __init__(self, back_after: int = TIME_BACK_STAMPS):
        self.back_after = int(back_after)
        self.newest = None
        self._old = 0

    def classify(self, stamp_ns: int) -> str:
        if self.newest is None or stamp_ns > self.newest:
            self._old = 0
            return 'new'
        if stamp_ns == self.newest:
            self._old = 0
            return 'same'
        self._old += 1
        if self._old >= self.back_after:
            self._old = 0
            return 'back'
        return 'old'

    def accept(self, stamp_ns: int) -> None:
        self.newest = int(stamp_ns)
