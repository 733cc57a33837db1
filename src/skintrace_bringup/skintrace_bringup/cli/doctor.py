"""``skintrace doctor [--json]``: what ROS this is and whether the interfaces work."""

import importlib
import importlib.metadata
import os
import platform
import sys
import xml.etree.ElementTree as ET

from .output import print_json, print_table

PACKAGES = ('skintrace_msgs', 'skintrace_plant', 'skintrace_control', 'skintrace_bringup')
INTERFACES = ('skintrace_msgs.msg.HeatingPower', 'skintrace_msgs.msg.FrequencyCommand',
              'skintrace_msgs.msg.ControllerState', 'skintrace_msgs.msg.PlantState',
              'skintrace_msgs.srv.ResetTrip')


def add_arguments(parser):
    parser.add_argument('--json', action='store_true', help='print one JSON object')


def _ros_distro():
    if os.environ.get('ROS_DISTRO'):
        return os.environ['ROS_DISTRO']
    for dist in importlib.metadata.distributions():
        name = (dist.metadata['Name'] or '').lower()
        if name.startswith('ros-') and name.endswith('-rclpy') and name.count('-') == 2:
            return name.split('-')[1]
    return None


def _package_versions():
    out = {}
    try:
        from ament_index_python.packages import get_package_share_directory
    except ImportError:
        return {p: None for p in PACKAGES}
    for pkg in PACKAGES:
        try:
            share = get_package_share_directory(pkg)
            root = ET.parse(os.path.join(share, 'package.xml')).getroot()
            out[pkg] = root.findtext('version')
        except Exception:  # noqa: BLE001 - reported as missing
            out[pkg] = None
    return out


def _interfaces():
    errors = []
    try:
        from rclpy.serialization import deserialize_message, serialize_message
    except ImportError as exc:
        return False, [f'rclpy.serialization: {exc}']
    for dotted in INTERFACES:
        mod, _, name = dotted.rpartition('.')
        try:
            cls = getattr(importlib.import_module(mod), name)
            if mod.endswith('.msg'):
                msg = cls()
                if type(deserialize_message(serialize_message(msg), cls)) is not cls:
                    errors.append(f'{dotted}: round trip changed type')
            else:
                cls.Request(), cls.Response()
        except Exception as exc:  # noqa: BLE001 - reported, not raised
            errors.append(f'{dotted}: {exc}')
    return not errors, errors


def collect():
    """The doctor report as a dict (JSON keys are a contract)."""
    try:
        import rclpy
        rmw = rclpy.get_rmw_implementation_identifier()
        rclpy_version = importlib.metadata.version('ros-rclpy') if _has('ros-rclpy') else None
    except Exception as exc:  # noqa: BLE001
        rmw, rclpy_version = f'unavailable: {exc}', None
    ok, errors = _interfaces()
    source = os.environ.get('SKINTRACE_ROS_SOURCE') or (
        'apt' if os.path.exists('/opt/ros/jazzy/setup.bash') else 'pip')
    executor = os.environ.get('SKINTRACE_EXECUTOR', 'sample') or 'sample'
    try:
        from skintrace_infra.executor import EXECUTORS
    except Exception:  # noqa: BLE001 - the report works without ROS
        EXECUTORS = ('sample', 'single_threaded')
    from ..shm import survey
    zombies, in_use = survey()
    problems = []
    if executor not in EXECUTORS:
        problems.append(f'SKINTRACE_EXECUTOR={executor!r} is not one of '
                        f'{", ".join(EXECUTORS)}: every node would refuse to start')
    return {
        'ros_distro': _ros_distro(),
        'rmw_implementation': rmw,
        'discovery_range': os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE'),
        'ros_domain_id': os.environ.get('ROS_DOMAIN_ID', '0'),
        'fastdds_builtin_transports': os.environ.get('FASTDDS_BUILTIN_TRANSPORTS', 'DEFAULT'),
        'executor': executor,
        'executor_ok': executor in EXECUTORS,
        # Fast DDS shared memory: the rmw adds its own SHM transport under LOCALHOST
        # discovery; files left by killed processes are removed when a run starts
        'shm_files_in_use': in_use,
        'shm_stale_groups': len(zombies),
        'problems': problems,
        'python': platform.python_version(),
        'python_executable': sys.executable,
        'ros_source': source,
        'rclpy_version': rclpy_version,
        'packages': _package_versions(),
        'interfaces_ok': ok,
        'interface_errors': errors,
    }


def _has(dist):
    try:
        importlib.metadata.version(dist)
        return True
    except importlib.metadata.PackageNotFoundError:
        return False


def run(args):
    report = collect()
    if args.json:
        print_json(report)
    else:
        rows = [(k, v, '') for k, v in report.items()
                if k not in ('packages', 'interface_errors', 'problems')]
        rows += [(f'package {k}', v, '') for k, v in report['packages'].items()]
        rows += [('interface error', e, '') for e in report['interface_errors']]
        rows += [('PROBLEM', p, '') for p in report['problems']]
        print_table(rows)
    for p in report['problems']:
        print(f'skintrace doctor: {p}', file=sys.stderr)
    healthy = (report['interfaces_ok'] and report['discovery_range'] == 'LOCALHOST'
               and not report['problems'])
    return 0 if healthy else 1
