"""The controller node's parameters -> its controller, supervisor and core (pure).

The node hands :func:`configure` a ``declare(names, defaults=None, variant=None)``
callable (its parameter declaration, returning name -> value); everything built from
the values is here, so the node keeps only I/O.
"""

from dataclasses import dataclass, replace

from skintrace_plant.simulator import PlantConfig

from .closed_loop import build, design_model, needs_model
from .controller_core import ControllerCore, CoreConfig
from .controller_params import LADRC_CONTROLLER, LADRC_TUNABLE, LIMITS, PID_TUNABLE, REFERENCE
from .ladrc import Ladrc
from .operating_modes import MODE_PARAMETERS, ModeHook
from .pid import Pid
from .supervision import SupervisionConfig, Supervisor

#: The supervision's parameters (the schema's names; ``alarm_hysteresis_c`` is the
#: config's ``hysteresis_c``).
SUPERVISION = ('valid_min_c', 'valid_max_c', 'stale_periods', 'low_alarm_c', 'high_alarm_c',
               'alarm_hysteresis_c', 'trip_c', 'safe_mode', 'recovery_samples',
               'low_alarm_below_setpoint_k', 'high_alarm_above_setpoint_k', 'stuck_samples',
               'stuck_band_c', 'stuck_power_change_w', 'expected_noise_c', 'sensor_resolution_c')


@dataclass(frozen=True)
class Setup:
    """What the node runs: the core, and what its start-up line says."""

    core: ControllerCore
    variant: str
    tuning: str
    describe: str


def echo_only_refusal(converter_feedback, time_mode):
    """Why a configuration is refused (None: accepted): in real time the commander's echo
    alone is not a safe applied-power source (an answer that comes late leaves the heater
    off, the watchdogs' 0 Hz, while the echo says it heated: the controller winds up)."""
    if time_mode == 'realtime' and converter_feedback == 'commander':
        return ("converter_feedback 'commander' is refused with time_mode 'realtime': the "
                "commander's echo does not show the heater gaps of late answers; use "
                "'converter' or 'auto' (the converter's heating/applied)")
    return None


def configure(declare):
    """Build the :class:`Setup` from the declared parameters; ValueError with the reason."""
    P = LADRC_CONTROLLER
    v = declare(('controller_type', 'tuning', 'plant_preset', 'sample_period_s', 'f_max_hz',
                 'setpoint_c', 'applied_power_timeout_s', 'time_mode', 'converter_feedback',
                 'stale_wall_s'))
    why = echo_only_refusal(v['converter_feedback'], v['time_mode'])
    if why:
        raise ValueError(why)
    kind, tuning, h = v['controller_type'], v['tuning'], v['sample_period_s']
    pc = PlantConfig(preset=v['plant_preset'], sample_period_s=h, f_max_hz=v['f_max_hz'])
    ctl, _ = build(kind, tuning, pc)
    base = ctl.config
    is_ladrc = isinstance(ctl, Ladrc)
    variant = 'ladrc' if is_ladrc else 'pid'   # the schema's variant
    derived = {n: getattr(base, n) for n in P.names(variant)
               if P.spec(n, variant).default is None}
    derived['ramp_limit_w_per_s'] = derived['ramp_limit_w_per_s'] or 0.0
    if is_ladrc:
        structural = declare(('order', 'dead_time_handling', 'delay_samples') + REFERENCE,
                             derived, variant)
        changed = {k: x for k, x in structural.items() if x != getattr(base, k)}
        if changed:
            # a Smith predictor or a model reference on a tuning without a model (a file
            # that gives the structure itself): plant_preset's design model
            model = base.model or (design_model(pc) if needs_model(structural) else None)
            base = replace(base, **changed, model=model)
    tunable = (LADRC_TUNABLE if is_ladrc else PID_TUNABLE) + LIMITS
    vals = declare(tunable, derived, variant)
    if 'ramp_limit_w_per_s' in vals:
        vals['ramp_limit_w_per_s'] = vals['ramp_limit_w_per_s'] or None
    overrides = {k: x for k, x in vals.items() if getattr(base, k) != x}
    cfg = replace(base, **overrides) if overrides else base
    controller = (Ladrc if is_ladrc else Pid)(cfg)
    sup = declare(SUPERVISION)
    sup['hysteresis_c'] = sup.pop('alarm_hysteresis_c')
    supervisor = Supervisor(SupervisionConfig(sample_period_s=h, **sup))
    modes = ModeHook.for_preset(v['plant_preset'], declare(('operating_mode', 'scenario')
                                                           + MODE_PARAMETERS),
                                sup['high_alarm_above_setpoint_k'])
    core = ControllerCore(controller, supervisor, CoreConfig(
        controller_type=kind, converter_feedback=v['converter_feedback'],
        echo_fallback=v['time_mode'] != 'realtime', sample_period_s=h,
        applied_power_timeout_s=v['applied_power_timeout_s'], stale_wall_s=v['stale_wall_s'],
        tunable=tunable), setpoint_c=v['setpoint_c'], modes=modes)
    return Setup(core, variant, tuning, f'{kind} ({cfg.name or tuning}), setpoint '
                 f"{v['setpoint_c']:g} C, {cfg.describe()}")


__all__ = ['Setup', 'configure', 'echo_only_refusal', 'SUPERVISION']
