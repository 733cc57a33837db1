"""How long each node took to stop after SIGINT, written down where asked.

The safety target: every node stops within 2 s of SIGINT, without the
runner's escalation (SIGTERM, SIGKILL). The process supervisors (the runner's
:class:`~skintrace_bringup.runner.ProcessGroup`, the test harness's node
processes) call :func:`record` for every stop; with ``SKINTRACE_STOP_LEDGER``
set to a file path each stop is one JSON line appended to it (``make test``
sets it and prints :func:`summarise` of the whole run at the end). Unset:
nothing is written. No rclpy here.
"""

import json
import os

#: The target [s]: every node stops within this long of SIGINT.
STOP_TARGET_S = 2.0

ENV = 'SKINTRACE_STOP_LEDGER'


def record(label, seconds, code, escalated, signal_name='SIGINT'):
    """Append one stop (``label``: the node; ``seconds`` from the signal to the exit
    [s]; ``code``: exit code; ``escalated``: SIGTERM/SIGKILL were needed)."""
    path = os.environ.get(ENV)
    if not path:
        return
    line = json.dumps({'label': str(label), 'signal': signal_name,
                       'seconds': None if seconds is None else round(float(seconds), 4),
                       'code': code, 'escalated': bool(escalated), 'pid': os.getpid()})
    try:
        # one write of one line per stop: O_APPEND keeps lines of parallel writers whole
        fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(fd, (line + '\n').encode())
        finally:
            os.close(fd)
    except OSError:
        pass   # a ledger that cannot be written never stops a node from stopping


def read(path):
    """The stops recorded in ``path`` (list of dicts; unreadable lines skipped)."""
    out = []
    try:
        with open(path, encoding='utf-8') as fh:
            for line in fh:
                try:
                    out.append(json.loads(line))
                except ValueError:
                    pass
    except OSError:
        pass
    return out


def summarise(stops, target_s=STOP_TARGET_S):
    """(summary dict, lines) of a list of stops: count, slowest, the stops over
    ``target_s`` and the escalated ones."""
    times = [s['seconds'] for s in stops if s.get('seconds') is not None]
    slow = [s for s in stops if s.get('seconds') is None or s['seconds'] > target_s]
    esc = [s for s in stops if s.get('escalated')]
    summary = {'stops': len(stops), 'slowest_s': max(times) if times else None,
               'over_target': len(slow), 'escalated': len(esc), 'target_s': target_s}
    lines = [f'node stops after SIGINT: {len(stops)}, slowest '
             f'{summary["slowest_s"] if times else float("nan"):.2f} s, over {target_s:g} s: '
             f'{len(slow)}, escalated (SIGTERM/SIGKILL needed): {len(esc)}']
    for s in sorted(slow, key=lambda s: -(s.get('seconds') or 1e9))[:10]:
        lines.append(f'  {s["label"]}: {s.get("seconds")} s, exit {s.get("code")}'
                     f'{", escalated" if s.get("escalated") else ""}')
    return summary, lines
