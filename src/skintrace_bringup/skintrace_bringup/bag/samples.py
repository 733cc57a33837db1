"""A recorded rosbag2 (MCAP) bag -> the aligned arrays identification works on.

The only place that turns a bag into identification data: ``skintrace identify``
reads with :func:`read_bag` and hands the arrays of :class:`BagData` to
:func:`skintrace_control.identification.identify` (which knows nothing of bags).

Topics (the project's graph, docs/architecture.md):

- ``/pipe/temperature`` (sensor_msgs/msg/Temperature): the sample stamped t_k
  is y(k);
- ``/heating/frequency`` (skintrace_msgs/msg/FrequencyCommand): the command
  stamped t_k answers that sample and is applied over ``[t_k, t_k + h)``, so
  it is f(k);
- optional ``/pipe/state`` (skintrace_msgs/msg/PlantState): ``applied_power_w``
  stamped t_k is the power over sample k (the measured-power scale), and
  ``ambient_c`` gives the ambient the rise is measured from; its
  ``true_temperature_c`` and ``flow_velocity_m_s`` (the simulated pipe's
  ground truth, for verification: NaN where a sample has no state) are
  aligned too;
- optional ``/pipe/flow`` (skintrace_msgs/msg/FlowMeasurement): the flow
  meter's ``velocity_m_s`` stamped t_k, the flow over sample k (the flow an
  operating scenario announces; NaN where a sample has none). (HeatingPower on
  /heating/power is the controller's *request*, not a measurement, and is
  not used.)
- optional ``/heating/applied`` (skintrace_msgs/msg/AppliedHeating): what the
  converter reported it applied over [t_k, t_k + h), stamped t_k: its
  ``power_w`` and ``frequency_hz`` (``applied_power_w``,
  ``applied_frequency_hz``; NaN where a sample has no report). In the field
  (``converter_bridge``) it is the drive's measured output power and actual
  frequency, the only record of the delivered power there is (no PlantState:
  no ground truth). Idle reports (``sample_period_s`` 0) are left out.

Alignment is by header stamps, never by receive time: h is the median
spacing of the temperature stamps, every stamp is put on the grid
``k = round((t - t_0) / h)`` (a stamp more than h/4 off the grid is an
error), duplicates keep the last message recorded. The longest run of
consecutive temperature samples is used. A sample without a command holds
the previous command (as the lockstep plant does on a timeout) and is
counted; samples before the first command are dropped.

Reading uses the project's MCAP reader (:mod:`.reader`) and the one rosbags
typestore (:func:`.typestore.typestore_for`, no rclpy): the ROS 2 Jazzy store
for sensor_msgs/std_msgs, skintrace_msgs from the definitions embedded in the
bag, else from the .msg files. :func:`write_bag` writes small bags in the same
layout with rosbags (tests and examples).
"""

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from skintrace_infra.stamps import ns_to_sec_nanosec, seconds_to_ns, time_to_ns

from .reader import BagError, open_bag
from .typestore import typestore_for

TEMPERATURE_TOPIC = '/pipe/temperature'
FREQUENCY_TOPIC = '/heating/frequency'
STATE_TOPIC = '/pipe/state'
FLOW_TOPIC = '/pipe/flow'
APPLIED_TOPIC = '/heating/applied'


def circuits_in(topic_names):
    """The circuits a bag holds: the namespaces of its temperature topics, sorted
    (``''`` for ``/pipe/temperature``, ``'circuit_1'`` for
    ``/circuit_1/pipe/temperature``)."""
    tail = TEMPERATURE_TOPIC
    out = set()
    for name in topic_names:
        if name == tail:
            out.add('')
        elif name.endswith(tail) and name.startswith('/'):
            out.add(name[1:-len(tail)])
    return sorted(out)


def circuit_prefix(topic_names, circuit=None, path=''):
    """The topic prefix of one circuit of a bag (``''`` or ``'/circuit_1'``).

    ``circuit``: the circuit's namespace (``circuit_1`` or ``/circuit_1``); None: the
    bag's only circuit (the root one when it has one). A bag of several circuits
    without ``circuit``, or a circuit the bag does not hold, is a ValueError (one
    line naming the circuits it holds).
    """
    found = circuits_in(topic_names)
    named = ', '.join(c or '/' for c in found) or 'none'
    where = f'bag {str(path)!r}' if path else 'the bag'
    if circuit is not None:
        want = str(circuit).strip('/')
        if want not in found:
            raise ValueError(f'{where} has no circuit {want or "/"!r} (circuits: {named})')
        return '/' + want if want else ''
    if len(found) > 1:
        raise ValueError(f'{where} holds several circuits ({named}): give --circuit NAME')
    return ('/' + found[0]) if found and found[0] else ''


def circuit_topics(wanted, bag_topics, circuit='', path=''):
    """The recorded names of ``wanted`` topics of one circuit of a bag (the player).

    ``circuit`` (a namespace, ``''``: none) prefixes every wanted name that is not
    already under it. A name the bag does not hold is a ValueError (one line); when
    the bag holds the name under several circuits, the line names them and asks for
    the circuit.
    """
    pre = '/' + circuit.strip('/') if circuit and circuit.strip('/') else ''
    out = [pre + t if pre and not t.startswith(pre + '/') else t for t in wanted if t]
    have = set(bag_topics)
    for t in out:
        if t in have:
            continue
        found = sorted(n[1:-len(t)] for n in have
                       if t.startswith('/') and n.endswith(t) and n.startswith('/')
                       and len(n) > len(t))
        if found and not pre:
            raise ValueError(f'topic not in the bag: {t}; the bag holds it under the circuits '
                             f'{", ".join(found)}: give the circuit (circuit:=NAME)')
        raise ValueError(f'topic not in the bag: {t} (has: {", ".join(sorted(have)) or "none"})')
    return out


@dataclass
class BagData:
    """Aligned samples of one bag (index k = sample)."""

    time_s: np.ndarray            # t_k - t_0 [s]
    temperature_c: np.ndarray     # y(k) [degC]
    frequency_hz: np.ndarray      # f(k), held over [t_k, t_k + h) [Hz]
    power_w: np.ndarray = None    # measured power over sample k [W], if the bag has it
    sample_period_s: float = 10.0
    start_stamp_ns: int = 0
    ambient_c: float = None       # from /pipe/state, if present
    true_temperature_c: np.ndarray = None   # /pipe/state ground truth at t_k [degC] (NaN: none)
    flow_velocity_m_s: np.ndarray = None    # /pipe/state oil velocity at t_k [m/s] (NaN: none)
    flow_measured_m_s: np.ndarray = None    # /pipe/flow meter reading at t_k [m/s] (NaN: none)
    applied_power_w: np.ndarray = None      # /heating/applied power over sample k [W] (NaN: none)
    applied_frequency_hz: np.ndarray = None  # /heating/applied frequency over sample k [Hz] (NaN: none)
    held_commands: int = 0        # samples without their own command (previous held)
    commanded: np.ndarray = None  # True where sample k has its own command (bool)
    dropped_samples: int = 0      # temperature samples outside the longest run / before 1st command
    topics: dict = field(default_factory=dict)   # topic -> message count
    path: str = ''

    @property
    def n_samples(self):
        return int(self.temperature_c.size)


def read_bag(path, temperature_topic=TEMPERATURE_TOPIC, frequency_topic=FREQUENCY_TOPIC,
             state_topic=STATE_TOPIC, circuit=None, flow_topic=FLOW_TOPIC,
             applied_topic=None):
    """Read a rosbag2 bag directory into :class:`BagData`.

    Parameters
    ----------
    path : str
        Bag directory (with metadata.yaml), or its .mcap file.
    temperature_topic, frequency_topic : str
        Topics of y and f (both required).
    state_topic : str or None
        Topic of PlantState for the measured power and the ambient (optional).
    circuit : str, optional
        The circuit (namespace) of a multi-circuit bag: the three topics are read
        under it (:func:`circuit_prefix`; None: the bag's only circuit).
    flow_topic : str or None
        Topic of FlowMeasurement for ``flow_measured_m_s`` (optional).
    applied_topic : str or None
        Topic of AppliedHeating for ``applied_power_w`` and ``applied_frequency_hz``
        (optional; None: not read. Commissioning reads :data:`APPLIED_TOPIC`).

    Raises
    ------
    ValueError
        Not a bag, a required topic missing or of the wrong type, too few
        samples, irregular stamps, NaN values.
    """
    p = Path(path)
    if p.is_file() and p.suffix == '.mcap':
        p = p.parent
    if not p.exists():
        raise ValueError(f'bag {str(path)!r} does not exist')
    if not (p / 'metadata.yaml').is_file():
        raise ValueError(f'{str(path)!r} is not a rosbag2 bag directory (no metadata.yaml)')
    try:
        reader = open_bag(p)
    except BagError as exc:
        raise ValueError(f'cannot read bag {str(path)!r}: {exc}') from None
    topics = reader.info.topics
    present = sorted(topics)
    try:
        prefix = circuit_prefix(present, circuit, path)
    except ValueError:
        reader.close()
        raise
    temperature_topic, frequency_topic = prefix + temperature_topic, prefix + frequency_topic
    state_topic = prefix + state_topic if state_topic else state_topic
    flow_topic = prefix + flow_topic if flow_topic else flow_topic
    applied_topic = prefix + applied_topic if applied_topic else applied_topic
    expect = {temperature_topic: 'sensor_msgs/msg/Temperature',
              frequency_topic: 'skintrace_msgs/msg/FrequencyCommand'}
    _check_topics(path, topics, present, expect)

    def has(topic, typ):
        return bool(topic) and topic in topics and topics[topic].type == typ
    use_state = has(state_topic, 'skintrace_msgs/msg/PlantState')
    use_flow = has(flow_topic, 'skintrace_msgs/msg/FlowMeasurement')
    use_applied = has(applied_topic, 'skintrace_msgs/msg/AppliedHeating')
    wanted = ([temperature_topic, frequency_topic] + ([state_topic] if use_state else [])
              + ([flow_topic] if use_flow else []) + ([applied_topic] if use_applied else []))
    ts = typestore_for((topics[t].type, topics[t].schema_text) for t in wanted
                       if topics[t].schema_encoding in ('', 'ros2msg'))
    temps, freqs, powers, ambients = {}, {}, {}, []
    truths, flows, metered = {}, {}, {}
    applied_p, applied_f = {}, {}
    counts = {t: topics[t].count for t in present}
    try:
        for rec in reader.messages(wanted):
            msg = ts.deserialize_cdr(bytes(rec.data), rec.type)
            stamp = time_to_ns(msg.header.stamp)
            if rec.topic == temperature_topic:
                temps[stamp] = float(msg.temperature)
            elif rec.topic == frequency_topic:
                freqs[stamp] = float(msg.frequency_hz)
            elif rec.topic == flow_topic:
                metered[stamp] = float(msg.velocity_m_s)
            elif rec.topic == applied_topic:
                if msg.sample_period_s > 0:     # not the idle report
                    applied_p[stamp] = float(msg.power_w)
                    applied_f[stamp] = float(msg.frequency_hz)
            else:
                powers[stamp] = float(msg.applied_power_w)
                ambients.append(float(msg.ambient_c))
                truths[stamp] = float(msg.true_temperature_c)
                flows[stamp] = float(msg.flow_velocity_m_s)
    except (ValueError, KeyError, IndexError, AssertionError) as exc:
        raise ValueError(f'cannot read bag {str(path)!r}: {exc}') from None
    finally:
        reader.close()
    truth = {'true_temperature_c': truths, 'flow_velocity_m_s': flows} if use_state else {}
    if use_flow:
        truth['flow_measured_m_s'] = metered
    if use_applied and applied_p:
        truth['applied_power_w'] = applied_p
        truth['applied_frequency_hz'] = applied_f
    return _align(temps, freqs, powers if use_state else None, ambients, str(path), counts,
                  truth)


def _check_topics(path, topics, present, expect):
    """ValueError (one line) when a required topic is missing or of the wrong type."""
    for topic, typ in expect.items():
        if topic not in topics:
            raise ValueError(f'bag {str(path)!r} has no topic {topic!r} ({typ}); topics: '
                             f'{", ".join(present) or "none"}')
        if topics[topic].type != typ:
            raise ValueError(f'topic {topic!r} in bag {str(path)!r} has type '
                             f'{topics[topic].type}, expected {typ}')


def _align(temps, freqs, powers, ambients, path, counts, truth=None):
    if len(temps) < 3:
        raise ValueError(f'too few temperature samples in bag {path!r}: {len(temps)}')
    if not freqs:
        raise ValueError(f'bag {path!r} has no frequency commands')
    ts = np.array(sorted(temps), dtype=np.int64)
    h_ns = float(np.median(np.diff(ts)))
    if h_ns <= 0:
        raise ValueError(f'temperature stamps in bag {path!r} do not advance')
    t0 = int(ts[0])

    def grid(stamps, what):
        rel = (np.asarray(stamps, dtype=np.int64) - t0).astype(float) / h_ns
        k = np.round(rel).astype(np.int64)
        off = np.abs(rel - k)
        if np.any(off > 0.25):
            i = int(np.argmax(off))
            raise ValueError(f'{what} stamp {int(stamps[i])} ns is {off[i]:.2f} sample periods off '
                             f'the {h_ns / 1e9:g} s grid of the temperature samples')
        return k

    kt = grid(ts, 'temperature')
    yt = np.array([temps[int(s)] for s in ts])
    # longest run of consecutive grid indices
    breaks = np.flatnonzero(np.diff(kt) != 1) + 1
    runs = np.split(np.arange(kt.size), breaks)
    run = max(runs, key=len)
    fs = np.array(sorted(freqs), dtype=np.int64)
    kf = dict(zip(grid(fs, 'frequency command').tolist(), (freqs[int(s)] for s in fs)))
    kp = None
    if powers:
        ps = np.array(sorted(powers), dtype=np.int64)
        kp = dict(zip(grid(ps, 'plant state').tolist(), (powers[int(s)] for s in ps)))
    first_cmd = min(kf)
    run = [i for i in run if kt[i] >= first_cmd]
    if len(run) < 3:
        raise ValueError(f'too few aligned samples in bag {path!r} (temperature samples with a '
                         f'frequency command at or before them): {len(run)}')
    f_out, p_out, held, own = [], [], 0, []
    last_f = last_p = None
    for i in run:
        k = int(kt[i])
        own.append(k in kf)
        if k in kf:
            last_f = kf[k]
        else:
            held += i != run[-1]     # the last sample's command is never used
            if last_f is None:
                last_f = kf[max(j for j in kf if j <= k)]
        f_out.append(last_f)
        if kp is not None:
            if k in kp:
                last_p = kp[k]
            p_out.append(np.nan if last_p is None else last_p)
    y = yt[run]
    f = np.array(f_out)
    p = np.array(p_out) if kp is not None else None
    for name, arr in (('temperature', y), ('frequency', f)):
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise ValueError(f'bag {path!r}: {name} contains NaN or inf at aligned sample '
                             f'{int(bad[0])}')
    if p is not None and not np.all(np.isfinite(p)):
        p = None   # incomplete power record: treat as absent
    extra = {}
    for name, values in (truth or {}).items():
        st = np.array(sorted(values), dtype=np.int64)
        what = 'converter report' if name.startswith('applied_') else 'plant state'
        kv = dict(zip(grid(st, what).tolist(), (values[int(s)] for s in st)))
        extra[name] = np.array([kv.get(int(kt[i]), np.nan) for i in run])
    k0 = int(kt[run[0]])
    return BagData(**extra,time_s=(kt[run] - k0) * h_ns / 1e9, temperature_c=y, frequency_hz=f,
                   power_w=p, sample_period_s=h_ns / 1e9, start_stamp_ns=t0 + int(k0 * h_ns),
                   ambient_c=float(np.median(ambients)) if ambients else None,
                   held_commands=held, commanded=np.array(own, dtype=bool),
                   dropped_samples=int(kt.size - len(run)),
                   topics=counts, path=path)


def make_message(ts, typename, **values):
    """Message of ``typename`` with ``values``; other numeric/bool/string fields zero."""
    import dataclasses

    cls = ts.types[typename]
    defaults = {'float': 0.0, 'int': 0, 'bool': False, 'str': ''}
    kw = {}
    for f in dataclasses.fields(cls):
        if f.name.startswith('__'):
            continue
        if f.name in values:
            kw[f.name] = values[f.name]
        elif str(f.type) in defaults:
            kw[f.name] = defaults[str(f.type)]
        else:
            raise ValueError(f'{typename}: no value for field {f.name!r} ({f.type})')
    return cls(**kw)


def write_bag(path, time_s, temperature_c, frequency_hz, power_w=None, ambient_c=0.0,
              skip_commands=(), namespaces=('',), flow_m_s=None, applied=None):
    """Write a small rosbag2 MCAP bag in the project's layout (tests and examples).

    Stamps are ``time_s`` [s]; the temperature stamped t_k, the command
    stamped t_k (logged just after) and, with ``power_w``, a PlantState.
    ``skip_commands``: sample indices whose command is left out. ``namespaces``: the
    circuits written, each with the same data (``('circuit_1', 'circuit_2')``: a
    multi-circuit run's topics under ``/circuit_N``). ``flow_m_s``: the flow meter's
    readings [m/s], one per sample, on /pipe/flow (FlowMeasurement). ``applied``:
    ``(frequency_hz, power_w)`` sequences, the converter's report of each interval on
    /heating/applied (AppliedHeating, stamped t_k; a NaN power: no report), as the field
    bridge publishes it.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer

    ts = typestore_for()
    skip = set(int(i) for i in skip_commands)
    with Writer(Path(path), version=9, storage_plugin=StoragePlugin.MCAP) as w:
        for ns in namespaces:
            pre = '/' + ns.strip('/') if ns.strip('/') else ''
            ct = w.add_connection(pre + TEMPERATURE_TOPIC, 'sensor_msgs/msg/Temperature',
                                  typestore=ts)
            cf = w.add_connection(pre + FREQUENCY_TOPIC, 'skintrace_msgs/msg/FrequencyCommand',
                                  typestore=ts)
            cs = (w.add_connection(pre + STATE_TOPIC, 'skintrace_msgs/msg/PlantState',
                                   typestore=ts) if power_w is not None else None)
            _write_circuit(w, ts, ct, cf, cs, time_s, temperature_c, frequency_hz, power_w,
                           ambient_c, skip)
            if applied is not None:
                _write_applied(w, ts, w.add_connection(pre + APPLIED_TOPIC,
                                                       'skintrace_msgs/msg/AppliedHeating',
                                                       typestore=ts), time_s, *applied)
            if flow_m_s is not None:
                _write_flow(w, ts, w.add_connection(pre + FLOW_TOPIC,
                                                    'skintrace_msgs/msg/FlowMeasurement',
                                                    typestore=ts), time_s, flow_m_s)
    return str(path)


def _write_circuit(w, ts, ct, cf, cs, time_s, temperature_c, frequency_hz, power_w, ambient_c,
                   skip):
    T = ts.types
    Header = T['std_msgs/msg/Header']
    Time = T['builtin_interfaces/msg/Time']
    for k, t in enumerate(time_s):
        ns = seconds_to_ns(t)
        sec, nanosec = ns_to_sec_nanosec(ns)
        hdr = Header(stamp=Time(sec=sec, nanosec=nanosec),
                     frame_id='circuit')
        if k < len(temperature_c):
            msg = make_message(ts, 'sensor_msgs/msg/Temperature', header=hdr,
                               temperature=float(temperature_c[k]))
            w.write(ct, ns, ts.serialize_cdr(msg, 'sensor_msgs/msg/Temperature'))
        if k < len(frequency_hz) and k not in skip:
            msg = make_message(ts, 'skintrace_msgs/msg/FrequencyCommand', header=hdr,
                               frequency_hz=float(frequency_hz[k]))
            w.write(cf, ns + 1000, ts.serialize_cdr(msg, 'skintrace_msgs/msg/FrequencyCommand'))
        if cs is not None and k < len(power_w):
            f_k = float(frequency_hz[k]) if k < len(frequency_hz) else 0.0
            msg = make_message(ts, 'skintrace_msgs/msg/PlantState', header=hdr, step=k,
                               true_temperature_c=float(temperature_c[k]),
                               measured_temperature_c=float(temperature_c[k]), frequency_hz=f_k,
                               applied_power_w=float(power_w[k]),
                               effective_power_w=float(power_w[k]), flow_velocity_m_s=0.5,
                               ambient_c=float(ambient_c))
            w.write(cs, ns + 2000, ts.serialize_cdr(msg, 'skintrace_msgs/msg/PlantState'))


def _write_applied(w, ts, conn, time_s, frequency_hz, power_w):
    T = ts.types
    h = float(time_s[1] - time_s[0]) if len(time_s) > 1 else 10.0
    for k, t in enumerate(time_s[:len(power_w)]):
        if not np.isfinite(power_w[k]):
            continue
        ns = seconds_to_ns(t)
        sec, nanosec = ns_to_sec_nanosec(ns)
        hdr = T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](
            sec=sec, nanosec=nanosec), frame_id='circuit')
        msg = make_message(ts, 'skintrace_msgs/msg/AppliedHeating', header=hdr, step=k,
                           sample_period_s=h, frequency_hz=float(frequency_hz[k]),
                           power_w=float(power_w[k]), commanded_frequency_hz=float(
                               frequency_hz[k]), command_stamp_ns=ns, command_received=True,
                           current_a=float('nan'), voltage_v=float('nan'),
                           leakage_ma=float('nan'), output_on=True, enable_reason='enabled')
        # the report of interval k comes with sample k + 1
        w.write(conn, ns + seconds_to_ns(h) + 4000,
                ts.serialize_cdr(msg, 'skintrace_msgs/msg/AppliedHeating'))


def _write_flow(w, ts, conn, time_s, flow_m_s):
    T = ts.types
    for k, t in enumerate(time_s[:len(flow_m_s)]):
        ns = seconds_to_ns(t)
        sec, nanosec = ns_to_sec_nanosec(ns)
        hdr = T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](
            sec=sec, nanosec=nanosec), frame_id='line')
        msg = make_message(ts, 'skintrace_msgs/msg/FlowMeasurement', header=hdr,
                           velocity_m_s=float(flow_m_s[k]), mass_flow_kg_per_s=float('nan'))
        w.write(conn, ns + 3000, ts.serialize_cdr(msg, 'skintrace_msgs/msg/FlowMeasurement'))


__all__ = ['BagData', 'read_bag', 'write_bag', 'circuits_in', 'circuit_prefix', 'make_message',
           'typestore_for', 'TEMPERATURE_TOPIC', 'FREQUENCY_TOPIC', 'STATE_TOPIC',
           'FLOW_TOPIC', 'APPLIED_TOPIC']
