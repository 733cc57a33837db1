"""``skintrace field-sim``: the simulated field device (converter + temperature input
module) as a Modbus TCP server on 127.0.0.1, driven by the plant model in real
time or at a factor (:mod:`skintrace_bringup.field_device`). No rclpy.

The first line on stdout says where it listens (``field-sim: listening on
127.0.0.1:PORT ...``; ``--port 0`` picks a free port). SIGINT or SIGTERM ends it
with exit code 0; so does ``--duration-s`` (device seconds).
"""

import asyncio
import math
import signal
import sys


def add_arguments(parser):
    parser.add_argument('--port', type=int, required=True,
                        help='TCP port on 127.0.0.1 (0: a free one, printed)')
    parser.add_argument('--host', default='127.0.0.1',
                        help='address to bind (default 127.0.0.1; the device is a test tool)')
    parser.add_argument('--profile', default='generic',
                        help='register profile: a shipped name (generic, abb_drives) or a file')
    parser.add_argument('--real-time-factor', type=float, default=1.0, metavar='R',
                        help='device seconds per wall second (default 1: as a real pipe)')
    parser.add_argument('--plant-model', default=None, metavar='FILE|PRESET',
                        help="the pipe model (default: the parameter file's pipe_plant preset, "
                             'else paper)')
    parser.add_argument('--config', default=None,
                        help="parameter file whose pipe_plant section sets the pipe (sample "
                             'period, flow, disturbance, noise, f_max); default config/paper.yaml')
    parser.add_argument('--inputs', type=int, default=3, choices=(1, 2, 3),
                        help='temperature inputs served (default 3)')
    parser.add_argument('--sensor-noise-c', type=float, default=0.05,
                        help='standard deviation of each input\'s own noise [K]')
    parser.add_argument('--ramp-hz-per-s', type=float, default=50.0,
                        help='ramp limit of the drive [Hz per device second]')
    parser.add_argument('--fault', action='append', default=[], metavar='KIND@T[:A[:B]]',
                        help='inject a fault at device time T [s]: drop@T:D, late@T:D:MS, '
                             'exception@T:D[:CODE], open@T:INPUT, fault@T[:CODE], '
                             'limiter_open@T[:D], leak@T:MA[:D] (repeatable)')
    parser.add_argument('--limiter-lease', choices=('on', 'off'), default='off',
                        help="on: the drive's run enable is the independent limiter's "
                             'heartbeat (the profile\'s limiter_enable register): without a '
                             'change within limiter_lease_timeout_s it coasts (default off: '
                             'the register is served, not enforced)')
    parser.add_argument('--duration-s', type=float, default=0.0,
                        help='device seconds to run (0: until stopped)')
    parser.add_argument('--seed', type=int, default=0, help='noise seed')
    parser.add_argument('--stats', metavar='FILE', default=None,
                        help='at the end, write the request counts and the sample-to-write '
                             'latencies (first input read to reference written, wall) as JSON')


def build_device(args):
    """The :class:`FieldDevice` the arguments describe (ValueError with the reason)."""
    from skintrace_field.profile import load_profile
    from skintrace_plant.simulator import PlantConfig

    from ..field_device import Fault, FieldDevice
    from ..scenario import node_parameters
    if not (math.isfinite(args.real_time_factor) and 0 < args.real_time_factor <= 10000):
        raise ValueError(f'--real-time-factor must lie in (0, 10000], got {args.real_time_factor}')
    if args.host not in ('127.0.0.1', 'localhost', '::1'):
        raise ValueError(f'--host {args.host!r}: the simulated device binds loopback only')
    if not 0 <= args.port <= 65535:
        raise ValueError(f'--port must lie in 0..65535, got {args.port}')
    profile = load_profile(args.profile)
    params = {}
    path = args.config or _default_config()
    if path:
        import yaml
        try:
            with open(path, encoding='utf-8') as fh:
                params = node_parameters(yaml.safe_load(fh), 'pipe_plant') or {}
        except OSError as exc:
            raise ValueError(f'--config {path}: {exc.strerror}') from None
    if args.plant_model:
        params['preset'] = args.plant_model
    params.setdefault('noise_seed', args.seed)
    config = PlantConfig.from_node_parameters(params)
    profile.check_f_max(config.f_max_hz)
    faults = [Fault.parse(f) for f in args.fault]
    lease = getattr(args, 'limiter_lease', 'off') == 'on'
    if lease and profile.register('limiter_enable') is None:
        raise ValueError(f'--limiter-lease on: profile {profile.name} has no '
                         'registers.limiter_enable')
    return FieldDevice(profile, config, args.real_time_factor, args.sensor_noise_c, args.inputs,
                       faults, ramp_hz_per_s=args.ramp_hz_per_s, seed=args.seed,
                       limiter_lease=lease)


def _default_config():
    import os
    here = os.path.realpath(__file__)
    top = here
    for _ in range(5):   # cli -> skintrace_bringup -> skintrace_bringup -> src -> top
        top = os.path.dirname(top)
    path = os.path.join(top, 'config', 'paper.yaml')
    if os.path.isfile(path):
        return path
    try:
        from ament_index_python.packages import get_package_share_directory
        path = os.path.join(get_package_share_directory('skintrace_bringup'), 'config',
                            'paper.yaml')
        return path if os.path.isfile(path) else None
    except Exception:  # noqa: BLE001 - no installed share: the model's defaults
        return None


def run(args):
    from ..field_device import DeviceServer
    device = build_device(args)
    server = DeviceServer(device, args.host, args.port)

    def ready(port):
        print(f'field-sim: listening on {args.host}:{port} (profile {device.profile.name}, '
              f'R={args.real_time_factor:g}, h={device.h:g} s, inputs {len(device.regs)})',
              flush=True)

    async def main():
        loop = asyncio.get_running_loop()
        stop = asyncio.Event()
        for s in (signal.SIGINT, signal.SIGTERM):
            loop.add_signal_handler(s, stop.set)
        task = asyncio.create_task(server.serve(ready, args.duration_s or None))
        waiter = asyncio.create_task(stop.wait())
        done, _ = await asyncio.wait({task, waiter}, return_when=asyncio.FIRST_COMPLETED)
        for t in (task, waiter):
            if t not in done:
                t.cancel()
        if task in done and task.exception() is not None:
            raise task.exception()

    try:
        asyncio.run(main())
    except OSError as exc:
        print(f'skintrace field-sim: error: cannot listen on {args.host}:{args.port}: '
              f'{exc.strerror or exc}', file=sys.stderr)
        return 2
    print(f'field-sim: stopped after {device.requests} requests, device time '
          f'{device.time_s:g} s', flush=True)
    if args.stats:
        import json
        with open(args.stats, 'w', encoding='utf-8') as fh:
            json.dump(device.stats(), fh)
    return 0


def process_main(argv=None):
    """The ``field_device`` executable: ``field-sim``'s arguments, and
    ``--device-args=TEXT`` (more of them in one text, split as a shell does); a
    launch's ``--ros-args ...`` tail (launch_ros and ``up`` add one to every node) is
    dropped, the device is no ROS node."""
    import argparse
    import shlex
    argv = list(sys.argv[1:] if argv is None else argv)
    if '--ros-args' in argv:
        argv = argv[:argv.index('--ros-args')]
    # --device-args=TEXT: more of these arguments as one text (a launch file's
    # device_args, which ros2 launch passes as one argument whatever it holds)
    more = [a for a in argv if a.startswith('--device-args=')]
    argv = [a for a in argv if not a.startswith('--device-args=')]
    try:
        for a in more:
            argv += shlex.split(a.split('=', 1)[1])
    except ValueError as exc:
        print(f'field_device: error: --device-args: {exc}', file=sys.stderr, flush=True)
        return 2
    parser = argparse.ArgumentParser(prog='field_device', description=__doc__.splitlines()[0])
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        code = run(args)
    except ValueError as exc:
        print(f'field_device: error: {exc}', file=sys.stderr, flush=True)
        code = 2
    sys.stdout.flush()
    return code
