"""The simulated field device: a frequency converter and a temperature input module
behind one Modbus TCP server, driven by the plant model (no rclpy).

What a bridge sees over the wire is what a real installation shows: registers laid
out by a register profile (:mod:`skintrace_field.profile`), a drive that starts only
through its control-word sequence, ramps its frequency, measures its output power
(the model's power curve with meter noise), stops on its own comm-loss timeout and
latches faults until a rising edge of the reset bit; and an input module reporting
the pipe model's temperature with sensor noise, and status bits per input.

Time: the pipe is the plant model discretised at h / substeps (the preset's
continuous model sampled finer; its samples on the h grid are the model's own for an
input held over each sample), stepped every h / (R substeps) wall seconds with the
power the drive applies then (``R``: the real-time factor); the paper's input
disturbance D(z) = 1 + 0.5 z^-1 acts on the h grid. A bridge that samples at another
phase than the device's therefore sees the pipe as it is at that instant, as on a
real pipe, where no phase is special. The
communication supervision (comm-loss timeout) and the fault injections that are
about the link (dropped connections, late answers) run on wall time, as a real
link does; their schedule is given in device (sim) seconds.

Faults (:class:`Fault`, ``--fault KIND@T[:A[:B]]`` on the CLI; ``T`` in device
seconds since start):

- ``drop@T:D``: every connection is closed and new ones are refused for ``D`` s;
- ``late@T:D:MS``: answers are delayed by ``MS`` wall ms for ``D`` s;
- ``exception@T:D[:CODE]``: every request is answered with exception ``CODE``
  (default 6, server device busy) for ``D`` s;
- ``open@T:I``: input ``I`` (1..3) goes open circuit (status bit, and the value
  register at the type's maximum), until the end;
- ``fault@T[:CODE]``: the drive trips and latches fault ``CODE`` (default 1);
- ``limiter_open@T[:D]``: the limiter's own input goes open circuit (its status bit,
  and the value register at the type's maximum) for ``D`` s (default: until the end);
- ``leak@T:MA[:D]``: the earth leakage reads ``MA`` mA for ``D`` s (default: until the
  end), a ground fault on the circuit.

The limiter's enable lease (``limiter_lease=True``, ``--limiter-lease on``, with a
profile that has ``registers.limiter_enable``): the drive's run enable is the
limiter's heartbeat. The drive runs only while the heartbeat is non-zero and has
changed within the profile's ``limiter_lease_timeout_s`` (wall time, as a drive's own
supervision of a fieldbus word); otherwise it coasts (output off at once, as OFF2) and
needs a new start sequence once the heartbeat moves again. A write of the heartbeat is
the limiter's, not the bridge's: it does not reset the comm-loss timer. The limiter's
own input is the pipe model's temperature with its own noise (its own random stream),
independent of the controller's inputs.
"""

import asyncio
from dataclasses import dataclass
import math
import time

import numpy as np

from skintrace_field.codec import bit, decode, encode, type_range
from skintrace_field.mbap import (FramingError, build_frame, exception_pdu, split_frames,
                                  store_for_profile)

FAULT_KINDS = ('drop', 'late', 'exception', 'open', 'fault', 'limiter_open', 'leak')


@dataclass(frozen=True)
class Fault:
    """One scheduled fault (see the module doc)."""

    kind: str
    at_s: float
    duration_s: float = 0.0
    value: float = 0.0

    @classmethod
    def parse(cls, text):
        """``KIND@T[:A[:B]]`` -> Fault (ValueError with the reason)."""
        try:
            kind, rest = text.split('@', 1)
            parts = [float(x) for x in rest.split(':')]
        except ValueError:
            raise ValueError(f'--fault takes KIND@T[:A[:B]] (kinds {", ".join(FAULT_KINDS)}), '
                             f'got {text!r}') from None
        if kind not in FAULT_KINDS:
            raise ValueError(f'--fault kind must be one of {", ".join(FAULT_KINDS)}, got {kind!r}')
        if any(not math.isfinite(p) or p < 0 for p in parts):
            raise ValueError(f'--fault {text!r}: times and values must be >= 0')
        need = {'drop': 2, 'late': 3, 'exception': 2, 'open': 2, 'fault': 1,
                'limiter_open': 1, 'leak': 2}[kind]
        if len(parts) < need or len(parts) > 3:
            raise ValueError(f'--fault {text!r}: {kind} takes {need - 1}..2 values after @T')
        at = parts[0]
        if kind == 'drop':
            return cls(kind, at, parts[1])
        if kind == 'late':
            return cls(kind, at, parts[1], parts[2])
        if kind == 'exception':
            return cls(kind, at, parts[1], parts[2] if len(parts) > 2 else 6)
        if kind == 'open':
            if parts[1] not in (1, 2, 3):
                raise ValueError(f'--fault {text!r}: open takes an input 1..3')
            return cls(kind, at, math.inf, parts[1])
        if kind == 'limiter_open':
            return cls(kind, at, parts[1] if len(parts) > 1 else math.inf)
        if kind == 'leak':
            return cls(kind, at, parts[2] if len(parts) > 2 else math.inf, parts[1])
        return cls(kind, at, 0.0, parts[1] if len(parts) > 1 else 1)


class DriveModel:
    """The converter's state machine and its measured values.

    Parameters
    ----------
    profile : Profile
    nonlinearity : PowerNonlinearity
        The model's power curve P(f).
    ramp_hz_per_s : float
        Ramp limit of the actual frequency [Hz per device second].
    meter_noise : float
        Relative standard deviation of the power meter [-].
    rng : numpy.random.Generator
    limiter_lease : bool
        The run enable is the limiter's heartbeat (``registers.limiter_enable``; ignored
        when the profile has none).
    """

    def __init__(self, profile, nonlinearity, ramp_hz_per_s=50.0, meter_noise=0.002, rng=None,
                 limiter_lease=False):
        self.profile = profile
        self.nl = nonlinearity
        self.ramp_hz_per_s = float(ramp_hz_per_s)
        self.meter_noise = float(meter_noise)
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.bits = profile.control_bits or {}
        self.control_word = 0
        self.reference_hz = 0.0
        self.actual_hz = 0.0
        self.armed = False        # ready to switch on (a word with switch_on 0, off2/off3 1)
        self.switched_on = False
        self.fault = False
        self.fault_code = 0
        self.comm_loss = False
        self.last_write_wall = None
        self.writes = 0
        self.lease_s = (profile.limiter_lease_timeout_s if limiter_lease
                        and profile.register('limiter_enable') is not None else None)
        self.heartbeat = 0
        self.heartbeat_wall = None
        self.lease_ok = self.lease_s is None
        self.lease_drops = 0

    def _b(self, word, name, absent=True):
        n = self.bits.get(name)
        return absent if n is None else bit(word, n)

    def on_control_word(self, word):
        old = self.control_word
        self.control_word = word
        if self.fault:
            if 'fault_reset' in self.bits and self._b(word, 'fault_reset') \
                    and not self._b(old, 'fault_reset'):
                self.fault = False      # the rising edge of the reset bit
                self.fault_code = 0
                self.armed = False
            return
        enabled = self._b(word, 'off2') and self._b(word, 'off3') and self.lease_ok
        if not enabled:
            self.armed = self.switched_on = False
            self.actual_hz = 0.0 if not self._b(word, 'off2') else self.actual_hz
            return
        on = self._b(word, 'switch_on')
        if not on:
            self.switched_on = False
            self.armed = True
        elif on and self.armed and not self._b(old, 'switch_on'):
            self.switched_on = True

    def on_write(self, name, words, wall_s):
        """A master wrote register ``name``; every write of the bridge's registers resets
        the comm-loss timer (the limiter's heartbeat is supervised by its lease)."""
        if name == 'limiter_enable':
            if words[0] != self.heartbeat:
                self.heartbeat, self.heartbeat_wall = words[0], wall_s
            self.supervise_lease(wall_s)
            return
        self.last_write_wall = wall_s
        self.writes += 1
        self.comm_loss = False
        if name == 'control_word':
            self.on_control_word(words[0])
        elif name == 'frequency_reference':
            r = decode(self.profile.register('frequency_reference'), words)
            self.reference_hz = r.value if r.ok else 0.0

    @property
    def running(self):
        w = self.control_word
        return (self.switched_on and not self.fault and self.lease_ok and self._b(w, 'switch_on')
                and self._b(w, 'off2') and self._b(w, 'off3') and self._b(w, 'run'))

    def trip(self, code):
        self.fault = True
        self.fault_code = int(code) & 0xFFFF
        self.switched_on = self.armed = False
        self.actual_hz = 0.0

    def supervise_lease(self, wall_s):
        """The limiter's lease: a heartbeat of 0, or one that has not changed for
        ``limiter_lease_timeout_s`` (wall), takes the run enable away: coast."""
        if self.lease_s is None:
            return
        ok = (self.heartbeat != 0 and self.heartbeat_wall is not None
              and wall_s - self.heartbeat_wall <= self.lease_s)
        if self.lease_ok and not ok:
            self.lease_drops += 1
            self.armed = self.switched_on = False
            self.actual_hz = 0.0          # OFF2: the output is off at once
        self.lease_ok = ok

    def supervise(self, wall_s):
        """The comm-loss timer (wall time, as a real link) and the limiter's lease."""
        self.supervise_lease(wall_s)
        if self.last_write_wall is None:
            return
        if wall_s - self.last_write_wall > self.profile.comm_loss_timeout_s and not self.comm_loss:
            self.comm_loss = True
            if self.profile.comm_loss_action == 'fault':
                self.trip(0x7510)
            else:
                self.switched_on = False

    def advance(self, dt_s):
        """Ramp the actual frequency over ``dt_s`` device seconds."""
        target = min(max(self.reference_hz, 0.0), self.nl.f_max_hz) if self.running else 0.0
        step = self.ramp_hz_per_s * dt_s
        d = target - self.actual_hz
        self.actual_hz = target if abs(d) <= step else self.actual_hz + math.copysign(step, d)

    def power_w(self):
        """The true output power at the actual frequency [W]."""
        return float(self.nl.power_w(min(self.actual_hz, self.nl.f_max_hz)))

    def measured_power_w(self):
        p = self.power_w()
        return p * (1.0 + self.meter_noise * float(self.rng.standard_normal())) if p else 0.0

    def status_word(self):
        out = 0
        names = {
            'ready': (self.armed or self.switched_on) and not self.fault,
            'ready_run': self.switched_on and not self.fault,
            'running': self.running,
            'fault': self.fault,
            'off2_inactive': self._b(self.control_word, 'off2', True) and self.lease_ok,
            'off3_inactive': self._b(self.control_word, 'off3', True),
            'switch_on_inhibited': not (self.armed or self.switched_on),
            'alarm': self.comm_loss or self.fault,
            'at_setpoint': self.running and abs(self.actual_hz - self.reference_hz) < 1.0,
            'remote': True,
            'comm_loss': self.comm_loss,
        }
        for name, n in (self.profile.status_bits or {}).items():
            if names.get(name):
                out |= 1 << n
        return out


class FieldDevice:
    """The device: registers, the drive, the input module and the pipe model.

    Parameters
    ----------
    profile : Profile
    config : PlantConfig
        The pipe (sample period h, preset, flow, disturbance, f_max); its measurement
        noise is replaced by the inputs' own ``sensor_noise_c``.
    real_time_factor : float
        Device seconds per wall second.
    sensor_noise_c : float
        Standard deviation of each input's own noise [K].
    inputs : int
        Temperature inputs served (1..3, at most the profile's).
    faults : list of Fault
    substeps : int
        Pipe and drive steps per sample h.
    limiter_lease : bool
        The drive honours the limiter's enable lease (see the module doc).
    """

    def __init__(self, profile, config, real_time_factor=1.0, sensor_noise_c=0.05, inputs=3,
                 faults=(), substeps=10, ramp_hz_per_s=50.0, seed=0, limiter_lease=False):
        from collections import deque

        from skintrace_plant.simulator import PlantSimulator
        self.profile = profile
        self.config = config
        self.h = float(config.sample_period_s)
        self.substeps = int(substeps)
        self.input_disturbance = config.disturbance == 'input'
        self.sim = PlantSimulator(config.with_(
            sample_period_s=self.h / self.substeps, disturbance='none', noise_std_c=0.0,
            sensor_delay_samples=config.sensor_delay_samples * self.substeps))
        self._power_h_ago = deque([0.0] * self.substeps, maxlen=self.substeps)
        self.r = float(real_time_factor)
        self.rng = np.random.default_rng(seed + 1)
        self.drive = DriveModel(profile, self.sim.nonlinearity, ramp_hz_per_s, rng=self.rng,
                                limiter_lease=limiter_lease)
        # the limiter's own sensor: its own noise stream, apart from the controller's inputs
        self.limiter_rng = np.random.default_rng(seed + 2)
        self.store = store_for_profile(profile, self._on_write)
        self.regs = profile.temperature_inputs()[:max(1, min(3, int(inputs)))]
        self.sensor_noise_c = float(sensor_noise_c)
        self.faults = sorted(faults, key=lambda f: f.at_s)
        self.open_inputs = set()
        self._fired = set()
        self.t0_wall = None
        self._t_s = 0.0           # device time of the newest tick [s]
        self.requests = 0
        self.samples_read = 0
        self.sample_to_write_s = []
        self._sample_wall = None
        self._by_address = {}
        for name in ('frequency_reference', 'control_word', 'keep_alive', 'limiter_enable'):
            reg = profile.register(name)
            if reg is not None:
                for a in range(reg.address, reg.address + reg.words):
                    self._by_address[a] = reg
        self._pending = {}
        self._publish()

    # --- time ------------------------------------------------------------------------
    def device_time_s(self, wall_s):
        return 0.0 if self.t0_wall is None else (wall_s - self.t0_wall) * self.r

    def active(self, kind, wall_s=None):
        """The fault of ``kind`` in effect at ``wall_s`` (None: at the pipe's time)."""
        t = self._t_s if wall_s is None else self.device_time_s(wall_s)
        for f in self.faults:
            if f.kind == kind and f.at_s <= t < f.at_s + f.duration_s:
                return f
        return None

    def _on_write(self, address, words):
        wall = time.monotonic()
        # collect the words per register (a 32-bit register may come in one write)
        for i, w in enumerate(words):
            reg = self._by_address.get(address + i)
            if reg is None:
                continue
            got = self._pending.setdefault(reg.name, {})
            got[address + i - reg.address] = w
            if len(got) == reg.words:
                self.drive.on_write(reg.name, [got[j] for j in range(reg.words)], wall)
                del self._pending[reg.name]

    def tick(self, wall_s):
        """One drive update (1 / substeps of a sample); steps the pipe at the sample's end."""
        if self.t0_wall is None:
            self.t0_wall = wall_s
        t = self._t_s = self.device_time_s(wall_s)
        for i, f in enumerate(self.faults):
            if f.kind == 'fault' and f.at_s <= t and i not in self._fired:
                self._fired.add(i)
                self.drive.trip(f.value)
            if f.kind == 'open' and f.at_s <= t:
                self.open_inputs.add(int(f.value))
        self.drive.supervise(wall_s)
        self.drive.advance(self.h / self.substeps)
        p = self.drive.power_w()
        pe = p + 0.5 * self._power_h_ago[0] if self.input_disturbance else p
        self._power_h_ago.append(p)
        nl = self.sim.nonlinearity
        self.sim.step(float(nl.frequency_hz(min(max(pe, 0.0), nl.max_power_w))))
        self._publish()

    @property
    def time_s(self):
        """The pipe model's time [device s]."""
        return self.sim.time_s

    # --- registers -------------------------------------------------------------------
    def _put(self, name, value):
        reg = self.profile.register(name)
        if reg is None:
            return
        v = 0.0 if value is None or not math.isfinite(value) else value
        words, _ = encode(reg, v)
        self.store.set(reg.table, reg.address, words)

    def _publish(self):
        d = self.drive
        self._put('actual_frequency', d.actual_hz)
        self._put('output_power', d.measured_power_w())
        # I = P / (R I) ... the converter's current is not modelled: P / 400 V as a reading
        self._put('output_current', d.power_w() / 400.0)
        self._put('status_word', d.status_word())
        self._put('fault_code', d.fault_code if d.fault else 0)
        leak = self.active('leak')
        self._put('earth_leakage', 0.5 if leak is None else leak.value)
        status = 0
        stride = self.profile.input_status_stride
        oc = (self.profile.input_status_bits or {}).get('open_circuit')
        y = self.sim.measurement()
        for i, reg in enumerate(self.regs):
            if (i + 1) in self.open_inputs:
                if oc is not None:
                    status |= 1 << (i * stride + oc)
                words, _ = encode(reg, (type_range(reg.type)[1] - reg.offset) / reg.scale)
                self.store.set(reg.table, reg.address, words)
                continue
            value = y + self.sensor_noise_c * float(self.rng.standard_normal())
            self._put(reg.name, value)
        if self.profile.register('temperature_status') is not None:
            self._put('temperature_status', status)
        self._publish_limiter_input(y)

    def _publish_limiter_input(self, y):
        """The limiter's own input: the pipe's temperature with its own noise, or open
        circuit (status bit, value at the type's maximum) under ``limiter_open``."""
        reg = self.profile.register('limiter_temperature')
        if reg is None:
            return
        noise = self.sensor_noise_c * float(self.limiter_rng.standard_normal())
        status = 0
        if self.active('limiter_open') is not None:
            oc = (self.profile.input_status_bits or {}).get('open_circuit')
            status = 0 if oc is None else 1 << oc
            words, _ = encode(reg, (type_range(reg.type)[1] - reg.offset) / reg.scale)
            self.store.set(reg.table, reg.address, words)
        else:
            self._put('limiter_temperature', y + noise)
        self._put('limiter_temperature_status', status)

    # --- the wire --------------------------------------------------------------------
    def _note(self, frame, wall_s):
        """Latency bookkeeping: a read of the first temperature input starts a sample;
        the next write of the frequency reference ends it (sample-to-write, wall s)."""
        pdu = frame.pdu
        if len(pdu) < 5:
            return
        address = int.from_bytes(pdu[1:3], 'big')
        count = int.from_bytes(pdu[3:5], 'big') if pdu[0] != 6 else 1
        t = self.regs[0]
        ref = self.profile.register('frequency_reference')
        table = {3: 'holding', 4: 'input'}.get(pdu[0])
        if table == t.table and address <= t.address < address + count:
            self.samples_read += 1
            self._sample_wall = wall_s
        elif pdu[0] in (6, 16) and address <= ref.address < address + count \
                and self._sample_wall is not None:
            self.sample_to_write_s.append(wall_s - self._sample_wall)
            self._sample_wall = None

    def stats(self):
        """Requests, samples and the sample-to-write latencies [ms] so far."""
        lat = sorted(1000.0 * x for x in self.sample_to_write_s)

        def q(p):
            return lat[min(len(lat) - 1, int(round(p / 100.0 * (len(lat) - 1))))] if lat else None
        return {'requests': self.requests, 'samples_read': self.samples_read,
                'requests_per_sample': (self.requests / self.samples_read
                                        if self.samples_read else None),
                'sample_to_write_n': len(lat), 'sample_to_write_p50_ms': q(50),
                'sample_to_write_p99_ms': q(99)}

    def answer(self, frame, wall_s):
        """The response bytes to one request frame (exception injection included)."""
        self.requests += 1
        self._note(frame, wall_s)
        exc = self.active('exception', wall_s)
        if exc is not None and frame.pdu:
            return build_frame(frame.transaction_id, frame.unit_id,
                               exception_pdu(frame.pdu[0], int(exc.value)))
        return build_frame(frame.transaction_id, frame.unit_id, self.store.handle(frame.pdu))


class DeviceServer:
    """The asyncio Modbus TCP server of a :class:`FieldDevice` on 127.0.0.1."""

    def __init__(self, device, host='127.0.0.1', port=0):
        self.device = device
        self.host = host
        self.port = port
        self.server = None
        self.writers = set()
        self.connections = 0

    async def _client(self, reader, writer):
        dev = self.device
        if dev.active('drop', time.monotonic()) is not None:
            writer.close()
            return
        self.connections += 1
        self.writers.add(writer)
        buf = b''
        try:
            while True:
                data = await reader.read(4096)
                if not data:
                    break
                buf += data
                try:
                    frames, buf = split_frames(buf)
                except FramingError:
                    break
                for f in frames:
                    now = time.monotonic()
                    if dev.active('drop', now) is not None:
                        return
                    late = dev.active('late', now)
                    if late is not None:
                        await asyncio.sleep(late.value / 1000.0)
                    writer.write(dev.answer(f, now))
                await writer.drain()
        except (ConnectionError, asyncio.IncompleteReadError, asyncio.CancelledError):
            pass
        finally:
            self.writers.discard(writer)
            writer.close()

    async def _ticker(self, stop_at_s=None):
        dev = self.device
        period = dev.h / dev.r / dev.substeps
        t0 = time.monotonic()
        n = 0
        dropping = False
        while True:
            n += 1
            await asyncio.sleep(max(0.0, t0 + n * period - time.monotonic()))
            now = time.monotonic()
            dev.tick(now)
            drop = dev.active('drop', now) is not None
            if drop and not dropping:
                for w in list(self.writers):
                    w.close()
            dropping = drop
            if stop_at_s is not None and dev.device_time_s(now) >= stop_at_s:
                return

    async def serve(self, on_ready=None, stop_at_s=None):
        self.server = await asyncio.start_server(self._client, self.host, self.port)
        self.port = self.server.sockets[0].getsockname()[1]
        if on_ready is not None:
            on_ready(self.port)
        async with self.server:
            await self._ticker(stop_at_s)


class DeviceThread:
    """A :class:`DeviceServer` on its own thread and event loop (tests, bench,
    commissioning against the simulated device in-process).

    ``with DeviceThread(device) as t:`` ... ``t.port``.
    """

    def __init__(self, device, host='127.0.0.1', port=0):
        import threading
        self.server = DeviceServer(device, host, port)
        self.device = device
        self._ready = threading.Event()
        self._thread = threading.Thread(target=self._run, name='field-device', daemon=True)
        self._loop = None
        self._task = None
        self.error = None

    def _run(self):
        self._loop = asyncio.new_event_loop()
        try:
            self._task = self._loop.create_task(self.server.serve(lambda p: self._ready.set()))
            self._loop.run_until_complete(self._task)
        except (asyncio.CancelledError, Exception) as exc:  # noqa: BLE001 - kept for the caller
            if not isinstance(exc, asyncio.CancelledError):
                self.error = exc
        finally:
            self._ready.set()
            # the connections' tasks end with the loop
            pending = [t for t in asyncio.all_tasks(self._loop) if not t.done()]
            for t in pending:
                t.cancel()
            if pending:
                self._loop.run_until_complete(asyncio.gather(*pending, return_exceptions=True))
            self._loop.close()

    @property
    def port(self):
        return self.server.port

    def start(self, timeout_s=10.0):
        self._thread.start()
        if not self._ready.wait(timeout_s) or self.error is not None:
            raise RuntimeError(f'field device did not start: {self.error}')
        return self

    def call(self, fn):
        """Run ``fn()`` on the device's loop thread (fault injection) and wait."""
        import concurrent.futures
        fut = concurrent.futures.Future()

        def run():
            try:
                fut.set_result(fn())
            except Exception as exc:  # noqa: BLE001 - handed back
                fut.set_exception(exc)
        self._loop.call_soon_threadsafe(run)
        return fut.result(10.0)

    def stop(self):
        if self._loop is not None and self._task is not None and not self._loop.is_closed():
            try:
                self._loop.call_soon_threadsafe(self._task.cancel)
            except RuntimeError:
                pass
        self._thread.join(10.0)

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()
