"""The simulated field device's side of the independent limiter, driven without a
network (its model's methods, wall time given): the enable lease on the limiter's
heartbeat register, the limiter's own input with its own noise, and the faults on it
(an open circuit, an earth leakage)."""

import math

import numpy as np
import pytest

from skintrace_bringup.field_device import Fault, FieldDevice
from skintrace_field.codec import decode
from skintrace_field.profile import load_profile
from skintrace_plant.simulator import PlantConfig


def device(lease=True, faults=(), noise_c=0.0, profile='generic'):
    return FieldDevice(load_profile(profile), PlantConfig(preset='paper', disturbance='input'),
                       1.0, sensor_noise_c=noise_c, faults=faults, ramp_hz_per_s=1e9,
                       limiter_lease=lease)


def value(dev, name):
    reg = dev.profile.register(name)
    return decode(reg, dev.store.get(reg.table, reg.address, reg.words))


def start(dev, wall_s, f_hz=150.0):
    d = dev.drive
    d.on_write('frequency_reference', [int(f_hz * 10)], wall_s)
    for w in dev.profile.sequences['start']:
        d.on_write('control_word', [w], wall_s)


def beat(dev, n, wall_s):
    dev.drive.on_write('limiter_enable', [n], wall_s)


def test_without_a_heartbeat_the_drive_does_not_start():
    dev = device()
    start(dev, 0.0)
    dev.tick(0.01)
    assert not dev.drive.running and dev.drive.power_w() == 0.0
    assert value(dev, 'output_power').value == 0.0


def test_a_changing_heartbeat_lets_it_run_a_stale_one_coasts_it():
    dev = device()
    lease_s = dev.profile.limiter_lease_timeout_s
    beat(dev, 1, 0.0)
    start(dev, 0.0)
    dev.tick(0.05)
    assert dev.drive.running and dev.drive.power_w() > 0.0
    # the heartbeat keeps changing: still running after several lease timeouts; the
    # bridge keeps its comm-loss timer alive with its own writes
    t = 0.0
    for n in range(2, 40):
        t += 0.25 * lease_s
        beat(dev, n, t)
        dev.drive.on_write('keep_alive', [n], t)
        dev.tick(t)
        assert dev.drive.running, n
    # the same value written again is no beat: the lease runs out lease_s after the change
    for k in range(1, 8):
        beat(dev, 39, t + k * 0.2 * lease_s)
        dev.drive.on_write('keep_alive', [k], t + k * 0.2 * lease_s)
        dev.tick(t + k * 0.2 * lease_s)
        assert dev.drive.running == (k * 0.2 * lease_s <= lease_s), k
    assert dev.drive.actual_hz == 0.0 and dev.drive.power_w() == 0.0   # coast, not a ramp
    assert dev.drive.lease_drops == 1
    sw = int(value(dev, 'status_word').raw)
    assert not (sw >> dev.profile.status_bits['running']) & 1
    # heartbeat again: the drive needs a new start sequence (as after OFF2)
    t2 = t + 3.0 * lease_s
    beat(dev, 40, t2)
    dev.drive.on_write('keep_alive', [99], t2)
    dev.tick(t2)
    assert not dev.drive.running
    start(dev, t2)
    dev.tick(t2 + 0.01)
    assert dev.drive.running


def test_heartbeat_zero_is_off_at_once():
    dev = device()
    beat(dev, 7, 0.0)
    start(dev, 0.0)
    dev.tick(0.01)
    assert dev.drive.running
    beat(dev, 0, 0.02)
    assert not dev.drive.running and dev.drive.actual_hz == 0.0


def test_the_heartbeat_does_not_feed_the_bridges_comm_loss_timer():
    dev = device()
    beat(dev, 1, 0.0)
    start(dev, 0.0)
    timeout_s = dev.profile.comm_loss_timeout_s
    t = 0.0
    for n in range(2, 20):
        t += 0.2 * timeout_s
        beat(dev, n, t)
        dev.tick(t)
    assert dev.drive.comm_loss and not dev.drive.running


def test_without_the_lease_the_register_is_served_not_enforced():
    dev = device(lease=False)
    start(dev, 0.0)
    dev.tick(0.01)
    assert dev.drive.running
    # a profile without the register: the lease cannot be in force
    p = load_profile('generic')
    regs = {k: v for k, v in p.registers.items() if not k.startswith('limiter_')}
    from dataclasses import replace
    d2 = FieldDevice(replace(p, registers=regs), PlantConfig(preset='paper'), 1.0,
                     limiter_lease=True, ramp_hz_per_s=1e9)
    start(d2, 0.0)
    d2.tick(0.01)
    assert d2.drive.running


@pytest.mark.parametrize('profile', ['generic', 'abb_drives'])
def test_the_limiters_input_is_the_pipe_with_its_own_noise(profile):
    dev = device(noise_c=0.05, profile=profile)
    lim, first = [], []
    for k in range(200):
        dev.tick(0.001 * k)
        y = dev.sim.measurement()
        lim.append(value(dev, 'limiter_temperature').value - y)
        first.append(value(dev, 'temperature').value - y)
    lim, first = np.array(lim), np.array(first)
    res = 0.1 if profile == 'generic' else 1 / 80.0   # the register's resolution [K]
    assert 0.02 < lim.std() < 0.05 + res
    assert abs(lim.mean()) < 0.02 + res / 2
    # its own stream: not the controller's input's noise
    assert abs(np.corrcoef(lim, first)[0, 1]) < 0.3
    assert int(value(dev, 'limiter_temperature_status').raw) == 0


def test_the_controllers_inputs_do_not_change_with_the_limiters_input():
    """The limiter's noise is a stream of its own: the controller's inputs draw the same
    numbers whether the profile serves the limiter's input or not."""
    from dataclasses import replace
    p = load_profile('generic')
    bare = replace(p, registers={k: v for k, v in p.registers.items()
                                 if not k.startswith('limiter_')})
    a = FieldDevice(p, PlantConfig(preset='paper'), 1.0, sensor_noise_c=0.05)
    b = FieldDevice(bare, PlantConfig(preset='paper'), 1.0, sensor_noise_c=0.05)
    for k in range(30):
        a.tick(0.001 * k)
        b.tick(0.001 * k)
        assert value(a, 'temperature').raw == value(b, 'temperature').raw


def test_limiter_open_sets_its_status_bit_and_full_scale_until_it_ends():
    dev = device(faults=[Fault.parse('limiter_open@20:30')])
    p = dev.profile
    oc = 1 << p.input_status_bits['open_circuit']
    seen = []
    for k in range(120):        # 1 s of device time per tick at R = 1
        dev.tick(float(k))
        st = int(value(dev, 'limiter_temperature_status').raw)
        seen.append(st)
        if 20 <= k < 50:
            assert st == oc, k
            assert value(dev, 'limiter_temperature').value == pytest.approx(3276.7)
            assert int(value(dev, 'temperature_status').raw) == 0   # not the controller's
        else:
            assert st == 0, k
    assert Fault.parse('limiter_open@5') == Fault('limiter_open', 5.0, math.inf)


def test_leak_fault_raises_the_earth_leakage():
    dev = device(faults=[Fault.parse('leak@3:40')])
    dev.tick(0.0)
    assert value(dev, 'earth_leakage').value == pytest.approx(0.5)
    dev.tick(4.0)
    assert value(dev, 'earth_leakage').value == pytest.approx(40.0)
    assert Fault.parse('leak@3:40:10') == Fault('leak', 3.0, 10.0, 40.0)
    for bad in ('leak@3', 'limiter_open@x'):
        with pytest.raises(ValueError):
            Fault.parse(bad)


def test_the_cli_refuses_a_lease_without_the_register(tmp_path):
    import argparse

    from skintrace_bringup.cli import field_sim
    prof = tmp_path / 'bare.yaml'
    import yaml
    from skintrace_field.profile import resolve_profile
    with open(resolve_profile('generic'), encoding='utf-8') as fh:
        d = yaml.safe_load(fh)
    for k in ('limiter_enable', 'limiter_temperature', 'limiter_temperature_status'):
        d['registers'].pop(k)
    prof.write_text(yaml.safe_dump(d))
    parser = argparse.ArgumentParser()
    field_sim.add_arguments(parser)
    args = parser.parse_args(['--port', '0', '--profile', str(prof), '--limiter-lease', 'on'])
    with pytest.raises(ValueError, match='has no registers.limiter_enable'):
        field_sim.build_device(args)
    args = parser.parse_args(['--port', '0', '--limiter-lease', 'on'])
    assert field_sim.build_device(args).drive.lease_s == 2.0
