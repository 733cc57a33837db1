"""QoS profiles in the rosbag2 metadata version-9 form, and back.

rosbag2 (Jazzy, metadata version 9) stores the QoS profiles offered by the
publishers of a topic as a list of mappings::

    - history: keep_last          # string enums from version 9 on (ints before)
      depth: 10
      reliability: reliable
      durability: volatile
      deadline: {sec: 9223372036, nsec: 854775807}    # infinite
      lifespan: {sec: 9223372036, nsec: 854775807}
      liveliness: automatic
      liveliness_lease_duration: {sec: 9223372036, nsec: 854775807}
      avoid_ros_namespace_conventions: false

In metadata.yaml the list is a YAML sequence; in the MCAP channel metadata key
``offered_qos_profiles`` it is the same list dumped to a YAML string.

This module is pure Python: the dict form needs no rclpy. ``profile_to_dict``
accepts an ``rclpy.qos.QoSProfile`` (or anything with the same attributes);
``dict_to_profile`` imports rclpy lazily.
"""

import yaml

#: rmw enum values -> version-9 strings (rmw_qos_*_policy_to_str, plus 'unknown').
HISTORY = {0: 'system_default', 1: 'keep_last', 2: 'keep_all', 3: 'unknown'}
RELIABILITY = {0: 'system_default', 1: 'reliable', 2: 'best_effort', 3: 'unknown',
               4: 'best_available'}
DURABILITY = {0: 'system_default', 1: 'transient_local', 2: 'volatile', 3: 'unknown',
              4: 'best_available'}
LIVELINESS = {0: 'system_default', 1: 'automatic', 3: 'manual_by_topic', 4: 'unknown',
              5: 'best_available'}

_POLICIES = (('history', HISTORY), ('reliability', RELIABILITY),
             ('durability', DURABILITY), ('liveliness', LIVELINESS))
_DURATIONS = ('deadline', 'lifespan', 'liveliness_lease_duration')

#: RMW_DURATION_INFINITE (INT64_MAX nanoseconds) as rosbag2 writes it.
INFINITE_NS = 2**63 - 1
INFINITE = {'sec': INFINITE_NS // 10**9, 'nsec': INFINITE_NS % 10**9}

#: The key order of one profile, as rosbag2 writes it.
KEYS = ('history', 'depth', 'reliability', 'durability', 'deadline', 'lifespan',
        'liveliness', 'liveliness_lease_duration', 'avoid_ros_namespace_conventions')


def duration_to_dict(nanoseconds):
    """Nanoseconds (int) -> ``{'sec', 'nsec'}``; INT64_MAX and above is infinite."""
    ns = int(nanoseconds)
    if ns < 0:
        raise ValueError(f'negative QoS duration: {ns} ns')
    if ns >= INFINITE_NS:
        return dict(INFINITE)
    return {'sec': ns // 10**9, 'nsec': ns % 10**9}


def dict_to_duration_ns(value):
    """``{'sec', 'nsec'}`` -> nanoseconds, clamped to INT64_MAX (infinite)."""
    if not isinstance(value, dict):
        raise ValueError(f'QoS duration must be a mapping with sec and nsec, got {value!r}')
    try:
        ns = int(value.get('sec', 0)) * 10**9 + int(value.get('nsec', 0))
    except (TypeError, ValueError):
        raise ValueError(f'QoS duration must have integer sec and nsec, got {value!r}') from None
    return min(max(ns, 0), INFINITE_NS)


def _enum_value(value):
    """An rclpy policy enum, an int, or a string -> int (strings left as they are)."""
    if hasattr(value, 'value'):
        return int(value.value)
    return value


def _policy_str(value, table, name):
    value = _enum_value(value)
    if isinstance(value, str):
        low = value.lower()
        if low not in table.values():
            raise ValueError(f'unknown QoS {name} {value!r}')
        return low
    if value not in table:
        raise ValueError(f'unknown QoS {name} value {value!r}')
    return table[value]


def _duration_ns(value):
    if hasattr(value, 'nanoseconds'):
        return int(value.nanoseconds)
    if isinstance(value, dict):
        return dict_to_duration_ns(value)
    return int(value)


def profile_to_dict(profile):
    """A QoS profile (rclpy ``QoSProfile`` or a mapping) -> the version-9 mapping."""
    if isinstance(profile, dict):
        return normalize(profile)
    out = {
        'history': _policy_str(profile.history, HISTORY, 'history'),
        'depth': int(profile.depth),
        'reliability': _policy_str(profile.reliability, RELIABILITY, 'reliability'),
        'durability': _policy_str(profile.durability, DURABILITY, 'durability'),
        'deadline': duration_to_dict(_duration_ns(profile.deadline)),
        'lifespan': duration_to_dict(_duration_ns(profile.lifespan)),
        'liveliness': _policy_str(profile.liveliness, LIVELINESS, 'liveliness'),
        'liveliness_lease_duration': duration_to_dict(
            _duration_ns(profile.liveliness_lease_duration)),
        'avoid_ros_namespace_conventions': bool(profile.avoid_ros_namespace_conventions),
    }
    return out


def normalize(mapping, version=9):
    """A profile mapping of any metadata version (int enums before 9) -> version-9 form.

    Missing keys get rosbag2's defaults (keep_last 10 ... durations 0, i.e. unspecified).
    """
    if not isinstance(mapping, dict):
        raise ValueError(f'a QoS profile must be a mapping, got {type(mapping).__name__}')
    out = {}
    defaults = {'history': 'keep_last', 'reliability': 'reliable', 'durability': 'volatile',
                'liveliness': 'system_default'}
    for key, table in _POLICIES:
        out[key] = _policy_str(mapping.get(key, defaults[key]), table, key)
    try:
        out['depth'] = int(mapping.get('depth', 10))
    except (TypeError, ValueError):
        raise ValueError(f"QoS depth must be an integer, got {mapping.get('depth')!r}") from None
    for key in _DURATIONS:
        out[key] = duration_to_dict(_duration_ns(mapping.get(key, {'sec': 0, 'nsec': 0})))
    out['avoid_ros_namespace_conventions'] = bool(
        mapping.get('avoid_ros_namespace_conventions', False))
    return {k: out[k] for k in KEYS}


def dump_profiles(profiles):
    """A list of profiles -> the YAML string of the MCAP channel metadata."""
    items = [profile_to_dict(p) for p in profiles]
    if not items:
        return '[]'
    return yaml.safe_dump(items, sort_keys=False, default_flow_style=False).rstrip('\n')


#: libyaml's safe loader where PyYAML was built with it (the same safe schema, ~20x
#: faster than the pure-Python one: a bag's reader parses the QoS YAML of every channel)
_SAFE_LOADER = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)


def safe_load(stream):
    """``yaml.safe_load(stream)``, with libyaml when it is there."""
    return yaml.load(stream, Loader=_SAFE_LOADER)  # noqa: S506 - a safe loader


def load_profiles(value, version=9):
    """The channel-metadata YAML string or a metadata.yaml list -> list of version-9 dicts."""
    if value is None or value == '':
        return []
    if isinstance(value, (bytes, str)):
        try:
            value = safe_load(value)
        except yaml.YAMLError as exc:
            raise ValueError(f'offered_qos_profiles is not valid YAML: {exc}') from None
    if value is None:
        return []
    if not isinstance(value, list):
        raise ValueError('offered_qos_profiles must be a list of QoS profiles')
    return [normalize(item, version) for item in value]


def adapt_request(offered):
    """The subscription QoS (as a dict) that connects to every offered profile.

    Reliable only when every publisher offers reliable, transient_local only when
    every publisher offers it (the rule rosbag2 records by); history keep_last,
    depth left to the caller, deadline/lifespan/liveliness unspecified.
    """
    offered = [profile_to_dict(p) for p in offered]
    reliable = bool(offered) and all(p['reliability'] == 'reliable' for p in offered)
    latched = bool(offered) and all(p['durability'] == 'transient_local' for p in offered)
    return normalize({
        'history': 'keep_last', 'depth': 10,
        'reliability': 'reliable' if reliable else 'best_effort',
        'durability': 'transient_local' if latched else 'volatile',
    })


def adapt_offer(recorded):
    """The publisher QoS (dict) for replay: the recorded offer when all publishers agree
    on reliability and durability, else reliable/volatile; history keep_last."""
    recorded = [profile_to_dict(p) for p in recorded]
    if recorded and all(p['reliability'] == recorded[0]['reliability']
                        and p['durability'] == recorded[0]['durability'] for p in recorded):
        rel, dur = recorded[0]['reliability'], recorded[0]['durability']
    else:
        rel, dur = 'reliable', 'volatile'
    if rel not in ('reliable', 'best_effort'):
        rel = 'reliable'
    if dur not in ('volatile', 'transient_local'):
        dur = 'volatile'
    return normalize({'history': 'keep_last', 'depth': 10, 'reliability': rel,
                      'durability': dur})


def dict_to_profile(mapping, depth=None):
    """A version-9 mapping -> ``rclpy.qos.QoSProfile`` (rclpy imported here).

    ``depth`` overrides the recorded depth (publishers report depth 0 / history
    unknown through the graph). Durations that are 0 or infinite stay unspecified.
    """
    from rclpy.duration import Duration
    from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                           ReliabilityPolicy)
    m = normalize(mapping)

    def inv(table, text):
        return {v: k for k, v in table.items()}[text]

    history = inv(HISTORY, m['history'])
    if history == 3:
        history = 1
    kwargs = {
        'history': HistoryPolicy(history),
        'depth': int(depth if depth is not None else (m['depth'] or 10)),
        'reliability': ReliabilityPolicy(inv(RELIABILITY, m['reliability'])),
        'durability': DurabilityPolicy(inv(DURABILITY, m['durability'])),
        'avoid_ros_namespace_conventions': m['avoid_ros_namespace_conventions'],
    }
    liveliness = inv(LIVELINESS, m['liveliness'])
    if liveliness != 4:
        kwargs['liveliness'] = LivelinessPolicy(liveliness)
    for key in _DURATIONS:
        ns = dict_to_duration_ns(m[key])
        if 0 < ns < INFINITE_NS:
            kwargs[key] = Duration(nanoseconds=ns)
    return QoSProfile(**kwargs)
