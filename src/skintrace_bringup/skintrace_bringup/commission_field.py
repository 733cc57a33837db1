"""Commissioning through the field bridges (``skintrace commission --field PROFILE``):
what the field mode adds to :mod:`skintrace_bringup.commissioning`'s stages.

- The experiment runs ``commission_field.launch.yaml`` (the simulated field device
  unless ``--host`` names a real one, ``temperature_bridge``, ``converter_bridge``,
  the exciter, the recorder) under one parameter file, :func:`experiment_doc`.
- The verification runs ``field.launch.yaml`` with the written parameter file
  (a setpoint step only: a flow step needs the simulated pipe's flow, which a real
  pipe does not have).
- The parameter file (:func:`params_doc_field`) is one that ``./skintrace up
  --launch field.launch.yaml --arg config:=params.yaml`` takes by itself: the
  commissioned controller and commander, and the sections of the field
  configuration (``--field-config``, default ``config/field.yaml``) the bridges
  need, with the circuit's sample period, frequency limit and profile; against the
  simulated device also its pipe model (``pipe_plant``, which the device reads and a
  real pipe ignores). On a real pipe (``--host``) every node runs on wall time: no
  section has ``use_sim_time``.

No rclpy here: files and settings only.
"""

import copy
import os
import socket

from .cli import CliError

#: The simulated device's real-time factor when none is given.
DEFAULT_REAL_TIME_FACTOR = 20.0

#: ``verification_flow_step`` in field mode.
FLOW_STEP_SKIPPED = ('skipped: field mode (the flow of a real pipe is not the '
                     "commissioning's to change; the verification is a setpoint step)")

#: The simulated plant node's own parameters, which the field device does not use.
PLANT_NODE_ONLY = ('mode', 'command_timeout_s', 'republish_period_s')

#: The sections of the field configuration a field parameter file carries over.
BRIDGE_SECTIONS = ('converter_bridge', 'temperature_bridge')


def free_port():
    """A TCP port on 127.0.0.1 that was free a moment ago (bound to port 0, closed)."""
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def default_field_config():
    """The shipped ``config/field.yaml`` (installed share, else the source tree)."""
    try:
        from ament_index_python.packages import get_package_share_directory
        path = os.path.join(get_package_share_directory('skintrace_bringup'), 'config',
                            'field.yaml')
        if os.path.exists(path):
            return path
    except Exception:  # noqa: BLE001 - not installed: the source tree's
        pass
    here = os.path.dirname(os.path.abspath(__file__))
    return os.path.normpath(os.path.join(here, '..', '..', '..', 'config', 'field.yaml'))


def check_settings(s):
    """Refuse field settings that cannot run (CliError, one line): the profile (loaded
    and checked against ``f_max_hz``), the real-time factor (1 on a real pipe), the
    port, the field configuration file."""
    from skintrace_field.profile import load_profile
    try:
        profile = load_profile(s.field_profile)
        profile.check_f_max(s.f_max_hz)
    except (ValueError, OSError) as exc:
        raise CliError(f'--field {s.field_profile}: {exc}') from None
    r = s.real_time_factor
    if not (r == r and 0 < r <= 10000):
        raise CliError(f'--real-time-factor must lie in (0, 10000], got {r}')
    if s.field_host is not None and r != 1.0:
        raise CliError(f'--real-time-factor {r:g} with --host: a real pipe runs at 1x '
                       '(the factor applies to the simulated device only)')
    if s.field_port is not None and not 1 <= s.field_port <= 65535:
        raise CliError(f'--port must lie in 1..65535, got {s.field_port}')
    base_sections(s.field_config)


def base_sections(path):
    """{node name: ros__parameters} of the field configuration file (CliError when it
    cannot be read)."""
    import yaml

    from .scenario import node_parameters
    try:
        with open(path, encoding='utf-8') as fh:
            doc = yaml.safe_load(fh) or {}
    except OSError as exc:
        raise CliError(f'--field-config {path}: {exc.strerror}') from None
    except yaml.YAMLError as exc:
        raise CliError(f'--field-config {path}: not YAML ({str(exc).splitlines()[0]})') from None
    if not isinstance(doc, dict):
        raise CliError(f'--field-config {path}: not a parameter file (node_name: '
                       'ros__parameters:)')
    return {name: dict(node_parameters(doc, name) or {})
            for name in BRIDGE_SECTIONS + ('frequency_commander', 'bag_recorder')}


def sim_clock(s):
    """The circuit's time: /clock at R x wall time against the simulated device, wall
    time on a real pipe."""
    return s.field_host is None


def _timed(params, s):
    """``params`` with ``use_sim_time`` as the circuit's time asks (none on wall time)."""
    out = dict(params)
    out.pop('use_sim_time', None)
    if sim_clock(s):
        out['use_sim_time'] = True
    return out


def _bridges(s, base):
    """The two bridges' sections: the field configuration's, with the circuit's sample
    period, frequency limit and profile."""
    h, f_max = float(s.sample_period_s), float(s.f_max_hz)
    conv = dict(base['converter_bridge'], sample_period_s=h, f_max_hz=f_max,
                profile=s.field_profile)
    temp = dict(base['temperature_bridge'], sample_period_s=h, profile=s.field_profile)
    temp.pop('use_sim_time', None)     # it is the clock (wall timer of period h / R)
    return {'/**/converter_bridge': {'ros__parameters': _timed(conv, s)},
            '/**/temperature_bridge': {'ros__parameters': temp}}


def device_plant(plant):
    """The simulated device's pipe model: the pipe_plant parameters it reads."""
    return {k: v for k, v in plant.items() if k not in PLANT_NODE_ONLY}


def experiment_doc(run, exciter):
    """The experiment's one parameter file (``commission_field.launch.yaml``'s
    ``config``): the device's pipe model, the bridges, the exciter (``exciter``: its
    parameters), the recorder."""
    s = run.settings
    base = base_sections(s.field_config)
    doc = {}
    if s.field_host is None:
        doc['/**/pipe_plant'] = {'ros__parameters': device_plant(run.plant)}
    doc.update(_bridges(s, base))
    doc['/**/exciter'] = {'ros__parameters': _timed(exciter, s)}
    doc['/**/bag_recorder'] = {'ros__parameters': _timed(base['bag_recorder'], s)}
    return doc


def params_doc_field(run, pdoc, plant=None):
    """The field parameter file: the commissioned controller (``pdoc``'s, as it is) and
    commander (the field configuration's section under ``pdoc``'s values: e.g. its
    watchdog allowance for late requests), the bridges, the recorder, and with the
    simulated device its pipe model (``plant``: the pipe_plant parameters; None: none)."""
    s = run.settings
    base = base_sections(s.field_config)
    ctl = pdoc['/**/ladrc_controller']['ros__parameters']
    cmd = dict(base['frequency_commander'], **pdoc['/**/frequency_commander']['ros__parameters'])
    doc = {}
    if plant is not None and s.field_host is None:
        doc['/**/pipe_plant'] = {'ros__parameters': device_plant(plant)}
    doc['/**/ladrc_controller'] = {'ros__parameters': _timed(ctl, s)}
    doc['/**/frequency_commander'] = {'ros__parameters': _timed(cmd, s)}
    doc.update(_bridges(s, base))
    doc['/**/bag_recorder'] = {'ros__parameters': _timed(base['bag_recorder'], s)}
    return copy.deepcopy(doc)


def launch_args(s, config, duration_s, port):
    """The launch arguments of both field graphs (experiment and verification)."""
    args = {'config': config, 'duration_s': repr(float(duration_s)),
            'real_time_factor': repr(float(s.real_time_factor)), 'profile': s.field_profile,
            'port': str(int(port)), 'sim_clock': 'true' if sim_clock(s) else 'false',
            'device': 'false' if s.field_host is not None else 'true'}
    if s.field_host is not None:
        args['host'] = s.field_host
    else:
        extra = [f'--seed {int(s.seed)}']
        if s.noise_c is not None:
            extra.append(f'--sensor-noise-c {float(s.noise_c)!r}')
        args['device_args'] = ' '.join(extra)
    return args


def port_of(s):
    """The device's port: ``--port``, else a free one for the simulated device, else 502."""
    if s.field_port is not None:
        return int(s.field_port)
    return free_port() if s.field_host is None else 502


def up_command(s, params_path):
    """The ``./skintrace up`` line that runs the written file (the report's ``field``)."""
    cmd = ['./skintrace', 'up', '--launch', 'field.launch.yaml', '--arg',
           f'config:={params_path}', '--arg', f'profile:={s.field_profile}']
    if s.field_host is not None:
        cmd += ['--arg', 'device:=false', '--arg', f'host:={s.field_host}', '--arg',
                f'port:={port_of(s)}', '--arg', 'sim_clock:=false', '--duration-s', '0']
    else:
        cmd += ['--real-time-factor', f'{s.real_time_factor:g}']
    return ' '.join(cmd)
