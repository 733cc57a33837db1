"""Register profiles: the shipped ones load and keep the contract; every kind of bad
file is refused with one line naming the key."""

import copy

import pytest
import yaml

from skintrace_field.profile import (ProfileError, load_profile, profile_from_dict,
                                     profile_names, resolve_profile)


def shipped(name):
    with open(resolve_profile(name), encoding='utf-8') as fh:
        return yaml.safe_load(fh)


def test_shipped_profiles_load_and_keep_the_contract():
    names = profile_names()
    assert {'generic', 'abb_drives'} <= set(names)
    for name in names:
        p = load_profile(name)
        for reg in ('frequency_reference', 'temperature'):
            r = p.register(reg)
            assert r is not None and r.table in ('holding', 'input') and r.scale > 0
        assert p.register('frequency_reference').table == 'holding'
        p.check_f_max(300.0)


def test_abb_profile_conventions():
    p = load_profile('abb_drives')
    assert p.sequences['start'] == (0x0476, 0x0477, 0x047F)
    assert p.reference_full_scale == 20000 and p.reference_scaling_hz == 300.0
    # 20000 register units are 100 % of the scaling parameter
    assert p.register('frequency_reference').scale * 300.0 == pytest.approx(20000, rel=1e-6)
    assert p.control_bits['fault_reset'] == 7 and p.control_bits['off2'] == 1
    assert p.register('earth_leakage') is not None
    t = p.register('temperature')
    assert t.offset == 8000.0 and t.scale == 80.0   # 4 mA = -50 degC, 20 mA = 150 degC
    assert (4000 - t.offset) / t.scale == -50.0 and (20000 - t.offset) / t.scale == 150.0


def test_scaling_parameter_below_f_max_is_refused():
    p = load_profile('abb_drives')
    with pytest.raises(ProfileError, match='scaling_hz 300 Hz is below f_max_hz 400'):
        p.check_f_max(400.0)


def bad(mutate, match):
    data = copy.deepcopy(shipped('generic'))
    mutate(data)
    with pytest.raises(ProfileError, match=match):
        profile_from_dict(data, 'x.yaml')


def test_missing_contract_register():
    bad(lambda d: d['registers'].pop('temperature'), r'registers.temperature is required')


def test_bad_table_type_scale_address():
    bad(lambda d: d['registers']['temperature'].update(table='coil'),
        r'registers.temperature.table must be one of holding, input')
    bad(lambda d: d['registers']['temperature'].update(type='int8'),
        r'registers.temperature.type must be one of')
    bad(lambda d: d['registers']['temperature'].update(scale=0),
        r'registers.temperature.scale must lie in')
    bad(lambda d: d['registers']['temperature'].update(address=70000),
        r'registers.temperature.address must lie in')
    bad(lambda d: d['registers']['temperature'].update(address='ten'),
        r'registers.temperature.address must be a number')


def test_unknown_keys_and_registers():
    bad(lambda d: d['registers']['temperature'].update(adress=3), r"unknown key 'adress'")
    bad(lambda d: d['registers'].update(tempreature={'address': 3, 'table': 'input'}),
        r"unknown register 'tempreature'")
    bad(lambda d: d.update(unit=1), r"profile: unknown key 'unit'")


def test_overlap_and_reference_table():
    bad(lambda d: d['registers']['temperature_2'].update(address=10),
        r'overlaps registers.temperature at input address 10')
    bad(lambda d: d['registers']['frequency_reference'].update(table='input', address=50),
        r'frequency_reference must be a holding register')


def test_sequences_and_bits():
    bad(lambda d: d['control_word']['sequences'].pop('start'), r'sequences.start is required')
    bad(lambda d: d['control_word']['sequences'].update(fault_reset=[6, 2]),
        r'must start with the fault_reset bit clear')
    bad(lambda d: d['control_word']['sequences'].update(start=[70000]), r'\[0, 65535\]')
    bad(lambda d: d['status_word']['bits'].pop('fault'), r'status_word.bits.fault is required')
    bad(lambda d: d['status_word']['bits'].update(ready=16), r'bit number in \[0, 15\]')


def test_yaml_boolean_key_is_explained():
    bad(lambda d: d['control_word']['bits'].update({True: 5}), r'YAML takes on/off')


def test_reference_scale_must_match_the_scaling_parameter():
    data = shipped('abb_drives')
    data['registers']['frequency_reference']['scale'] = 10.0
    with pytest.raises(ProfileError, match=r'disagrees with reference.full_scale'):
        profile_from_dict(data, 'x.yaml')


def test_bad_files(tmp_path):
    f = tmp_path / 'p.yaml'
    f.write_text('registers: [1, 2\n')
    with pytest.raises(ProfileError, match='not valid YAML'):
        load_profile(str(f))
    f.write_text('- 1\n')
    with pytest.raises(ProfileError, match='a profile is a mapping'):
        load_profile(str(f))
    with pytest.raises(ProfileError, match='no such profile file'):
        load_profile(str(tmp_path / 'none.yaml'))
    with pytest.raises(ProfileError, match="unknown profile 'nope'.*generic"):
        load_profile('nope')


@pytest.mark.parametrize('name', ['generic', 'abb_drives'])
def test_the_limiters_registers_and_lease(name):
    """The limiter's own input, its status and its enable lease: a 16-bit holding register
    the bridges do not write; the lease timeout a drive setting of the profile."""
    p = load_profile(name)
    en, t = p.register('limiter_enable'), p.register('limiter_temperature')
    assert en.table == 'holding' and en.words == 1
    assert t is not None and p.register('limiter_temperature_status') is not None
    assert t not in p.temperature_inputs()            # not one of the controller's inputs
    assert 0.05 <= p.limiter_lease_timeout_s <= 10.0
    from skintrace_field.mbap import store_for_profile
    assert en.address in store_for_profile(p).writable


def test_limiter_registers_are_checked():
    bad(lambda d: d['registers'].update(limiter_enable={'address': 30, 'table': 'input'}),
        'limiter_enable must be a 16-bit holding')
    bad(lambda d: d['registers'].update(limiter_enable={'address': 30, 'table': 'holding',
                                                        'type': 'uint32'}),
        'limiter_enable must be a 16-bit holding')
    bad(lambda d: d['registers'].pop('limiter_temperature'), 'needs registers.limiter_temper')
    bad(lambda d: d.update(limiter_lease_timeout_s=0.0), 'limiter_lease_timeout_s')
    d = shipped('generic')
    for n in ('limiter_enable', 'limiter_temperature', 'limiter_temperature_status'):
        d['registers'].pop(n)
    assert profile_from_dict(d).register('limiter_enable') is None   # optional
