"""``./skintrace up --scenario FILE|NAME``: an operating scenario through the ROS graph.

The scenario (a YAML path, or a name in config/scenarios/;
:mod:`skintrace_control.operating_scenario`) reaches the nodes as
config/pipeline.yaml brings it: ``pipe_plant`` gets ``scenario`` (its flow
profile on /pipe/flow and its initial temperature), ``preset`` (the
scenario's plant) and ``sample_period_s``; ``ladrc_controller`` gets
``scenario`` (its operating modes, their switch times and settings),
``plant_preset``, ``sample_period_s`` and ``setpoint_c``;
``frequency_commander`` gets ``plant_preset`` and ``sample_period_s``; the
plant runs the scenario's ``duration_s`` unless ``--duration-s`` or ``--arg
duration_s:=`` says otherwise. These values replace the parameter file's,
in every circuit, as ``simulate --scenario`` takes the plant from the
scenario. The parameter file is config/pipeline.yaml in paper.launch.yaml
unless ``--arg config:=FILE`` names another (the rest of its settings, e.g.
the paper plant's input disturbance in config/paper.yaml, would apply too).
The graph's controller acts on /pipe/temperature (the outlet): a scenario's
other ``sensors`` are the in-process loop's (``simulate``) only.

A scenario needs a plant that holds at zero flow (``supports_zero_flow``,
e.g. ``pipeline``): :func:`check_scenario` refuses any other with one line
before any node starts (``skintrace_bringup.cli.checks``). The summary gains
the scenario's keys as ``simulate --scenario`` names them, from the
controller's ControllerState of circuit 1 (:func:`scenario_keys`).
"""

import math
import os

#: The nodes a scenario run needs in the launch description.
NEEDED = ('pipe_plant', 'ladrc_controller')


def add_arguments(parser):
    parser.add_argument('--scenario', metavar='FILE|NAME', default=None,
                        help='an operating scenario (flow profile, operating modes, protection '
                             'temperature): a YAML path or a name in config/scenarios/, e.g. '
                             'shutdown; its plant, sample period, setpoint and duration replace '
                             "the parameter file's (needs a plant that holds at zero flow)")


def check_scenario(name_or_path):
    """The loaded scenario and its absolute path, or ValueError (one line).

    Raises
    ------
    ValueError
        No such scenario, a malformed file, or a plant that cannot model zero
        flow (``supports_zero_flow`` False).
    """
    from skintrace_control.operating_scenario import load_scenario
    from skintrace_plant.flow_profile import resolve_scenario_path
    from skintrace_plant.presets import get_preset
    path = os.path.abspath(resolve_scenario_path(name_or_path))
    scenario = load_scenario(path)
    preset = get_preset(scenario.plant)
    if not getattr(preset, 'supports_zero_flow', False):
        raise ValueError(f'--scenario {name_or_path}: its plant {scenario.plant!r} cannot '
                         "model zero flow; a scenario needs a plant that does (e.g. 'pipeline')")
    return scenario, path


def pipeline_config():
    """The installed config/pipeline.yaml: the parameter file a scenario starts from
    in paper.launch.yaml when ``--arg config:=`` names none."""
    from .launch_file import _share
    return os.path.join(_share('skintrace_bringup'), 'config', 'pipeline.yaml')


def _duration_given(args):
    if getattr(args, 'duration_s', None) is not None:
        return True
    return any(isinstance(a, str) and a.split(':=', 1)[0].strip() == 'duration_s'
               for a in getattr(args, 'arg', None) or [])


def apply_scenario(args, specs):
    """Write the scenario of ``args.scenario`` into the node specs (in place).

    Returns
    -------
    Scenario or None
        None without ``--scenario``.

    Raises
    ------
    ValueError
        A bad scenario (:func:`check_scenario`), or a launch description
        without the plant or the controller.
    """
    if not getattr(args, 'scenario', None):
        return None
    scenario, path = check_scenario(args.scenario)
    execs = {s.executable for s in specs}
    lacking = [n for n in NEEDED if n not in execs]
    if lacking:
        raise ValueError(f'--scenario needs a launch with {" and ".join(NEEDED)}; '
                         f'{args.launch} has no {", ".join(lacking)}')
    h = float(scenario.sample_period_s)
    for spec in specs:
        p = spec.params
        if spec.executable == 'pipe_plant':
            p.update(scenario=path, preset=scenario.plant, sample_period_s=h)
            if not _duration_given(args):
                p['duration_s'] = float(scenario.duration_s)
        elif spec.executable == 'ladrc_controller':
            p.update(scenario=path, plant_preset=scenario.plant, sample_period_s=h,
                     setpoint_c=float(scenario.setpoint_c))
        elif spec.executable == 'frequency_commander':
            p.update(plant_preset=scenario.plant, sample_period_s=h)
    return scenario


def _num(x):
    return float(x) if x is not None and math.isfinite(x) else None


def scenario_keys(scenario, modes):
    """The scenario's summary keys from ControllerState records of one circuit.

    Parameters
    ----------
    scenario : Scenario
    modes : dict
        Stamp [ns] -> (operating_mode, coldest_c [degC], no_touch_time_s [s],
        flow_velocity_m_s [m/s]), as the monitor keeps them.

    Returns
    -------
    dict
        ``scenario``, ``operating_modes`` (the switches: ``t_s``, ``operating_mode``),
        ``coldest_min_c`` (lowest coldest sensed point from the shutdown's start on),
        ``protection_c``, ``margin_k``, ``no_touch_time_s`` (at the first sample with
        zero flow), ``zero_flow_at_s``; None where the run did not get there.
    """
    from skintrace_control.operating_modes import OperatingModeConfig
    defaults = OperatingModeConfig()
    start = scenario.shutdown_start_s()
    zero_t = scenario.zero_flow_s()
    h = scenario.sample_period_s
    switches, last, coldest, ntt = [], None, None, None
    for stamp in sorted(modes):
        mode, cold_c, ntt_s, _ = modes[stamp]
        t = stamp * 1e-9
        if mode != last:
            switches.append({'t_s': t, 'operating_mode': mode})
            last = mode
        if start is not None and t >= start - 1e-9 and math.isfinite(cold_c):
            coldest = cold_c if coldest is None else min(coldest, cold_c)
        if zero_t is not None and ntt is None and abs(t - zero_t) < 0.5 * h:
            ntt = ('never',) if not math.isfinite(ntt_s) else (ntt_s,)
    return {
        'scenario': scenario.name,
        'operating_modes': switches,
        'coldest_min_c': _num(coldest),
        'protection_c': float(scenario.modes.get('protection_c', defaults.protection_c)),
        'margin_k': float(scenario.modes.get('margin_k', defaults.margin_k)),
        'no_touch_time_s': None if ntt is None or ntt[0] == 'never' else float(ntt[0]),
        'zero_flow_at_s': zero_t,
    }


class ScenarioExtension:
    """``up``'s scenario hook (the ``UpExtension`` interface of :mod:`.cli.up`)."""

    def __init__(self):
        self.scenario = None

    def add_arguments(self, parser):
        add_arguments(parser)

    def launch_args(self, args, launch_path, largs):
        if getattr(args, 'scenario', None) and 'config' not in largs \
                and os.path.basename(launch_path) == 'paper.launch.yaml':
            largs['config'] = pipeline_config()

    def configure_specs(self, args, specs, info):
        self.scenario = apply_scenario(args, specs)

    def extra_specs(self, args, info):
        return []

    def attach(self, args, session):
        pass

    def summary(self, args, session):
        if self.scenario is None:
            return {}
        circuits = session.circuits
        modes = circuits[0].get('modes', {}) if circuits else {}
        return scenario_keys(self.scenario, modes)

    def table_rows(self, summary):
        if 'scenario' not in summary:
            return []
        return [('scenario', summary['scenario'], ''),
                ('coldest after shutdown start', summary.get('coldest_min_c'), 'degC'),
                ('protection + margin', summary['protection_c'] + summary['margin_k'], 'degC'),
                ('no-touch time at zero flow', summary.get('no_touch_time_s'), 's')]
