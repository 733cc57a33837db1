"""In-process closed loop: plant simulator + controller + frequency commander.

:func:`simulate` is the reference the ROS graph is checked against, so its
per-sample order is fixed (k = 0 .. N-1, t_k = k h). The controller runs
inside a :class:`~skintrace_control.supervised_loop.SupervisedLoop` (the same
object the ``ladrc_controller`` node drives), so supervision, safe modes,
trips and bumpless returns act here as in the graph::

    y   = sim.measurement()                    (faults: what the sensor link delivers)
    ans = loop.on_sample(t_k, y, r(t_k))       (a cut link: ans = loop.on_tick(t_k))
    cmd = commander.command(ans.power_w)       ('tripped', 'safe_zero': commander.zero())
    loop.on_applied(t_k, cmd.expected_power_w)
    sim.step(cmd.frequency_hz)

With no fault and a valid measurement this is ``out = controller.update(y,
r)``, ``cmd = commander.command(out.power_w)``,
``controller.set_applied_power(cmd.expected_power_w)``, bit for bit. A sample
the loop does not answer (a cut link before the data counts as stale) gets no
command: the converter's own watchdog holds 0 Hz over it
(``commander.zero()``), as in the graph.

Before sample 0 it calls ``controller.reset(y0, 0.0)`` with ``y0`` the
measurement at k = 0, and ``commander.reset(0.0)`` (heater off). Both
controllers do the same reset by themselves on their first update, so a node
that starts from fresh objects gets the same numbers. Nothing else (no clock,
no global random state) enters.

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
from .ladrc import LADRC_PAPER, TUNINGS, Ladrc, LadrcConfig
from .pid import Pid, PidConfig
from .supervised_loop import SupervisedLoop, Unsupervised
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
             preset=None, faults=(), supervision=None):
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

    Returns
    -------
    Trajectory
    """
    sim = PlantSimulator(plant_config, preset=preset)
    h = plant_config.sample_period_s
    h_ns = int(round(float(h) * 1e9))
    n = int(round(float(duration_s) / h))
    if n < 1:
        raise ValueError(f'duration_s ({duration_s!r}) must be at least one sample period ({h:g} s)')
    sp = _setpoint_function(setpoint_c, setpoint_schedule)
    if supervision is None and faults:
        supervision = 'node'
    if isinstance(supervision, str):
        if supervision != 'node':
            raise ValueError(f"supervision must be a SupervisionConfig, 'node' or None, "
                             f"got {supervision!r}")
        supervision = SupervisionConfig(sample_period_s=h)
    sup = supervision if supervision is not None else Unsupervised()
    inject = (FaultInjector(faults, over_temperature_c=float(sup.trip_c) + 5.0)
              if faults else None)
    loop = SupervisedLoop(controller, sup, setpoint_c=sp(0.0), applied_power_timeout_s=0.0)
    cols = {c: np.zeros(n) for c in COLUMNS}
    lim = np.zeros(n, dtype=bool)
    clim = np.zeros(n, dtype=bool)
    modes = np.empty(n, dtype=object)
    delivered = np.ones(n, dtype=bool)
    states = []
    nan = math.nan
    controller.reset(sim.measurement(), 0.0)
    commander.reset(0.0)
    for k in range(n):
        t = sim.time_s
        stamp = k * h_ns
        true = sim.true_temperature_c()
        y = sim.measurement()
        r = sp(t)
        ok, seen = inject.sensor(t, y) if inject is not None else (True, y)
        if ok:
            ans = loop.on_sample(stamp, seen, setpoint_c=r)[0]
        else:
            loop.setpoint_c = r
            ans = loop.on_tick(stamp)
        if ans is None:
            cmd = commander.zero()          # no command for this sample: the converter's 0 Hz
        elif ans.mode in ('tripped', 'safe_zero'):
            cmd = commander.zero()          # as the commander node: off at once, no slew
        else:
            cmd = commander.command(ans.power_w)
        if ans is not None:
            loop.on_applied(ans.stamp_ns, cmd.expected_power_w)
        rec = sim.step(cmd.frequency_hz)
        out = ans.output if ans is not None else None
        cols['time_s'][k] = t
        cols['measured_c'][k] = seen
        cols['true_c'][k] = true
        cols['setpoint_c'][k] = r
        cols['power_request_w'][k] = ans.power_w if ans is not None else nan
        cols['applied_power_w'][k] = cmd.expected_power_w
        cols['frequency_hz'][k] = cmd.frequency_hz
        cols['flow_velocity_m_s'][k] = rec.flow_velocity_m_s
        if out is not None:
            cols['unlimited_power_w'][k] = out.unlimited_power_w
            cols['proportional_term_w'][k] = out.proportional_term_w
            cols['integral_term_w'][k] = out.integral_term_w
            cols['derivative_term_w'][k] = out.derivative_term_w
            cols['disturbance_term_w'][k] = out.disturbance_term_w
            cols['total_disturbance'][k] = out.total_disturbance
            cols['predicted_c'][k] = out.predicted_c
            lim[k] = out.limited
            states.append(out.observer_states)
        else:
            for c in ('unlimited_power_w', 'proportional_term_w', 'integral_term_w',
                      'derivative_term_w', 'disturbance_term_w', 'total_disturbance',
                      'predicted_c'):
                cols[c][k] = nan
            lim[k] = True
            states.append(None)
        clim[k] = cmd.limited
        modes[k] = loop.mode
        delivered[k] = ok
    width = max((len(s) for s in states if s is not None), default=0)
    obs = np.array([s if s is not None else [nan] * width for s in states],
                   dtype=float).reshape(n, width)
    cols.pop('limited')
    cols.pop('command_limited')
    meta = {
        'plant': {k: getattr(plant_config, k) for k in plant_config.__dataclass_fields__},
        'controller': controller.config.describe(),
        'commander': {'inverse': commander.inverse,
                      'slew_rate_hz_per_s': commander.slew_rate_hz_per_s,
                      'f_max_hz': commander.f_max_hz},
        'setpoint_c': float(setpoint_c),
        'duration_s': n * h,
        'supervision': supervision.describe() if supervision is not None else None,
        'faults': [f.describe() for f in inject.faults] if inject is not None else [],
    }
    return Trajectory(limited=lim, command_limited=clim, observer_states=obs, meta=meta,
                      mode=modes, delivered=delivered, mode_changes=list(loop.mode_changes),
                      trips=loop.trips, events=loop.take_events(), **cols)


def design_model(plant_config, preset=None):
    """The model a controller is designed on: the preset's *nominal* flow, at h."""
    p = preset if preset is not None else get_preset(plant_config.preset)
    return p.discrete_model(p.nominal_velocity_m_s, plant_config.sample_period_s)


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


__all__ = ['Trajectory', 'simulate', 'build', 'design_model', 'CONTROLLERS', 'COLUMNS']
