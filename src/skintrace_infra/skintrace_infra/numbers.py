"""One number check for every input that must be a finite number (pure).

A measurement, a reported power, a parameter or a setting can arrive as anything: a
float, an int too large for a float, NaN, an infinity, a bool, a string, None or an
object whose ``__float__`` raises. :func:`finite_float` is the one place that decides
what counts as a finite number; :func:`require_finite` turns its None into the
ValueError a setter raises.
"""

import math


def finite_float(value):
    """``value`` as a finite float, or None when it is not one (a bool, str, bytes or
    None; an object that is not a real number or whose ``__float__`` raises; NaN; an
    infinity; an int too large for a float)."""
    if isinstance(value, (bool, str, bytes)) or value is None:
        return None
    try:
        x = float(value)
    except Exception:               # noqa: BLE001 - any object's __float__ may raise anything
        return None
    return x if math.isfinite(x) else None


def require_finite(name, value, minimum=None):
    """``value`` as a finite float (>= ``minimum`` when given), else ValueError naming
    ``name`` and the value."""
    x = finite_float(value)
    if x is None:
        raise ValueError(f'{name} must be a finite number, got {value!r}')
    if minimum is not None and x < minimum:
        raise ValueError(f'{name} must be >= {minimum:g}, got {value!r}')
    return x


__all__ = ['finite_float', 'require_finite']
