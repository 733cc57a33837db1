"""Input checks shared by the model modules: errors name the offending input."""

import math

import numpy as np


def require_finite(name, value):
    """Return ``float(value)``; raise ValueError naming ``name`` if not finite."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a number, got {value!r}') from None
    if not math.isfinite(x):
        raise ValueError(f'{name} must be finite, got {x!r}')
    return x


def require_positive(name, value):
    """Return ``float(value)``; raise ValueError naming ``name`` unless finite and > 0."""
    x = require_finite(name, value)
    if x <= 0.0:
        raise ValueError(f'{name} must be > 0, got {x!r}')
    return x


def require_nonnegative(name, value):
    """Return ``float(value)``; raise ValueError naming ``name`` unless finite and >= 0."""
    x = require_finite(name, value)
    if x < 0.0:
        raise ValueError(f'{name} must be >= 0, got {x!r}')
    return x


def as_float_array(name, value, minimum=None, strict=False):
    """Float ndarray of ``value``; ValueError naming ``name`` if not finite or below ``minimum``.

    ``strict`` makes the bound exclusive (``> minimum`` instead of ``>= minimum``).
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a number or an array of numbers, got {value!r}') from None
    if not np.all(np.isfinite(arr)):
        raise ValueError(f'{name} must be finite, got {value!r}')
    if minimum is not None:
        bad = arr <= minimum if strict else arr < minimum
        if np.any(bad):
            op = '>' if strict else '>='
            raise ValueError(f'{name} must be {op} {minimum:g}, got {value!r}')
    return arr


def scalar_or_array(arr):
    """A 0-d result as a Python float, anything else unchanged."""
    return float(arr) if np.ndim(arr) == 0 else arr
