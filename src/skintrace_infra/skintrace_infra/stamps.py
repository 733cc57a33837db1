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
