"""The limiter's field I/O (skintrace_protection.field_io) against the simulated field
device over Modbus TCP on loopback, with the drive under the limiter's lease: the
limiter's own connection beside the bridge's, its beats keep the drive running, its
silence or its trip coasts it (no ROS)."""

import time

from skintrace_bringup.field_device import DeviceThread, Fault, FieldDevice
from skintrace_field.codec import decode, encode
from skintrace_field.link import ModbusLink
from skintrace_field.profile import load_profile
from skintrace_infra.enable_lease import Beat
from skintrace_plant.simulator import PlantConfig
from skintrace_protection.field_io import FieldEnableOutput, FieldLimiterIO
from skintrace_protection.limiter import LimiterConfig, TemperatureLimiter

from rosgraph import wait_for

R = 200.0


def device(faults=()):
    return FieldDevice(load_profile('generic'), PlantConfig(preset='paper'), R,
                       sensor_noise_c=0.05, faults=faults, limiter_lease=True)


class Bridge:
    """The converter bridge's part: a start, the keep-alive, the drive's state."""

    def __init__(self, port, p):
        self.p, self.link = p, ModbusLink('127.0.0.1', port, timeout_s=1.0)
        self.n = 0

    def start(self, f_hz=150.0):
        ref = self.p.register('frequency_reference')
        self.link.write(ref.address, encode(ref, f_hz)[0])
        for w in self.p.sequences['start']:
            self.link.write(self.p.register('control_word').address, [w])

    def keep_alive(self):
        self.n += 1
        self.link.write(self.p.register('keep_alive').address, [self.n])

    def running(self):
        reg = self.p.register('status_word')
        words, _ = self.link.read(reg.table, reg.address, 1)
        return bool(words) and bool((words[0] >> self.p.status_bits['running']) & 1)

    def power_w(self):
        reg = self.p.register('output_power')
        words, _ = self.link.read(reg.table, reg.address, reg.words)
        return decode(reg, words).value


class Limiter:
    def __init__(self, port, p):
        self.link = ModbusLink('127.0.0.1', port, timeout_s=1.0)    # its own connection
        self.io = FieldLimiterIO(p, self.link, R)
        self.out = FieldEnableOutput(p, self.link)
        self.lim = TemperatureLimiter(LimiterConfig())

    def beat(self):
        a, cause = self.io.sample()
        if a is None:
            return None
        d = self.lim.step(a)
        self.out.write(Beat(a.stamp_ns, d.enable))
        return d


def test_beats_keep_the_drive_running_and_silence_coasts_it():
    p = load_profile('generic')
    with DeviceThread(device()) as t:
        br, lim = Bridge(t.port, p), Limiter(t.port, p)

        def tick():
            br.keep_alive()
            lim.beat()
            if not br.running():
                br.start()
            return br.running() and br.power_w() > 1000.0
        wait_for(tick, 20.0, what='the drive running under the limiter\'s beats')
        assert t.server.connections >= 2                      # the limiter's own link
        assert lim.lim.mode == 'armed' and lim.out.value > 0
        # the limiter falls silent (the bridge goes on, its keep-alive too): the lease
        # coasts the drive within limiter_lease_timeout_s of wall time
        t_silent = time.monotonic()

        def coasting():
            br.keep_alive()
            return not br.running()
        wait_for(coasting, 10.0, what='the lease to expire')
        waited = time.monotonic() - t_silent
        assert waited >= 0.9 * p.limiter_lease_timeout_s
        assert br.power_w() == 0.0
        assert t.device.drive.lease_drops == 1 and not t.device.drive.comm_loss


def test_limiter_open_trips_it_and_the_drive_coasts():
    p = load_profile('generic')
    with DeviceThread(device([Fault.parse('limiter_open@600')])) as t:
        br, lim = Bridge(t.port, p), Limiter(t.port, p)
        ran = []

        def tick():
            br.keep_alive()
            d = lim.beat()
            if br.running():
                ran.append(br.power_w())
            elif d is not None and d.enable:
                br.start()
            return lim.lim.mode == 'tripped'
        wait_for(tick, 30.0, what='the trip on the open circuit')
        assert lim.lim.trips[-1].cause == 'sensor_open'
        assert ran and max(ran) > 1000.0              # it heated before the trip
        assert lim.out.value == 0
        wait_for(lambda: br.keep_alive() or not br.running(), 5.0, what='the coast')
        assert br.power_w() == 0.0
        # the device's time of the trip: after the fault's start
        assert t.device.time_s >= 600.0


def test_an_earth_leakage_over_the_wire_trips_ground_fault():
    p = load_profile('generic')
    with DeviceThread(device([Fault.parse('leak@400:40')])) as t:
        lim = Limiter(t.port, p)

        def tick():
            lim.beat()
            return lim.lim.mode == 'tripped'
        wait_for(tick, 30.0, what='the ground-fault trip')
        ev = lim.lim.trips[-1]
        assert ev.cause == 'ground_fault' and ev.value == 40.0
        assert t.device.time_s >= 400.0 and lim.out.value == 0
