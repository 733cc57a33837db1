"""The simulated field device over real Modbus TCP on loopback, read by pymodbus
(the bridges' link) and by an independent master (mbpoll): start sequences,
measured power against the model's curve, comm-loss stop, injected faults."""

import os
import shutil
import subprocess
import time

import pytest

from skintrace_bringup.field_device import DeviceThread, Fault, FieldDevice
from skintrace_field.codec import decode
from skintrace_field.link import ModbusLink
from skintrace_field.profile import load_profile
from skintrace_plant.simulator import PlantConfig, PlantSimulator

from rosgraph import wait_for  # the tests' one helper module

R = 200.0   # device seconds per wall second: a 10 s sample every 50 ms


def device(profile='generic', faults=(), r=R):
    config = PlantConfig(preset='paper', disturbance='input')
    return FieldDevice(load_profile(profile), config, r, sensor_noise_c=0.0, faults=faults)


def read(link, profile, name):
    reg = profile.register(name)
    words, cause = link.read(reg.table, reg.address, reg.words)
    assert not cause, cause
    return decode(reg, words)


def start(link, profile, f_hz):
    ref = profile.register('frequency_reference')
    from skintrace_field.codec import encode
    assert link.write(ref.address, encode(ref, f_hz)[0]) == ''
    cw = profile.register('control_word')
    for w in profile.sequences['start']:
        assert link.write(cw.address, [w]) == ''


@pytest.mark.parametrize('name', ['generic', 'abb_drives'])
def test_start_sequence_runs_the_drive_and_power_follows_the_curve(name):
    p = load_profile(name)
    with DeviceThread(device(name)) as t:
        link = ModbusLink('127.0.0.1', t.port, p.unit_id, timeout_s=1.0)
        start(link, p, 150.0)
        bits = p.status_bits
        wait_for(lambda: (int(read(link, p, 'status_word').raw) >> bits['running']) & 1,
                 what='running bit')
        wait_for(lambda: abs(read(link, p, 'actual_frequency').value - 150.0) < 0.1,
                 what='ramp to 150 Hz')
        power = read(link, p, 'output_power').value
        # the paper's curve P = 0.67 f^2 (Eq. 28), meter noise 0.2 %
        assert power == pytest.approx(0.67 * 150.0 ** 2, rel=0.01)
        t0 = read(link, p, 'temperature').value
        wait_for(lambda: read(link, p, 'temperature').value > t0 + 1.0, what='the pipe heats')
        link.close()


def test_a_run_word_without_the_sequence_does_not_start():
    p = load_profile('abb_drives')
    with DeviceThread(device('abb_drives')) as t:
        link = ModbusLink('127.0.0.1', t.port)
        assert link.write(p.register('control_word').address, [0x047F]) == ''
        time.sleep(0.2)   # a negative check: nothing must happen within a few samples
        sw = int(read(link, p, 'status_word').raw)
        assert not (sw >> p.status_bits['running']) & 1
        assert (sw >> p.status_bits['switch_on_inhibited']) & 1


def test_comm_loss_stops_the_drive_and_a_new_start_recovers():
    p = load_profile('generic')
    with DeviceThread(device()) as t:
        link = ModbusLink('127.0.0.1', t.port)
        start(link, p, 100.0)
        wait_for(lambda: read(link, p, 'actual_frequency').value > 99.0, what='running')
        # no writes for longer than the profile's timeout (reads do not reset it)
        wait_for(lambda: (int(read(link, p, 'status_word').raw) >> p.status_bits['comm_loss'])
                 & 1, timeout_s=p.comm_loss_timeout_s + 5.0, what='comm-loss bit')
        wait_for(lambda: read(link, p, 'actual_frequency').value == 0.0, what='stop to 0 Hz')
        start(link, p, 100.0)
        wait_for(lambda: read(link, p, 'actual_frequency').value > 99.0, what='restart')


def test_injected_exception_drop_and_late_answers():
    p = load_profile('generic')
    faults = [Fault.parse('exception@0:40:6')]
    with DeviceThread(device(faults=faults)) as t:
        link = ModbusLink('127.0.0.1', t.port, timeout_s=0.2)
        words, cause = link.read('input', 0, 1)
        assert words is None and cause.endswith('exception 6 (server device busy)')
        assert link.up   # an exception answer keeps the connection
        wait_for(lambda: link.read('input', 0, 1)[0] is not None, what='exceptions to end')
        # a drop of 20 device seconds (0.1 s wall) from now
        now_s = t.call(lambda: t.device.device_time_s(time.monotonic()))
        t.call(lambda: t.device.faults.append(Fault('drop', now_s, 20.0)))
        wait_for(lambda: link.read('input', 0, 1)[0] is None, what='the drop')
        assert not link.up
        wait_for(lambda: link.read('input', 0, 1)[0] is not None, what='reconnect')
        assert link.stats.reconnects >= 1
        # answers 0.4 s late against a 0.2 s timeout: a cause, the connection renewed
        now_s = t.call(lambda: t.device.device_time_s(time.monotonic()))
        t.call(lambda: t.device.faults.append(Fault('late', now_s, 400.0, 400.0)))
        words, cause = link.read('input', 0, 1)
        assert words is None and 'no valid answer' in cause
        wait_for(lambda: link.read('input', 0, 1)[0] is not None, timeout_s=15.0,
                 what='answers in time again')


def test_open_circuit_and_latched_fault():
    p = load_profile('generic')
    faults = [Fault.parse('open@0:2'), Fault.parse('fault@0:77')]
    with DeviceThread(device(faults=faults)) as t:
        link = ModbusLink('127.0.0.1', t.port)
        wait_for(lambda: read(link, p, 'fault_code').raw == 77, what='fault latched')
        st = int(read(link, p, 'temperature_status').raw)
        assert st == 1 << (1 * p.input_status_stride + p.input_status_bits['open_circuit'])
        start(link, p, 100.0)           # a start does not clear a fault
        time.sleep(0.1)                 # a negative check over a few samples
        assert (int(read(link, p, 'status_word').raw) >> p.status_bits['fault']) & 1
        # and a faulted drive does not run on that start
        assert read(link, p, 'actual_frequency').value == 0.0
        assert not (int(read(link, p, 'status_word').raw) >> p.status_bits['running']) & 1
        cw = p.register('control_word').address
        for w in p.sequences['fault_reset']:
            link.write(cw, [w])
        wait_for(lambda: read(link, p, 'fault_code').raw == 0, what='fault reset')
        start(link, p, 100.0)
        wait_for(lambda: read(link, p, 'actual_frequency').value > 99.0, what='running again')


def test_fault_arguments_are_checked():
    assert Fault.parse('drop@30:30') == Fault('drop', 30.0, 30.0)
    for bad in ('drop@x', 'boom@1', 'open@1:4', 'late@1:2'):
        with pytest.raises(ValueError):
            Fault.parse(bad)


def test_mbpoll_reads_the_reference_and_the_running_bit():
    """mbpoll (Debian package mbpoll), an independent Modbus master."""
    exe = shutil.which('mbpoll')
    if exe is None:
        msg = 'mbpoll not installed (Debian package mbpoll: apt-get install -y mbpoll)'
        if os.environ.get('SKINTRACE_REQUIRE_ROS') == '1':
            pytest.fail(msg)
        pytest.skip(msg)
    p = load_profile('generic')
    with DeviceThread(device()) as t:
        link = ModbusLink('127.0.0.1', t.port)
        start(link, p, 123.4)
        wait_for(lambda: read(link, p, 'actual_frequency').value > 123.0, what='running')
        ref = p.register('frequency_reference')
        out = subprocess.run([exe, '-m', 'tcp', '-p', str(t.port), '-a', str(p.unit_id), '-0',
                              '-r', str(ref.address), '-c', '1', '-t', '4', '-1', '127.0.0.1'],
                             capture_output=True, text=True, timeout=20)
        assert f'[{ref.address}]: \t1234' in out.stdout, out.stdout + out.stderr
        sw = p.register('status_word')
        out = subprocess.run([exe, '-m', 'tcp', '-p', str(t.port), '-0', '-r', str(sw.address),
                              '-c', '1', '-t', '3:hex', '-1', '127.0.0.1'],
                             capture_output=True, text=True, timeout=20)
        line = [ln for ln in out.stdout.splitlines() if ln.startswith(f'[{sw.address}]')]
        assert line, out.stdout + out.stderr
        word = int(line[0].split(':')[1].strip(), 16)
        assert (word >> p.status_bits['running']) & 1


def test_the_devices_pipe_is_the_model_on_the_sample_grid():
    """Held inputs: the device's finer pipe equals the plant model sample by sample
    (paper preset, D(z) at the input), so the device adds no dynamics of its own."""
    config = PlantConfig(preset='paper', disturbance='input')
    dev = FieldDevice(load_profile('generic'), config, 1.0, sensor_noise_c=0.0,
                      ramp_hz_per_s=1e9)
    ref = PlantSimulator(config)
    for w in (2, 3):
        dev.drive.on_write('control_word', [w], 0.0)
    f_of = [150.0] * 8 + [200.0] * 8 + [0.0] * 6
    for k, f in enumerate(f_of):
        dev.drive.on_write('frequency_reference', [int(f * 10)], 0.1 * k)
        for i in range(dev.substeps):
            dev.tick(0.1 * (k + i / dev.substeps))   # wall: a write every 0.1 s, no comm loss
        ref.step(f)
        assert dev.sim.measurement() == pytest.approx(ref.measurement(), abs=1e-6), k


def test_device_args_text_is_split_into_the_devices_arguments(monkeypatch, capsys):
    # field.launch.yaml passes device_args as one --device-args=TEXT (ros2 launch keeps a
    # substitution as one argument); empty adds nothing, bad quoting is a clear error
    from skintrace_bringup.cli import field_sim
    seen = []
    monkeypatch.setattr(field_sim, 'run', lambda args: seen.append(args) or 0)
    assert field_sim.process_main(['--port', '1', '--device-args=--inputs 2 --fault drop@5:1',
                                   '--ros-args', '-r', '__node:=field_device']) == 0
    assert (seen[0].inputs, seen[0].fault) == (2, ['drop@5:1'])
    assert field_sim.process_main(['--port', '1', '--device-args=']) == 0
    assert (seen[1].inputs, seen[1].fault) == (3, [])
    assert field_sim.process_main(['--port', '1', '--device-args=--fault "x']) == 2
    assert 'field_device: error: --device-args: ' in capsys.readouterr().err
