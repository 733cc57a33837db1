"""The limiter's ``/diagnostics`` status, as plain data (pure)."""

import math

from skintrace_infra.diagnostics import ERROR, OK, STALE, WARN, Status, status_name


def _num(x):
    return 'nan' if x is None or not math.isfinite(x) else f'{x:.6g}'


def limiter_status(node_name, circuit, limiter, beats=0, wall_s=None, link=None):
    """Status of a :class:`~.limiter.TemperatureLimiter` (its newest decision);
    ``wall_s`` the wall time [s] the reset lockout is measured on (None: no lockout shown);
    ``link`` (io modbus): its own Modbus connection as ``(up, stats)``, ``stats`` a
    :class:`skintrace_field.link.LinkStats` (requests, errors, reconnects, round trips)."""
    d = limiter.last
    c = limiter.config
    g = limiter.guard
    locked_s = g.remaining_s(wall_s) if wall_s is not None else 0.0
    if limiter.mode == 'tripped':
        cause = d.cause if d is not None else (limiter.trips[-1].cause if limiter.trips else '')
        test = ' (ground-fault test)' if d is not None and d.test else ''
        level, message = ERROR, f'limiter TRIPPED: {cause}{test}; heating enable off until reset'
        if locked_s > 0.0:
            message += f'; reset locked out for {locked_s:.0f} s ({g.failures} wrong credentials)'
    elif d is None:
        level, message = STALE, 'no reading yet: heating enable off'
    elif d.alarms:
        level, message = WARN, 'limiter alarm: ' + ', '.join(d.alarms)
    else:
        level, message = OK, f'armed: {_num(d.temperature_c)} C below its limit {c.limit_c:g} C'
    values = (
        ('mode', limiter.mode),
        ('enable', str(bool(d.enable)).lower() if d is not None else 'false'),
        ('trip_cause', d.cause if d is not None and d.cause else 'none'),
        ('alarm', ','.join(d.alarms) if d is not None and d.alarms else 'none'),
        ('temperature_c', _num(d.temperature_c if d is not None else math.nan)),
        ('limit_c', _num(c.limit_c)),
        ('reset_below_c', _num(c.limit_c - c.hysteresis_k)),
        ('leakage_ma', _num(d.leakage_ma if d is not None else math.nan)),
        ('ground_fault_alarm_ma', _num(c.ground_fault_alarm_ma)),
        ('ground_fault_trip_ma', _num(c.ground_fault_trip_ma)),
        ('resistance_ohm', _num(d.resistance_ohm if d is not None else math.nan)),
        ('trips', str(len(limiter.trips))),
        ('beats', str(beats)),
        ('reset_failures', str(g.failures)),
        ('reset_wrong_total', str(g.wrong_total)),
        ('reset_locked_s', _num(locked_s)),
    )
    if link is not None:
        up, stats = link
        p99 = stats.percentile_ms(99)
        values += (('link', 'up' if up else 'down'), ('requests', str(stats.requests)),
                   ('errors', str(stats.errors)), ('reconnects', str(stats.reconnects)),
                   ('round_trip_p99_ms', _num(p99 if p99 is not None else math.nan)),
                   ('last_error', stats.last_error or 'none'))
        if not up and level == OK:
            level, message = WARN, f'{message}; its Modbus link is down ({stats.last_error})'
    return Status(level, status_name(node_name, circuit), message, circuit, values)


__all__ = ['limiter_status']
