"""What commissioning reads and writes: the bags' arrays, the model file, the
parameter file (written from the parameter schema), the plant's configuration.

The parameter file's controller and commander sections are mapped to parameter
names by the nodes' schemas (:data:`~skintrace_control.controller_params.LADRC_CONTROLLER`,
:data:`~skintrace_control.commander_params.FREQUENCY_COMMANDER`): every schema
parameter the commissioned configuration has as an attribute is written, with
its schema type, and the file is checked against the schema before it is written.
"""

import os

import numpy as np
import yaml

from .cli import CliError


# --- the bags ----------------------------------------------------------------------
def read_samples(bag_dir, measured=False):
    """The verification bag's arrays through the one bag layer
    (:func:`skintrace_bringup.bag.samples.read_bag`).

    Returns dict with ``y`` (measured temperature at t_k), ``f`` and ``p``
    (frequency and power delivered over [t_k, t_k+h)), ``true`` (the plant's
    ground-truth temperature from /pipe/state, NaN where missing), ``flow``,
    ``h`` and ``t``. ``measured``: a field bag (no /pipe/state): ``true`` is all NaN and
    ``flow`` None.
    """
    from .bag.samples import read_bag
    if not os.path.isdir(bag_dir):
        raise CliError(f'no bag at {bag_dir}')
    try:
        bd = read_bag(bag_dir)
    except ValueError as exc:
        raise CliError(f'cannot read the bag {bag_dir}: {exc}') from None
    n = bd.n_samples
    nan = np.full(n, np.nan)
    if bd.true_temperature_c is None and not measured:
        raise CliError(f'the bag {bag_dir} has no plant state (/pipe/state)')
    return {'y': np.asarray(bd.temperature_c, dtype=float),
            'f': np.asarray(bd.frequency_hz, dtype=float),
            'p': nan if bd.power_w is None else np.asarray(bd.power_w, dtype=float),
            'true': nan if bd.true_temperature_c is None else bd.true_temperature_c,
            'flow': bd.flow_velocity_m_s,
            'h': float(bd.sample_period_s), 't': np.asarray(bd.time_s, dtype=float)}


#: Where the identification's power came from (``power_source`` in report.json): the
#: simulated converter's PlantState, or the converter's interval reports (in the field:
#: the drive's measured output power and actual frequency, through converter_bridge).
POWER_FROM_STATE = 'pipe/state'
POWER_FROM_APPLIED = 'heating/applied'


def identification_samples(bag_dir):
    """The experiment's arrays through the one bag layer (:func:`skintrace_bringup.bag.samples.read_bag`):
    y from /pipe/temperature; f and P, the frequency and power delivered over each sample,
    from /pipe/state when the bag has it (the simulated pipe: f is the exciter's command on
    /heating/frequency, which the converter applies unclipped, the exciter staying inside
    [0, f_max]), else from /heating/applied (the field: no PlantState, no ground truth;
    the drive's measured power and its actual frequency, the command where the profile
    gives no actual frequency). The dict's ``power_source`` says which
    (:data:`POWER_FROM_STATE`, :data:`POWER_FROM_APPLIED`)."""
    from .bag.samples import APPLIED_TOPIC, read_bag
    try:
        bd = read_bag(bag_dir, applied_topic=APPLIED_TOPIC)
    except ValueError as exc:
        raise CliError(f'cannot read the experiment bag {bag_dir}: {exc}') from None
    if bd.power_w is not None:
        source, f_in, p_in = POWER_FROM_STATE, bd.frequency_hz, bd.power_w
    elif bd.applied_power_w is not None:
        source, p_in = POWER_FROM_APPLIED, bd.applied_power_w
        f_in = np.where(np.isfinite(bd.applied_frequency_hz), bd.applied_frequency_hz,
                        bd.frequency_hz)
    else:
        raise CliError(f'the experiment bag {bag_dir} has no delivered power (/pipe/state '
                       'or /heating/applied)')
    n = bd.n_samples
    held = bd.held_commands
    if source == POWER_FROM_APPLIED:
        # the field's sample clock (temperature_bridge) runs on after the exciter has
        # ended, until the graph is stopped: the experiment ends at the sample after its
        # last command (whose response it is), and at the last interval the converter
        # reported (its report comes with the next sample)
        last = int(np.flatnonzero(bd.commanded)[-1])
        reported = np.flatnonzero(np.isfinite(np.asarray(p_in, dtype=float)))
        n = min(n, last + 2, int(reported[-1]) + 2 if reported.size else 0)
        # a sample the exciter did not answer (a best-effort sample lost: the field's
        # sample clock does not repeat one, as the lockstep plant does) is not an input
        # never applied: the drive held its reference, and its report says what it
        # delivered, which is what is identified
        held = 0
    if held:
        # the bag layer holds the last command over a sample without one: for the
        # identification that would be an input never applied
        raise CliError(f'the experiment bag {bag_dir} lacks {held} of the '
                       'exciter\'s frequency commands (recorder behind): not identified')
    f = np.append(np.asarray(f_in, dtype=float)[:n], np.nan)[:n]
    p = np.append(np.asarray(p_in, dtype=float)[:n], np.nan)[:n]
    return {'y': np.asarray(bd.temperature_c, dtype=float)[:n], 'f': f, 'p': p,
            'h': float(bd.sample_period_s), 't': np.asarray(bd.time_s, dtype=float)[:n],
            'power_source': source}


# --- the files ----------------------------------------------------------------------
def write_model(path, res, k0, curve, note):
    """The identified model (HammersteinPreset) and its identification as a model file."""
    from skintrace_plant.presets import HammersteinPreset
    pre = HammersteinPreset('commissioned', k0, res.a1, res.b1, res.d,
                            sample_period_s=res.sample_period_s, ambient_c=res.ambient_c,
                            source=f'commissioned: {note}', power_curve=curve)
    doc = {'model': pre.to_dict(), 'identification': res.to_dict()}
    doc['identification']['static_curve'] = note
    atomic_yaml(path, doc)
    return pre


def atomic_yaml(path, doc):
    """Write ``doc`` as YAML to ``path`` (a temporary name, then renamed)."""
    tmp = path + '.tmp'
    with open(tmp, 'w', encoding='utf-8') as fh:
        yaml.safe_dump(doc, fh, sort_keys=False)
    os.replace(tmp, path)


def params_doc(cfg, model_path, setpoint_c, f_max_hz, h, ambient_c=None):
    """The commissioned controller and commander as a ROS 2 parameter file (``model_path``:
    the identified model, a file path or inline (:func:`skintrace_plant.presets.model_inline`);
    ``ambient_c``: the identified rest temperature, for the model reference's fresh start).

    The controller's tuned values come from ``cfg`` (a LadrcConfig) through the
    controller's schema (:meth:`~skintrace_infra.params.NodeSchema.values_of`);
    the rest are what commissioning decides. Both sections are checked by their
    schemas (ValueError on a value the node would refuse)."""
    from skintrace_control.commander_params import FREQUENCY_COMMANDER
    from skintrace_control.controller_params import LADRC_CONTROLLER
    amb = cfg.reference_ambient_c if ambient_c is None else ambient_c
    ctl = LADRC_CONTROLLER.values_of(cfg, 'ladrc')
    ctl.update({
        # no named tuning: the structure and every gain are given, and the Smith
        # predictor and the model reference run on plant_preset's model
        'controller_type': 'ladrc',
        # the converter is the authority on the applied power (restarts from its
        # reports); the observer is told the commander's power whenever the converter
        # applied the command as asked (ConverterLink.observer_power_w), so a static
        # curve error is a plant gain error the ESO absorbs, not a power limit (with
        # the metered power the physical pipe at 0.3 m/s held 73.8 C against 80 C).
        # 'converter', not 'auto': this pipe was identified from its converter's
        # reports, so one exists, and the controller waits for it. With 'auto' a
        # controller that had not yet discovered the converter's heating/applied
        # publisher started on the commander's echo; when the publisher then appeared
        # after the first sample the link dropped and the controller restarted one
        # sample into the step, bypassing the setpoint prefilter (8.05 % overshoot and
        # a 2.56 % dip against 0.71 % / 0.69 % on a slow plant under load)
        'converter_feedback': 'converter',
        'plant_preset': model_path, 'sample_period_s': float(h), 'f_max_hz': float(f_max_hz),
        'setpoint_c': float(setpoint_c),
        'reference_ambient_c': float(amb) if amb is not None else -300.0})
    cmd = {'plant_preset': model_path, 'sample_period_s': float(h),
           'f_max_hz': float(f_max_hz), 'inverse': 'model', 'slew_rate_hz_per_s': 0.0}
    ctl_section = LADRC_CONTROLLER.section(ctl, 'ladrc')
    cmd_section = FREQUENCY_COMMANDER.section(cmd)
    # use_sim_time is ROS's own parameter (no schema entry): the graph runs on /clock
    return {'/**/ladrc_controller': {'ros__parameters': {'use_sim_time': True,
                                                         **ctl_section['ros__parameters']}},
            '/**/frequency_commander': {'ros__parameters': {'use_sim_time': True,
                                                            **cmd_section['ros__parameters']}}}


def plant_params(args, h, f_max_hz, extra=None):
    """The simulated pipe's parameters from the settings (``plant_model``,
    ``velocity_m_s``, ``disturbance``, ``noise_c``, ``seed``); returns (params, velocity [m/s])."""
    from skintrace_plant.presets import get_preset
    preset = args.plant_model
    if preset.endswith(('.yaml', '.yml')):
        preset = os.path.abspath(preset)
    pre = get_preset(preset)
    v = args.velocity_m_s if args.velocity_m_s is not None else pre.nominal_velocity_m_s
    p = {'preset': preset, 'sample_period_s': h, 'flow_velocity_m_s': float(v),
         'disturbance': args.disturbance,
         'noise_std_c': float(args.noise_c if args.noise_c is not None else 0.0),
         'noise_seed': int(args.seed), 'f_max_hz': f_max_hz, 'mode': 'lockstep',
         'command_timeout_s': 5.0, 'republish_period_s': 0.5}
    p.update(extra or {})
    return p, float(v)
