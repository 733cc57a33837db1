"""Fuzz: random bytes, random register values and random profiles never crash the
device's request handling, the codec, the drive logic or the vote; whatever comes
from the wire ends as a value or a cause (hypothesis, hundreds of cases each)."""

import math

from hypothesis import given, settings, strategies as st

from skintrace_field.codec import decode
from skintrace_field.drive import DriveLogic, parse_status, read_plan
from skintrace_field.mbap import FramingError, split_frames, store_for_profile
from skintrace_field.profile import ProfileError, load_profile, profile_from_dict
from skintrace_field.voting import read_inputs, vote

PROFILES = {n: load_profile(n) for n in ('generic', 'abb_drives')}
words = st.lists(st.integers(-5, 70000), min_size=0, max_size=130)


@settings(max_examples=400, deadline=None)
@given(st.binary(max_size=300))
def test_random_streams_never_crash_the_server(data):
    store = store_for_profile(PROFILES['generic'])
    try:
        frames, rest = split_frames(data)
    except FramingError:
        return
    assert len(rest) <= len(data)
    for f in frames:
        out = store.handle(f.pdu)
        assert isinstance(out, bytes) and len(out) >= 2


@settings(max_examples=400, deadline=None)
@given(st.sampled_from(sorted(PROFILES)), st.lists(st.tuples(st.integers(0, 500), words),
                                                   min_size=0, max_size=4))
def test_random_register_blocks_give_values_or_causes(name, garbage):
    p = PROFILES[name]
    plan = read_plan(p)
    blocks = []
    for i, (table, first, count, regs) in enumerate(plan):
        if i < len(garbage):
            off, ws = garbage[i]
            blocks.append((first + (off % 3) - 1, ws, 'fuzz', regs))
        else:
            blocks.append((first, None, 'not read', regs))
    s = parse_status(p, blocks)
    for v in (s.frequency_hz, s.power_w, s.current_a):
        assert isinstance(v, float)
    d = DriveLogic(p, 300.0)
    d.on_status(s)
    for w in d.on_command(1, s.power_w, s):
        assert all(0 <= x <= 0xFFFF for x in w[1])


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(sorted(PROFILES)),
       st.dictionaries(st.sampled_from(['temperature', 'temperature_2', 'temperature_3',
                                        'temperature_status']),
                       st.one_of(st.none(), words), max_size=4),
       st.sampled_from(['median', '2oo3']), st.floats(0.0, 50.0))
def test_random_inputs_vote_without_crashing(name, blocks, mode, band):
    got = read_inputs(PROFILES[name], blocks)
    v = vote(got, mode, band)
    assert math.isnan(v.value_c) or all(g.ok for g in (got[i] for i in v.used))
    assert all(g.ok or g.cause for g in got)


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(['uint16', 'int16', 'uint32', 'int32', 'float32']),
       st.sampled_from(['big', 'little']), words)
def test_decode_never_raises(dtype, order, ws):
    from skintrace_field.profile import Register
    r = decode(Register('x', 0, 'input', dtype, order, 0.1, 3.0, min=-1e6, max=1e6), ws)
    assert math.isnan(r.value) == bool(r.error)


scalars = st.one_of(st.none(), st.booleans(), st.integers(-10, 70000), st.floats(),
                    st.text(max_size=4), st.lists(st.integers(-1, 5), max_size=3))


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(sorted(PROFILES)),
       st.sampled_from(['address', 'table', 'type', 'scale', 'offset', 'word_order', 'min']),
       st.sampled_from(['frequency_reference', 'temperature', 'status_word']), scalars)
def test_random_profile_values_are_refused_with_a_line_or_accepted(name, key, reg, value):
    import yaml
    with open(PROFILES[name].source, encoding='utf-8') as fh:
        data = yaml.safe_load(fh)
    data['registers'][reg][key] = value
    try:
        profile_from_dict(data, 'fuzz.yaml')
    except ProfileError as exc:
        assert str(exc).startswith('fuzz.yaml: ') and '\n' not in str(exc)
