"""The flag checks every verb passes before it does anything (no graph, no file written).

:func:`validate` runs after argparse: every floating-point flag finite, then the
verb's own rules (ranges, path kinds, conflicting values, the memory the run
will need against the machine's). A broken rule is a ValueError with one line
naming the flag, which :func:`skintrace_bringup.cli.main` prints with exit code
2. Pure (no rclpy): the fuzz test drives it with random flags.
"""

import math
import os

#: Bytes held per simulated sample by an in-process run (the trajectory's arrays and
#: the loop's records, generously): the memory estimate of simulate and report.
BYTES_PER_SAMPLE = 512
#: Share of the machine's available memory a run may plan to use.
MEMORY_SHARE = 0.5


def _flag(dest):
    return '--' + dest.replace('_', '-')


def _n(v):
    return str(v) if isinstance(v, int) else f'{v:g}'


def finite_floats(parser, args):
    """Every float-typed option (and positional) of ``parser`` that was given is finite."""
    for action in parser._actions:  # noqa: SLF001 - argparse keeps them there
        if action.type is not float:
            continue
        value = getattr(args, action.dest, None)
        values = value if isinstance(value, list) else [value]
        for v in values:
            if isinstance(v, float) and not math.isfinite(v):
                name = action.option_strings[-1] if action.option_strings else action.dest
                raise ValueError(f'{name} must be a finite number, got {v}')


def positive(args, dest, allow_zero=False, upper=None):
    """``args.dest`` (when given) > 0 (>= 0 with ``allow_zero``), and <= ``upper``."""
    v = getattr(args, dest, None)
    if v is None:
        return
    if (v < 0) if allow_zero else (v <= 0):
        raise ValueError(f'{_flag(dest)} must be {">= 0" if allow_zero else "> 0"}, got {_n(v)}')
    if upper is not None and v > upper:
        raise ValueError(f'{_flag(dest)} must be at most {_n(upper)}, got {_n(v)}')


def as_parameter(args, dest, spec):
    """``args.dest`` (when given) is a value the node parameter ``spec`` (a
    :class:`~skintrace_infra.params.ParamSpec`) accepts: a flag that sets a node's
    parameter takes the range the schema declares, the same in process as in a graph."""
    v = getattr(args, dest, None)
    if v is None:
        return
    reason = spec.check(v)
    if reason:
        raise ValueError(f'{_flag(dest)} {reason}')


def within(args, dest, lo, hi):
    v = getattr(args, dest, None)
    if v is not None and not lo <= v <= hi:
        raise ValueError(f'{_flag(dest)} must lie in [{_n(lo)}, {_n(hi)}], got {_n(v)}')


def output_dir(path, flag):
    """``path`` can be (or become) a directory: it is not an existing file."""
    if path is None:
        return
    if os.path.exists(path) and not os.path.isdir(path):
        raise ValueError(f'{flag} {path}: exists and is not a directory')
    parent = _existing_parent(path)
    if not os.path.isdir(parent):
        raise ValueError(f'{flag} {path}: {parent} is not a directory')


def output_file(path, flag):
    """``path`` can be written as a file: not a directory, its directory exists."""
    if path is None:
        return
    if os.path.isdir(path):
        raise ValueError(f'{flag} {path}: is a directory, a file name is wanted')
    parent = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(parent):
        raise ValueError(f'{flag} {path}: directory {parent} does not exist')


def scenario(name_or_path, flag):
    """An operating scenario that loads, on a plant that holds at zero flow."""
    import yaml
    from ..scenario_up import check_scenario
    try:
        check_scenario(name_or_path)
    except ValueError as exc:
        text = ' '.join(str(exc).split())
        raise ValueError(text if text.startswith(flag) else f'{flag} {name_or_path}: {text}') \
            from None
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ValueError(f'{flag} {name_or_path}: cannot read it ({why})') from None


def _existing_parent(path):
    p = os.path.dirname(os.path.abspath(path))
    while p and not os.path.exists(p):
        p = os.path.dirname(p)
    return p or os.sep


def available_memory_bytes():
    """MemAvailable of /proc/meminfo [bytes]; None where it cannot be read."""
    try:
        with open('/proc/meminfo', encoding='ascii') as fh:
            for line in fh:
                if line.startswith('MemAvailable:'):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def memory(samples, what, runs=1):
    """Refuse a run of ``samples`` simulated samples (``runs`` of them) whose arrays
    would not fit in :data:`MEMORY_SHARE` of the machine's available memory."""
    memory_bytes(float(samples) * BYTES_PER_SAMPLE * runs, what, f'{float(samples):.3g} samples')


def memory_bytes(need, what, of=''):
    """Refuse a plan of ``need`` bytes beyond :data:`MEMORY_SHARE` of the available memory."""
    have = available_memory_bytes()
    if have is not None and need > MEMORY_SHARE * have:
        raise ValueError(f'{what}: {of + " " if of else ""}need about {need / 2**30:.3g} GiB, '
                         f'more than {MEMORY_SHARE:.0%} of the {have / 2**30:.3g} GiB available')


def _samples(duration_s, h_s):
    return duration_s / h_s if h_s and h_s > 0 else 0.0


# --- the verbs --------------------------------------------------------------------

def _simulate(args):
    from skintrace_control.commander_params import FREQUENCY_COMMANDER
    from skintrace_plant.plant_params import F_MAX_HZ, PIPE_PLANT, SAMPLE_PERIOD_S
    positive(args, 'duration_s')
    as_parameter(args, 'sample_period_s', SAMPLE_PERIOD_S)
    as_parameter(args, 'f_max_hz', F_MAX_HZ)
    as_parameter(args, 'noise_c', PIPE_PLANT['noise_std_c'])
    as_parameter(args, 'slew_hz_per_s', FREQUENCY_COMMANDER['slew_rate_hz_per_s'])
    as_parameter(args, 'seed', PIPE_PLANT['noise_seed'])        # the plant node's noise_seed
    output_file(args.csv, '--csv')
    output_file(args.plot, '--plot')
    memory(_samples(args.duration_s, args.sample_period_s), '--duration-s / --sample-period-s')


def _report(args):
    positive(args, 'duration_s')
    output_dir(args.outdir, 'OUTDIR')
    memory(_samples(args.duration_s, 10.0), '--duration-s', runs=16)


def _identify(args):
    positive(args, 'noise_c', allow_zero=True)
    positive(args, 'k0')
    within(args, 'window', 1, 100000)
    within(args, 'd_max', 0, 1000)
    within(args, 'particles', 1, 100000)
    within(args, 'iterations', 1, 10**7)
    within(args, 'seed', 0, 2**32 - 1)
    positive(args, 'precision', allow_zero=True)
    if args.start is not None:
        within(args, 'start', 0, 10**7)
    output_file(args.out, '--out')
    # the criterion's Toeplitz matrix (and two like it) grows with the square of the
    # samples it runs over: the window, a bounded warm-up and the delays
    n = float(args.window) + 200.0 + float(args.d_max)
    memory_bytes(3 * 8.0 * n * n, '--window', f'a window of {args.window} samples')


def _launch_arg(args, name):
    for item in args.arg or []:
        if isinstance(item, str) and ':=' in item and item.split(':=', 1)[0] == name:
            return item.split(':=', 1)[1]
    return None


def _up(args):
    positive(args, 'duration_s', allow_zero=True)
    positive(args, 'timeout_s')
    positive(args, 'ready_timeout_s')
    positive(args, 'real_time_factor')
    within(args, 'circuits', 1, 64)
    if args.foxglove is not None:
        within(args, 'foxglove', 1, 65535)
    for flag, name in (('duration_s', 'duration_s'), ('mode', 'mode'),
                       ('real_time_factor', 'real_time_factor')):
        given = _launch_arg(args, name)
        if getattr(args, flag, None) is not None and given is not None:
            raise ValueError(f'{_flag(flag)} and --arg {name}:={given} both set the launch '
                             f'argument {name}: give one')
    output_dir(args.record, '--record')
    output_dir(args.log_dir, '--log-dir')
    output_file(args.csv, '--csv')
    if getattr(args, 'scenario', None) is not None:
        scenario(args.scenario, '--scenario')
    duration = args.duration_s
    if duration is None:
        try:
            duration = float(_launch_arg(args, 'duration_s') or 0.0)
        except ValueError:
            raise ValueError('--arg duration_s:= takes a number of seconds') from None
    if args.csv and duration and math.isfinite(duration):
        memory(_samples(duration, 10.0) * (args.circuits or 1), '--duration-s')


def _demo(args):
    positive(args, 'duration_s')
    output_dir(args.out, '--out')
    memory(_samples(args.duration_s, 10.0), '--duration-s')


def _commission(args):
    from skintrace_plant.plant_params import PIPE_PLANT
    as_parameter(args, 'noise_c', PIPE_PLANT['noise_std_c'])   # the plant node's noise_std_c
    positive(args, 'timeout_s')
    as_parameter(args, 'seed', PIPE_PLANT['noise_seed'])
    within(args, 'max_samples', 30, 100000)
    output_dir(args.out, '--out')
    if args.velocity_m_s is not None:
        # the plant decides whether it can model the flow (a zero flow is refused by the
        # plants that cannot model it, not by this flag)
        # (no --plant-model: the paper preset, as commission's settings take it)
        from skintrace_plant.simulator import PlantConfig
        plant = args.plant_model or 'paper'
        try:
            PlantConfig(preset=plant, flow_velocity_m_s=args.velocity_m_s)
        except ValueError as exc:
            raise ValueError(f'--velocity-m-s {_n(args.velocity_m_s)}: the plant '
                             f'{plant!r} refuses it ({exc})') from None


def _em(args):
    output_file(args.plot, '--plot')


def _param(args):
    positive(args, 'timeout_s', upper=3600.0)
    output_file(args.out, '--out')


def _bag(args):
    if args.action == 'export':
        if args.csv.lower().endswith('.csv'):
            output_file(args.csv, '--csv')
        else:
            output_dir(args.csv, '--csv')
    elif args.action == 'plot':
        output_file(args.out, 'OUT.png')
    elif args.action == 'repair':
        output_dir(args.out, 'OUT_DIR')


def _reset_trip(args):
    positive(args, 'timeout_s', upper=3600.0)


#: verb -> its rules (after the finite check every verb gets).
VERB_CHECKS = {
    'simulate': _simulate, 'report': _report, 'identify': _identify, 'up': _up, 'demo': _demo,
    'commission': _commission, 'em': _em, 'param': _param, 'bag': _bag,
    'reset-trip': _reset_trip,
}
#: Verbs whose models check every number themselves, naming the quantity (frequency_hz
#: must be > 0 ...): em, thermal and design compute one result and start nothing.
MODEL_CHECKED = ('em', 'thermal', 'design')


def validate(verb, parser, args):
    """Raise ValueError (one line) when a flag of ``verb`` is not acceptable."""
    if verb not in MODEL_CHECKED:
        finite_floats(parser, args)
    check = VERB_CHECKS.get(verb)
    if check is not None:
        check(args)
