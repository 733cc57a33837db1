"""``skintrace bag``: rosbag2 MCAP bags without rosbag2.

  skintrace bag info DIR [--json]
      topics, types, counts, start/end, duration, storage, and whether the file
      was cut short (a recorder killed with SIGKILL): such a bag is read up to its
      last complete chunk, reported with ``truncated: yes`` and a warning (exit 0).
  skintrace bag export DIR --csv OUT [--topics T ...]
      numeric fields flattened (``header.stamp`` in s, bools 0/1, arrays as
      ``name[i]``; strings left out), time ``time_s`` = log time since the bag's
      first message. OUT ending in ``.csv``: one file, columns ``time_s, topic``
      then the union of all fields (empty where a topic has no such field).
      Otherwise OUT is a directory: one ``<topic>.csv`` per topic (``/pipe/state``
      -> ``pipe__state.csv``) with ``time_s`` and that topic's fields.
  skintrace bag plot DIR OUT.png
      temperature and setpoint, heating power, supply frequency against time.
  skintrace bag repair DIR OUT_DIR
      copy what is readable of a cut-short bag into a new complete bag (summary,
      footer, metadata.yaml), which rosbags and ros2 bag read.

A path that is not a bag (not MCAP, a foreign MCAP profile, sqlite3 storage,
corrupt before its first record) is a one-line error with exit code 2.
"""

import csv
import datetime
import math
import os
import sys

from .output import print_json, print_table

PLOT_SERIES = (
    # (axis, topic, field, label)
    ('temperature', '/pipe/temperature', 'temperature', 'measured temperature'),
    ('temperature', '/pipe/state', 'true_temperature_c', 'true temperature'),
    ('temperature', '/ladrc_controller/state', 'setpoint_c', 'setpoint'),
    ('power', '/heating/power', 'power_w', 'requested power'),
    ('power', '/pipe/state', 'applied_power_w', 'applied power'),
    ('frequency', '/heating/frequency', 'frequency_hz', 'commanded frequency'),
    ('frequency', '/pipe/state', 'frequency_hz', 'applied frequency'),
)
AXES = (('temperature', 'temperature [°C]'), ('power', 'heating power [W]'),
        ('frequency', 'supply frequency [Hz]'))


def add_arguments(parser):
    sub = parser.add_subparsers(dest='action', metavar='ACTION', required=True)
    p = sub.add_parser('info', help='topics, types, counts, duration, truncation')
    p.add_argument('bag', metavar='DIR', help='bag directory (or a .mcap file)')
    p.add_argument('--json', action='store_true', help='print one JSON object')
    p.add_argument('--stamp-lag', action='store_true',
                   help='also: per topic with a header, log time - header stamp [s] '
                        '(min, max): how far from its sample time each message was recorded')
    p = sub.add_parser('export', help='numeric fields to CSV')
    p.add_argument('bag', metavar='DIR', help='bag directory (or a .mcap file)')
    p.add_argument('--csv', required=True, metavar='OUT',
                   help='OUT.csv: one file for all topics; otherwise a directory, '
                        'one CSV per topic')
    p.add_argument('--topics', nargs='+', metavar='TOPIC', help='only these topics')
    p = sub.add_parser('plot', help='temperature/setpoint, power, frequency vs time (PNG)')
    p.add_argument('bag', metavar='DIR', help='bag directory (or a .mcap file)')
    p.add_argument('out', metavar='OUT.png', help='image file to write')
    p.add_argument('--circuit', metavar='NAME', default=None,
                   help="the circuit (namespace, e.g. circuit_2) of a multi-circuit run's bag "
                        "(default: the bag's only circuit)")
    p = sub.add_parser('repair', help='copy a cut-short bag into a complete one')
    p.add_argument('bag', metavar='DIR', help='bag directory (or a .mcap file)')
    p.add_argument('out', metavar='OUT_DIR', help='new bag directory (must not exist)')


def run(args):
    action = {'info': _info, 'export': _export, 'plot': _plot, 'repair': _repair}[args.action]
    try:
        return action(args)
    except OSError as exc:  # unreadable input, unwritable output: a one-line error
        where = f': {exc.filename}' if getattr(exc, 'filename', None) else ''
        raise ValueError(f'{exc.strerror or exc}{where}') from None


def _open(path):
    from ..bag.reader import open_bag
    reader = open_bag(path)
    if reader.info.truncated:
        print(f'skintrace bag: warning: {path} was cut short (recorder killed?); '
              'reading up to the last complete record', file=sys.stderr)
    return reader


def _stamp(ns):
    if ns is None:
        return '-'
    # Sim-time bags start near 0: show seconds; wall-clock bags: also the UTC date.
    secs = f'{ns // 10**9}.{ns % 10**9:09d} s'
    if ns > 10**17:
        when = datetime.datetime.fromtimestamp(ns // 10**9, tz=datetime.timezone.utc)
        return f'{when:%Y-%m-%d %H:%M:%S}.{ns % 10**9:09d} UTC ({secs})'
    return secs


def stamp_lag(reader):
    """Per topic whose type starts with a std_msgs/Header: min and max of log time -
    header stamp [s] and the message count. Types not installed are skipped."""
    from ..bag.decode import has_header, header_stamp_ns, message_class
    topics = [t.name for t in reader.info.topics.values()
              if (cls := message_class(t.type)) is not None and has_header(cls)]
    out = {}
    for m in reader.messages(topics):
        try:
            lag = (m.log_time_ns - header_stamp_ns(m.data)) * 1e-9
        except ValueError:
            continue
        d = out.setdefault(m.topic, {'min_s': lag, 'max_s': lag, 'messages': 0})
        d['min_s'], d['max_s'] = min(d['min_s'], lag), max(d['max_s'], lag)
        d['messages'] += 1
    return out


def _info(args):
    reader = _open(args.bag)
    info = reader.info
    lag = stamp_lag(reader) if getattr(args, 'stamp_lag', False) else None
    if args.json:
        out = info.as_dict()
        if lag is not None:
            out['stamp_lag_s'] = lag
        print_json(out)
        return 0
    rows = [
        ('path', info.path, ''),
        ('storage', f'{info.storage} (profile {info.profile}, {info.chunk_count} chunks)', ''),
        ('files', ', '.join(info.files), ''),
        ('library', info.library, ''),
        ('messages', info.message_count, ''),
        ('start', _stamp(info.start_ns if info.message_count else None), ''),
        ('end', _stamp(info.end_ns if info.message_count else None), ''),
        ('duration', info.duration_ns * 1e-9, 's'),
        ('truncated', 'yes' if info.truncated else 'no', ''),
    ]
    print_table(rows)
    for problem in info.problems:
        print(f'problem: {problem}')
    if info.topics:
        print('topics:')
        w0 = max(len(t.name) for t in info.topics.values())
        w1 = max(len(t.type) for t in info.topics.values())
        for t in info.topics.values():
            rel = ','.join(sorted({q['reliability'] for q in t.qos_profiles})) or '-'
            print(f'  {t.name:<{w0}}  {t.type:<{w1}}  {t.count:>8} msgs  {rel}')
    if lag:
        print('log time - header stamp:')
        for name, d in lag.items():
            print(f"  {name}  min {d['min_s']:.3f} s  max {d['max_s']:.3f} s  "
                  f"({d['messages']} msgs)")
    return 0


def _decoded_rows(reader, topics):
    """topic -> list of (time_s, {field: value}); and the number of undecodable messages."""
    from ..bag.decode import deserialize, flatten
    info = reader.info
    if topics:
        unknown = [t for t in topics if t not in info.topics]
        if unknown:
            raise ValueError(f'topic not in the bag: {unknown[0]} '
                             f'(has: {", ".join(info.topics) or "none"})')
    start = info.start_ns
    rows = {}
    bad = 0
    for m in reader.messages(topics):
        t = info.topics[m.topic]
        try:
            msg = deserialize(m.type, m.data, t.schema_text)
        except ValueError:
            bad += 1
            continue
        rows.setdefault(m.topic, []).append(((m.log_time_ns - start) * 1e-9, flatten(msg)))
    if bad:
        print(f'skintrace bag: warning: {bad} message(s) could not be decoded and were '
              'skipped', file=sys.stderr)
    return rows


def _columns(rows):
    cols = {}
    for _, values in rows:
        for k in values:
            cols.setdefault(k, None)
    return list(cols)


def _fmt(v):
    if v is None:
        return ''
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ('nan' if math.isnan(v) else str(v))
    return str(v)


def topic_file_name(topic):
    return topic.strip('/').replace('/', '__') + '.csv'


def _export(args):
    reader = _open(args.bag)
    rows = _decoded_rows(reader, args.topics)
    out = args.csv
    written = []
    if out.lower().endswith('.csv'):
        parent = os.path.dirname(os.path.abspath(out))
        if not os.path.isdir(parent):
            raise ValueError(f'directory does not exist: {parent}')
        cols = {}
        for topic_rows in rows.values():
            for c in _columns(topic_rows):
                cols.setdefault(c, None)
        cols = list(cols)
        merged = sorted(((ts, topic, vals) for topic, rs in rows.items() for ts, vals in rs),
                        key=lambda r: r[0])
        with open(out, 'w', newline='', encoding='utf-8') as f:
            w = csv.writer(f)
            w.writerow(['time_s', 'topic'] + cols)
            for ts, topic, vals in merged:
                w.writerow([repr(ts), topic] + [_fmt(vals.get(c)) for c in cols])
        written.append((out, len(merged)))
    else:
        if os.path.exists(out) and not os.path.isdir(out):
            raise ValueError(f'{out} exists and is not a directory (use a name ending in .csv '
                             'for one file)')
        os.makedirs(out, exist_ok=True)
        for topic, topic_rows in rows.items():
            cols = _columns(topic_rows)
            path = os.path.join(out, topic_file_name(topic))
            with open(path, 'w', newline='', encoding='utf-8') as f:
                w = csv.writer(f)
                w.writerow(['time_s'] + cols)
                for ts, vals in topic_rows:
                    w.writerow([repr(ts)] + [_fmt(vals.get(c)) for c in cols])
            written.append((path, len(topic_rows)))
    for path, n in written:
        print(f'{path}: {n} rows')
    return 0


def _plot(args):
    reader = _open(args.bag)
    if not args.out.lower().endswith('.png'):
        raise ValueError(f'output must be a .png file, got {args.out}')
    parent = os.path.dirname(os.path.abspath(args.out))
    if not os.path.isdir(parent):
        raise ValueError(f'directory does not exist: {parent}')
    from ..bag.samples import circuit_prefix
    prefix = circuit_prefix(list(reader.info.topics), getattr(args, 'circuit', None), args.bag)
    series = [(axis, prefix + topic, fld, label) for axis, topic, fld, label in PLOT_SERIES]
    topics = sorted({s[1] for s in series} & set(reader.info.topics))
    if not topics:
        raise ValueError('nothing to plot: the bag has none of '
                         + ', '.join(sorted({s[1] for s in PLOT_SERIES})))
    rows = _decoded_rows(reader, topics)
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(len(AXES), 1, sharex=True, figsize=(9, 8))
    plotted = 0
    for ax, (key, ylabel) in zip(axes, AXES):
        for axis, topic, fld, label in series:
            if axis != key or topic not in rows:
                continue
            # x = the sample time in the header (what the loop means by time); log
            # time only where a message has no header. Log times of a recorder that
            # received a transient-local history late are bunched, not the loop's.
            pts = sorted((vals.get('header.stamp', ts), vals[fld])
                         for ts, vals in rows[topic] if fld in vals)
            if not pts:
                continue
            ax.plot([p[0] for p in pts], [p[1] for p in pts], label=f'{label} ({topic})',
                    linewidth=1.0, drawstyle='steps-post' if key != 'temperature' else 'default')
            plotted += 1
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        if ax.lines:
            ax.legend(loc='best', fontsize='small')
    axes[-1].set_xlabel('sample time [s] (header stamp; log time where there is no header)')
    fig.suptitle(os.path.basename(reader.info.path.rstrip(os.sep)))
    fig.tight_layout()
    if not plotted:
        plt.close(fig)
        raise ValueError('nothing to plot: no decodable message with the plotted fields')
    fig.savefig(args.out, dpi=110)
    plt.close(fig)
    print(f'{args.out}: {plotted} series')
    return 0


def _repair(args):
    from ..bag.writer import rewrite_bag
    reader = _open(args.bag)
    meta = rewrite_bag(reader.path, args.out)
    print(f'{args.out}: {meta["message_count"]} messages on '
          f'{len(meta["topics_with_message_count"])} topics')
    return 0
