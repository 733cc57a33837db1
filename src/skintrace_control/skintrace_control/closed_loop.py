"""In-process closed loop: plant simulator + controller + frequency commander.

:func:`simulate` is the reference the ROS graph is checked against, so its
per-sample order is fixed (k = 0 .. N-1, t_k = k h). The controller runs inside a
:class:`~skintrace_control.controller_core.ControllerCore` fed the same events the
``ladrc_controller`` node feeds it (the commander matched both ways, its echo the
applied power), so the start, supervision, safe modes, trips and bumpless returns act
here as in the graph::

    y    = sim.measurement()                     (faults: what the sensor link delivers)
    acts = core.handle(Sample(t_k, y))           (a cut link: core.handle(SimTick(t_k)))
    cmd  = commander.command(power.power_w)      ('tripped', 'safe_zero': commander.zero())
    core.handle(CommanderEcho(t_k, cmd.expected_power_w))
    sim.step(cmd.frequency_hz)

The first valid sample starts the controller (``reset(y0, 0.0)``, the converter at
0 W), as the node's first start does; with no fault and a valid measurement each
sample is then ``out = controller.update(y, r)``, ``cmd =
commander.command(out.power_w)``, ``controller.set_applied_power(cmd.expected_power_w)``,
bit for bit. A sample the loop does not answer (a cut link before the data counts as
stale) gets no command: the converter's own watchdog holds 0 Hz over it
(``commander.zero()``), as in the graph. ``commander.reset(0.0)`` (heater off) comes
before sample 0. Nothing else (no clock, no global random state) enters.

:func:`build` is the one factory for (controller, commander) used by the
``simulate`` and ``report`` verbs and by the ROS nodes.
"""

from dataclasses import dataclass, field
import csv
import math

import numpy as np

from skintrace_plant.presets import get_preset
from skintrace_plant.simulator import PlantConfig, PlantSimulator

from skintrace_plant.faults import FaultInjector

from . import metrics as _metrics
from .commander import FrequencyCommander
from .operating_modes import ModeHook
from .ladrc import LADRC_PAPER, TUNINGS, Ladrc, LadrcConfig
from .pid import Pid, PidConfig
from .controller_core import (CommanderEcho, ControllerCore, CoreConfig, LinkCounts,
                              ParameterChange, PublishPower, Sample, SimTick)
from .supervised_loop import Unsupervised
from .supervision import SupervisionConfig
from .tuning import simc_pid

CONTROLLERS = ('ladrc', 'ladrc-paper', 'pid')

#: Per-sample arrays of a Trajectory, in CSV column order.
COLUMNS = ('time_s', 'measured_c', 'true_c', 'setpoint_c', 'power_request_w',
           'applied_power_w', 'frequency_hz', 'unlimited_power_w', 'limited',
           'command_limited', 'proportional_term_w', 'integral_term_w', 'derivative_term_w',
           'disturbance_term_w', 'total_disturbance', 'predicted_c', 'flow_velocity_m_s')


@dataclass
class Trajectory:
    """One closed-loop run; every per-sample field is a numpy array of length N.

    ``observer_states`` is (N, n) (n = 0 for the PID). ``meta`` holds the
    plant, controller and commander settings. ``mode`` (N strings) is the
    loop's mode after each sample, ``delivered`` (N bools) whether the sample
    reached the controller; ``mode_changes`` the loop's list of
    ``{'t_s', 'mode', 'reason'}``, ``trips`` the number of trips and
    ``events`` the loop's log lines (:class:`~skintrace_control.supervised_loop.LoopEvent`).
    """

    time_s: np.ndarray
    measured_c: np.ndarray
    true_c: np.ndarray
    setpoint_c: np.ndarray
    power_request_w: np.ndarray
    applied_power_w: np.ndarray
    frequency_hz: np.ndarray
    unlimited_power_w: np.ndarray
    limited: np.ndarray
    command_limited: np.ndarray
    proportional_term_w: np.ndarray
    integral_term_w: np.ndarray
    derivative_term_w: np.ndarray
    disturbance_term_w: np.ndarray
    total_disturbance: np.ndarray
    predicted_c: np.ndarray
    flow_velocity_m_s: np.ndarray
    observer_states: np.ndarray
    meta: dict = field(default_factory=dict)
    mode: np.ndarray = None
    delivered: np.ndarray = None
    mode_changes: list = field(default_factory=list)
    trips: int = 0
    events: list = field(default_factory=list)
    limiter: dict = None
    #: operating modes: per-sample 'operating_mode', 'coldest_c', 'no_touch_time_s', 'ready'
    operating: dict = None
    #: a spatial plant's temperatures along the line, (N, segments) [degC]
    line_temperatures_c: np.ndarray = None

    def __len__(self):
        return int(self.time_s.size)

    def metrics(self, window_s=200.0):
        """:func:`skintrace_control.metrics.step_metrics` of the true temperature.

        The step runs from the first true temperature to the first setpoint;
        with a setpoint schedule only the first segment is a clean step, and
        the IAE/ITAE use the scheduled setpoint at every sample.
        """
        r0 = float(self.setpoint_c[0])
        out = _metrics.step_metrics(self.time_s, self.true_c, r0,
                                    power_w=self.applied_power_w,
                                    frequency_hz=self.frequency_hz, window_s=window_s)
        out['iae'] = _metrics.iae(self.time_s, self.true_c, self.setpoint_c)
        out['itae'] = _metrics.itae(self.time_s, self.true_c, self.setpoint_c)
        out['saturated_samples'] = int(np.count_nonzero(self.limited | self.command_limited))
        return out

    def to_csv(self, path):
        """Write the per-sample columns (and the observer states) to ``path``."""
        n_obs = self.observer_states.shape[1] if self.observer_states.ndim == 2 else 0
        header = list(COLUMNS) + [f'z{i + 1}' for i in range(n_obs)]
        with open(path, 'w', newline='', encoding='utf-8') as fh:
            w = csv.writer(fh)
            w.writerow(header)
            for k in range(len(self)):
                row = [repr(float(getattr(self, c)[k])) if c not in ('limited', 'command_limited')
                       else int(getattr(self, c)[k]) for c in COLUMNS]
                row += [repr(float(v)) for v in (self.observer_states[k] if n_obs else ())]
                w.writerow(row)


def _setpoint_function(setpoint_c, schedule):
    r0 = float(setpoint_c)
    if not math.isfinite(r0):
        raise ValueError(f'setpoint_c must be finite, got {setpoint_c!r}')
    if schedule is None:
        return lambda t: r0
    if callable(schedule):
        return lambda t: float(schedule(t))
    steps = []
    for item in schedule:
        if len(item) != 2:
            raise ValueError(f'setpoint_schedule entries are (time_s, setpoint_c), got {item!r}')
        steps.append((float(item[0]), float(item[1])))
    steps.sort()

    def fn(t):
        r = r0
        for ts, value in steps:
            if t + 1e-9 >= ts:
                r = value
        return r
    return fn


def simulate(plant_config, controller, commander, setpoint_c, duration_s, setpoint_schedule=None,
             preset=None, faults=(), supervision=None, operating=None, mode_schedule=(),
             sensors=('outlet',), limiter=None):
    """Run the closed loop for ``duration_s`` seconds (N = round(duration_s / h) samples).

    Parameters
    ----------
    plant_config : PlantConfig
    controller : Ladrc or Pid
    commander : FrequencyCommander
    setpoint_c : float
        Setpoint from t = 0 [degC].
    duration_s : float > 0
    setpoint_schedule : sequence of (time_s, setpoint_c), or callable t -> setpoint, optional
        Setpoint changes, applied at the first sample with ``t_k >= time_s``.
    preset : PlantPreset, optional
        Preset object for the simulator (instead of ``plant_config.preset``).
    faults : sequence of Fault or 'KIND@START_S[:DURATION_S]' strings, optional
        Sensor and link faults (:mod:`skintrace_plant.faults`); an
        ``over_temperature`` fault reads 5 K above the trip limit.
    supervision : SupervisionConfig or 'node', optional
        The loop's supervision, as the ``ladrc_controller`` node has it
        ('node': ``SupervisionConfig(sample_period_s=h)``, the node's
        defaults). None (the default, unless faults are given): the bare
        control loop without supervision (no alarms, no trip, every
        measurement used), as the tuning searches, identification and the
        paper's figures study it.
    limiter : LimiterConfig, optional
        Run the independent temperature limiter on the converter's enable
        (:mod:`skintrace_control.limiter_wiring`); its trips join
        ``mode_changes`` and ``Trajectory.limiter`` holds its summary. None:
        no limiter (the protection faults then have no effect).
    operating : OperatingModes, optional
        Operating modes (:mod:`skintrace_control.operating_modes`): each sample
        the loop tracks the mode's setpoint on the coldest of ``sensors``, with
        the mode's alarm limits; ``Trajectory.operating`` has the per-sample
        mode, coldest sensed point, no-touch time and readiness.
    mode_schedule : sequence of (time_s, mode)
        Mode switches, applied at the first sample with ``t_k >= time_s``.
    sensors : sequence of str
        Sensed points of a spatial plant (``outlet``, ``midpoint``, ``inlet``,
        ``coldest`` or metres from the inlet); the outlet is the measurement
        (noise, faults), the others read the line as it is.

    Returns
    -------
    Trajectory
    """
    sim = PlantSimulator(plant_config, preset=preset)
    others = [s for s in sensors if s != 'outlet'] if sim.line is not None else []
    h = plant_config.sample_period_s
    h_ns = int(round(float(h) * 1e9))
    n = int(round(float(duration_s) / h))
    op_cols = _operating_columns(n_samples(duration_s, plant_config)) \
        if operating is not None else None
    profile = [] if sim.line is not None else None
    hook = ModeHook(operating, mode_schedule) if operating is not None else None
    if n < 1:
        raise ValueError(f'duration_s ({duration_s!r}) must be at least one sample period ({h:g} s)')
    sp = _setpoint_function(setpoint_c, setpoint_schedule)
    supervision = _resolve_supervision(supervision, faults, h)
    sup = supervision if supervision is not None else Unsupervised()
    inject = (FaultInjector(faults, over_temperature_c=float(sup.trip_c) + 5.0)
              if faults else None)
    core = _driven_core(controller, sup, h, sp(0.0))
    loop = core.loop
    guard = None
    if limiter is not None:
        from .limiter_wiring import LimiterWiring
        guard = LimiterWiring(sim, limiter, getattr(sup, 'trip_c', None), inject)
    rec_cols = _run_samples(n, h_ns, sim, core, commander, guard, inject, sp, hook,
                            others, op_cols, profile)
    cols, lim, clim, obs = rec_cols.finish()
    meta = _describe_run(plant_config, controller, commander, setpoint_c, n * h, supervision,
                         inject, operating, sim)
    changes = list(loop.mode_changes)
    if guard is not None:
        changes = sorted(changes + guard.mode_changes(), key=lambda c: c['t_s'])
        meta['limiter'] = limiter.describe()
    return Trajectory(limited=lim, command_limited=clim, observer_states=obs, meta=meta,
                      mode=rec_cols.modes, delivered=rec_cols.delivered, mode_changes=changes,
                      trips=loop.trips, events=loop.take_events(),
                      operating=op_cols,
                      line_temperatures_c=np.array(profile) if profile is not None else None,
                      limiter=guard.summary(core) if guard is not None else None, **cols)


def _run_samples(n, h_ns, sim, core, commander, guard, inject, sp, hook, others, op_cols,
                 profile):
    """The sample loop: ``n`` samples of plant, faults, modes, core, commander and
    limiter; returns the filled :class:`_Columns`."""
    loop = core.loop
    rec_cols = _Columns(n)
    commander.reset(0.0)
    for k in range(n):
        t = sim.time_s
        stamp = k * h_ns
        true = sim.true_temperature_c()
        y = sim.measurement()
        r = sp(t)
        ok, seen = inject.sensor(t, y) if inject is not None else (True, y)
        if hook is not None:
            hook.on_flow(sim.flow_velocity_m_s)
            seen = hook.before_sample(t, [seen] + [sim.line.sensor_c(s) for s in others], r,
                                      loop)
            r = _record_operating(op_cols, k, hook.targets)
        if profile is not None:
            profile.append(sim.line.temperatures_c.copy())
        if ok:
            acts = core.handle(Sample(stamp, seen, setpoint_c=r))
        else:
            core.handle(ParameterChange({'setpoint_c': r}))
            acts = core.handle(SimTick(stamp))
        ans = next((a for a in acts if isinstance(a, PublishPower)), None)
        cmd, f, p = _converter_command(sim, commander, guard, ans, stamp, true)
        if ans is not None:
            core.handle(CommanderEcho(ans.stamp_ns, p))
        rec = sim.step(f)
        if guard is not None:
            guard.after_step(stamp, f, rec)
            # the limiter's state of t_k reaches the controller after its answer to t_k,
            # as limiter/state does in the graph: seen, never acted on
            seen_state = guard.observed()
            if seen_state is not None:
                core.handle(seen_state)
        rec_cols.record(k, t, seen, true, r, ans, cmd, f, p, rec, loop.mode, ok)
    return rec_cols


def _operating_columns(n):
    """Empty per-sample operating-mode columns for ``n`` samples."""
    return {'operating_mode': np.empty(n, dtype=object),
            'coldest_c': np.zeros(n),
            'no_touch_time_s': np.zeros(n),
            'ready': np.zeros(n, dtype=bool)}


def _record_operating(op_cols, k, tg):
    """Store the mode hook's targets of sample ``k``; returns the mode's setpoint [degC]."""
    op_cols['operating_mode'][k] = tg.mode
    op_cols['coldest_c'][k] = tg.control_c
    op_cols['no_touch_time_s'][k] = (math.nan if tg.no_touch_time_s is None
                                     else tg.no_touch_time_s)
    op_cols['ready'][k] = tg.ready
    return tg.setpoint_c


def _resolve_supervision(supervision, faults, h):
    """The run's SupervisionConfig (or None): faults imply the node's supervision."""
    if supervision is None and faults:
        supervision = 'node'
    if isinstance(supervision, str):
        if supervision != 'node':
            raise ValueError(f"supervision must be a SupervisionConfig, 'node' or None, "
                             f"got {supervision!r}")
        supervision = SupervisionConfig(sample_period_s=h)
    return supervision


def _driven_core(controller, sup, h, setpoint_c):
    """The controller's core, driven as the ladrc_controller node drives it: the commander
    matched both ways and its echo the applied power (in-process nothing is late)."""
    core = ControllerCore(controller, sup, CoreConfig(
        controller_type='pid' if isinstance(controller, Pid) else 'ladrc',
        converter_feedback='commander', sample_period_s=h, applied_power_timeout_s=0.0,
        publish_state=False),
        setpoint_c=setpoint_c)
    core.handle(LinkCounts(power_subscribers=1, converter_publishers=0, echo_publishers=1))
    return core


def _converter_command(sim, commander, guard, ans, stamp_ns, true_c):
    """The commander's answer to the core's power request ``ans`` (None: no request), then
    the limiter's enable; returns (command, frequency [Hz], applied power [W])."""
    if ans is None:
        cmd = commander.zero()          # no command for this sample: the converter's 0 Hz
    elif ans.mode in ('tripped', 'safe_zero'):
        cmd = commander.zero()          # as the commander node: off at once, no slew
    else:
        cmd = commander.command(ans.power_w)
    f, p = cmd.frequency_hz, cmd.expected_power_w
    if guard is not None:            # the limiter's enable (and the protection faults)
        f = guard.before_step(stamp_ns, true_c, guard.command(stamp_ns, cmd.frequency_hz))
        if f != cmd.frequency_hz:
            p = float(sim.nonlinearity.power_w(sim.nonlinearity.clip_frequency_hz(f)[0]))
    return cmd, f, p


_OUTPUT_TERMS = ('unlimited_power_w', 'proportional_term_w', 'integral_term_w',
                 'derivative_term_w', 'disturbance_term_w', 'total_disturbance', 'predicted_c')


class _Columns:
    """The per-sample columns of a run of ``n`` samples, filled sample by sample."""

    def __init__(self, n):
        self.n = n
        self.cols = {c: np.zeros(n) for c in COLUMNS}
        self.lim = np.zeros(n, dtype=bool)
        self.clim = np.zeros(n, dtype=bool)
        self.modes = np.empty(n, dtype=object)
        self.delivered = np.ones(n, dtype=bool)
        self.states = []

    def record(self, k, t, seen, true, r, ans, cmd, f, p, rec, mode, ok):
        cols = self.cols
        nan = math.nan
        out = ans.output if ans is not None else None
        cols['time_s'][k] = t
        cols['measured_c'][k] = seen
        cols['true_c'][k] = true
        cols['setpoint_c'][k] = r
        cols['power_request_w'][k] = ans.power_w if ans is not None else nan
        cols['applied_power_w'][k] = p
        cols['frequency_hz'][k] = f
        cols['flow_velocity_m_s'][k] = rec.flow_velocity_m_s
        if out is not None:
            for c in _OUTPUT_TERMS:
                cols[c][k] = getattr(out, c)
            self.lim[k] = out.limited
            self.states.append(out.observer_states)
        else:
            for c in _OUTPUT_TERMS:
                cols[c][k] = nan
            self.lim[k] = True
            self.states.append(None)
        self.clim[k] = cmd.limited
        self.modes[k] = mode
        self.delivered[k] = ok

    def finish(self):
        """(columns without the flags, limited, command_limited, observer states)."""
        nan = math.nan
        states = self.states
        width = max((len(s) for s in states if s is not None), default=0)
        obs = np.array([s if s is not None else [nan] * width for s in states],
                       dtype=float).reshape(self.n, width)
        cols = dict(self.cols)
        cols.pop('limited')
        cols.pop('command_limited')
        return cols, self.lim, self.clim, obs


def _describe_run(plant_config, controller, commander, setpoint_c, duration_s, supervision,
                  inject, operating, sim):
    """The run's metadata (``Trajectory.meta``)."""
    meta = {
        'plant': {k: getattr(plant_config, k) for k in plant_config.__dataclass_fields__},
        'controller': controller.config.describe(),
        'commander': {'inverse': commander.inverse,
                      'slew_rate_hz_per_s': commander.slew_rate_hz_per_s,
                      'f_max_hz': commander.f_max_hz},
        'setpoint_c': float(setpoint_c),
        'duration_s': duration_s,
        'supervision': supervision.describe() if supervision is not None else None,
        'faults': [f.describe() for f in inject.faults] if inject is not None else [],
    }
    if operating is not None:
        meta['operating_modes'] = operating.config.describe()
    if sim.line is not None:
        meta['line'] = {'positions_m': sim.line.positions_m.tolist(),
                        'energy_balance_error_pct': sim.line.energy_balance_error_pct(),
                        'heating_j': sim.line.heating_j, 'lost_j': sim.line.lost_j,
                        'carried_out_j': sim.line.carried_out_j}
    return meta


def n_samples(duration_s, plant_config):
    """Samples of a run of ``duration_s`` [s] at the config's period."""
    return int(round(float(duration_s) / plant_config.sample_period_s))


def design_model(plant_config, preset=None):
    """The model a controller is designed on: the preset's *nominal* flow, at h."""
    p = preset if preset is not None else get_preset(plant_config.preset)
    return p.discrete_model(p.nominal_velocity_m_s, plant_config.sample_period_s)


def needs_model(structure):
    """Whether LADRC settings ``structure`` (a mapping with ``dead_time_handling`` and
    ``reference_tau1_s``, either may be missing) need a design model: a Smith predictor
    or the model reference."""
    return (structure.get('dead_time_handling') == 'smith'
            or float(structure.get('reference_tau1_s') or 0.0) > 0.0)


def build(controller='ladrc', tuning='robust', plant_config=None, inverse='model',
          slew_rate_hz_per_s=None, dead_time_handling=None, model=None, preset=None):
    """The (controller, commander) pair for a plant.

    Parameters
    ----------
    controller : {'ladrc', 'ladrc-paper', 'pid'}
        'ladrc' uses the named tuning on the design model; 'ladrc-paper' is
        :data:`~skintrace_control.ladrc.LADRC_PAPER` as printed; 'pid' is the
        SIMC PI(D) tuned once on the design model (``tuning`` is ignored).
    tuning : {'robust', 'fast'}
        LADRC tuning (see :mod:`skintrace_control.ladrc`).
    plant_config : PlantConfig, optional
        Gives the preset, h and f_max (default ``PlantConfig()``).
    inverse : {'model', 'paper_printed'}
        Commander inverse.
    slew_rate_hz_per_s : float or None
        Commander slew limit (None: no soft start, the paper scenario).
    dead_time_handling : str, optional
        Override the tuning's dead-time handling ('none', 'delayed_input', 'smith').
    model : DiscreteFOPDT, optional
        Design model; default :func:`design_model` (nominal flow, never the
        simulated flow: one tuning for all flows).
    preset : PlantPreset, optional
        Preset object instead of ``plant_config.preset``.
    """
    pc = plant_config if plant_config is not None else PlantConfig()
    p = preset if preset is not None else get_preset(pc.preset)
    nl = p.nonlinearity(pc.f_max_hz)
    m = model if model is not None else design_model(pc, p)
    # the reachable power range of this plant's converter (0 and k0 f_max^2 for the paper's)
    limits = dict(power_min_w=float(nl.power_w(0.0)), power_max_w=float(nl.max_power_w))
    if controller == 'ladrc':
        if tuning not in TUNINGS:
            raise ValueError(f'tuning must be one of {", ".join(TUNINGS)}, got {tuning!r}')
        cfg = TUNINGS[tuning](m, dead_time_handling=dead_time_handling, **limits)
        ctl = Ladrc(cfg)
    elif controller == 'ladrc-paper':
        over = dict(limits, sample_period_s=pc.sample_period_s)
        if dead_time_handling is not None:
            over.update(dead_time_handling=dead_time_handling, delay_samples=int(m.d), model=m)
        cfg = LadrcConfig(**{**{f: getattr(LADRC_PAPER, f) for f in LADRC_PAPER.__dataclass_fields__},
                             **over})
        ctl = Ladrc(cfg)
    elif controller == 'pid':
        base = simc_pid(m)
        ctl = Pid(PidConfig(**{**{f: getattr(base, f) for f in ('kp', 'ki', 'kd', 'sample_period_s',
                                                                 'back_calculation_gain',
                                                                 'derivative_filter_n', 'name')},
                               **limits}))
    else:
        raise ValueError(f'controller must be one of {", ".join(CONTROLLERS)}, got {controller!r}')
    cmd = FrequencyCommander(nl, slew_rate_hz_per_s, pc.sample_period_s, inverse=inverse)
    return ctl, cmd


__all__ = ['Trajectory', 'simulate', 'build', 'design_model', 'needs_model', 'CONTROLLERS',
           'COLUMNS']
