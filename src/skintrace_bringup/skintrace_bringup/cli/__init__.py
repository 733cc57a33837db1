"""``./skintrace <verb>``: one module per verb, each with ``add_arguments(parser)``
and ``run(args) -> int``. Verbs are imported lazily so that ``--help`` and
``doctor`` work even where a heavier dependency is broken.

Exit codes: 0 success, 1 the job ran but failed (e.g. a target missed where the
verb checks one), 2 bad usage or bad input (a clear one-line error).
"""

import argparse
import importlib
import sys

#: verb -> (module, one-line help). The order is the order of ``--help``.
VERBS = {
    'doctor': ('doctor', 'environment report: ROS distro, RMW, discovery range, interfaces'),
    'em': ('em', 'skin-effect electromagnetics of the pipe at one frequency'),
    'thermal': ('thermal', 'discrete thermal model (FOPDT) for a flow velocity'),
    'design': ('design', 'heat-tracing design: heat loss, power, frequency, supply'),
    'simulate': ('simulate', 'in-process closed-loop simulation (LADRC / PID)'),
    'report': ('report', 'figures and metric tables like the paper (Figs. 7-9)'),
    'identify': ('identify', 'Hammerstein identification (auxiliary model + PSO)'),
    'up': ('up', 'run the ROS 2 graph from a launch file (lockstep sim time)'),
    'demo': ('demo', 'the paper scenario end to end through ROS, recorded and plotted'),
    'param': ('param', 'list/get/set parameters of a running node; docs, check a parameter file'),
    'bag': ('bag', 'rosbag2 MCAP bags: info, export, plot'),
    'commission': ('commission', 'commission an unknown pipe: excite, record, identify, tune, verify'),
    'reset-trip': ('reset_trip', "clear a controller's latched over-temperature trip (its service); "
                   '--limiter: the limiter\'s, with its credential on stdin'),
    'opcua': ('opcua', 'OPC UA gateway users: add a viewer or operator (salted hash), list them'),
    'field-sim': ('field_sim', 'simulated field device: converter + temperature inputs over Modbus TCP'),
}


class CliError(Exception):
    """A user-facing error: printed as one line, exit code 2."""


def build_parser():
    parser = argparse.ArgumentParser(
        prog='skintrace',
        usage='skintrace VERB [options]   (skintrace VERB --help for the options)',
        description='skintrace: skin-effect heat-tracing control stack (ROS 2 Jazzy).',
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog='verbs:\n' + '\n'.join(f'  {v:<10} {h}' for v, (_, h) in VERBS.items()))
    return parser


def parse_and_validate(verb, argv):
    """``(module, args)`` of ``skintrace VERB ARGV...``: parsed and every flag checked
    (:func:`skintrace_bringup.cli.checks.validate`); nothing is started or written.

    Raises
    ------
    SystemExit
        argparse's own usage errors (code 2) and ``--help`` (code 0).
    ValueError, CliError
        A flag that is not acceptable (one line).
    """
    from .checks import validate
    module_name, helptext = VERBS[verb]
    module = importlib.import_module(f'skintrace_bringup.cli.{module_name}')
    vp = argparse.ArgumentParser(prog=f'skintrace {verb}', description=helptext)
    module.add_arguments(vp)
    args = vp.parse_args(argv)
    validate(verb, vp, args)
    return module, args


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    if not argv or argv[0] in ('-h', '--help'):
        parser.print_help()
        return 0
    verb = argv[0]
    if verb not in VERBS:
        parser.print_usage(sys.stderr)
        print(f"skintrace: unknown verb {verb!r}; see 'skintrace --help'", file=sys.stderr)
        return 2
    try:
        module, args = parse_and_validate(verb, argv[1:])
    except ImportError as exc:
        print(f'skintrace {verb}: not available ({exc})', file=sys.stderr)
        return 2
    except (CliError, ValueError, FileNotFoundError) as exc:
        print(f'skintrace {verb}: error: {exc}', file=sys.stderr)
        return 2
    try:
        return int(module.run(args) or 0)
    except (CliError, ValueError, FileNotFoundError) as exc:
        print(f'skintrace {verb}: error: {exc}', file=sys.stderr)
        return 2
    except (OSError, OverflowError, MemoryError) as exc:
        # a path, a number or an allocation the checks could not foresee: one line
        print(f'skintrace {verb}: error: {type(exc).__name__}: {exc}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f'skintrace {verb}: interrupted', file=sys.stderr)
        return 130


if __name__ == '__main__':
    sys.exit(main())
