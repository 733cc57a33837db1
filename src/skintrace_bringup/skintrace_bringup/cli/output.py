"""Shared output helpers of the CLI verbs: JSON lines and readable tables."""

import json
import math
import sys


def _clean(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if hasattr(value, 'item'):  # numpy scalars
        return _clean(value.item())
    return value


def print_json(data, stream=None):
    """One JSON object on one line (NaN/inf become null)."""
    print(json.dumps(_clean(data), sort_keys=False), file=stream or sys.stdout, flush=True)


def print_table(rows, stream=None, width=None):
    """``rows``: iterable of (label, value, unit); prints aligned columns.

    ``width`` [characters]: no line longer than that (the labels and units are kept
    whole; a longer value is wrapped onto lines of its own column, at spaces where it
    has them); None: one line a row, however long.
    """
    # an absent value (None, NaN) is a dash without a unit: "None s" reads as a number
    rows = [(str(a), '-', '') if _absent(b) else (str(a), _fmt(b), str(c)) for a, b, c in rows]
    if not rows:
        return
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    wu = max(len(r[2]) for r in rows)
    out = stream or sys.stdout
    if width is not None and w0 + w1 + wu + 4 > width:
        import textwrap
        w1 = max(8, int(width) - w0 - wu - 4)
        for a, b, c in rows:
            parts = textwrap.wrap(b, w1, break_long_words=True, break_on_hyphens=False) or ['']
            for i, part in enumerate(parts):
                last = i == len(parts) - 1
                print(f'{a if i == 0 else "":<{w0}}  {part:>{w1}}  {c if last else ""}'.rstrip(),
                      file=out)
        return
    for a, b, c in rows:
        print(f'{a:<{w0}}  {b:>{w1}}  {c}', file=out)


def _absent(v):
    return v is None or (isinstance(v, float) and math.isnan(v))


def _fmt(v):
    if isinstance(v, float):
        if v == 0 or 1e-3 <= abs(v) < 1e6:
            return f'{v:.6g}'
        return f'{v:.4e}'
    return str(v)
