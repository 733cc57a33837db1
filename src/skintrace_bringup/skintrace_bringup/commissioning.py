"""Commissioning as stages: experiment, identify, tune, verify, report.

Each stage takes the one record of the run, a :class:`Commissioning` (the
:class:`CommissionSettings` and what the stages before it found), and adds its
own typed result to it:

1. :func:`experiment` (:class:`ExperimentResult`): ``commission.launch.yaml``
   through a graph session: the plant (the stand-in for the pipe), the
   ``exciter`` in the controller's place, the recorder; the bag's arrays.
2. :func:`identify` (:class:`IdentificationResult`): the static curve and the
   linear part (a1, b1, d) from the experiment's bag.
3. :func:`tune` (:class:`TuningResult`): the LADRC search on the identified
   model; the baselines' search runs beside it in a second process when a pool
   is given.
4. :func:`verify` (:class:`VerificationResult`): the model file, then
   ``paper.launch.yaml`` with the commissioned parameters (a setpoint step, then
   a flow step) next to the identified model's prediction; the parameter file,
   once the baselines are in.
5. :func:`report`: the summary (``report.json``, the ``--json`` line).

A failing stage raises :class:`~skintrace_bringup.cli.CliError` with one line;
the bags and logs of the stages before stay. No file is written by a stage that
has not succeeded.
"""

from dataclasses import dataclass, field
import json
import math
import os
import time

import numpy as np

from .cli import CliError
from .commission_field import FLOW_STEP_SKIPPED
from .commission_io import (atomic_yaml, identification_samples, params_doc, plant_params,
                            read_samples, write_model)

#: The stages, in order.
STAGES = ('experiment', 'identify', 'tune', 'verify', 'report')


@dataclass(frozen=True)
class CommissionSettings:
    """What the user asked for (``skintrace commission``'s options).

    The plant options (``plant_model``, ``disturbance``, ``noise_c``, ``seed``,
    ``velocity_m_s``) configure the simulated pipe and nothing else (in field mode the
    simulated device's pipe; ``noise_c`` None: the device's own sensor noise).

    Field mode (``field_profile`` set, :mod:`skintrace_bringup.commission_field`): the
    experiment and the verification run through the bridges, against the simulated
    field device (``field_host`` None) or the device at ``field_host``:``field_port``.
    """

    out_dir: str
    plant_model: str = 'paper'
    disturbance: str = 'none'
    noise_c: float = 0.0            #: measurement noise std [K]
    seed: int = 0
    velocity_m_s: float = None      #: None: the preset's nominal velocity
    setpoint_c: float = 80.0
    max_temperature_c: float = 90.0  #: the experiment's temperature limit [degC]
    experiment: str = 'open_loop'
    max_samples: int = 150          #: length of the experiment [samples]
    timeout_s: float = 120.0        #: wall-clock limit of each graph run [s]
    baselines: bool = True          #: also search and score the baselines
    sample_period_s: float = 10.0
    f_max_hz: float = 300.0
    field_profile: str = None       #: register profile (name or file); None: the simulated plant
    field_host: str = None          #: the field device's address; None: the simulated device
    field_port: int = None          #: its TCP port (None: a free one, or 502 with a host)
    real_time_factor: float = 1.0   #: sim s per wall s of the field circuit (1 on a real pipe)
    field_config: str = None        #: the bridges' sections (None: config/field.yaml)

    @property
    def logs_dir(self):
        return os.path.join(self.out_dir, 'logs')

    @property
    def field(self):
        """Does the run go through the field bridges?"""
        return self.field_profile is not None


@dataclass
class ExperimentResult:
    """The experiment's samples (``y``, ``f``, ``p``, ``h``, ``t``) and how it went."""

    data: dict
    status: dict                    #: the exciter's status file (None: none written)
    max_temperature_c: float
    bag: str
    wall_s: float
    timings: dict                   #: the graph's start-up, run and stop [s]


@dataclass
class IdentificationResult:
    """The identified Hammerstein model."""

    result: object                  #: skintrace_control.identification's result (a1, b1, d...)
    k0_w_per_hz2: float
    curve: dict                     #: the static curve (None: the square law)
    note: str                       #: which static curve, in words
    model: object                   #: DiscreteFOPDT (a1, b1, d, h)
    wall_s: float


@dataclass
class TuningResult:
    """The tuned LADRC (and, once :meth:`wait_baselines` returned, the baselines)."""

    rise_k: float                   #: setpoint above the rest temperature [K]
    power_min_w: float
    power_max_w: float
    scored: dict                    #: {name: {'config', 'objective', 'details', 'search'}}
    wall_s: float
    pending: object = None          #: the baselines' AsyncResult while they run
    baselines_wait_s: float = 0.0

    @property
    def ladrc(self):
        """The commissioned LadrcConfig."""
        return self.scored['ladrc']['config']

    def wait_baselines(self):
        """Take the baselines' search result (blocking until it is done)."""
        t0 = time.monotonic()
        if self.pending is not None:
            self.scored.update(self.pending.get())
            self.pending = None
        self.baselines_wait_s = time.monotonic() - t0


@dataclass
class VerificationResult:
    """The graph's answer to the commissioned controller, and the prediction."""

    verification: dict
    predicted: dict
    bag: str
    wall_s: float
    timings: dict
    params: dict                    #: the parameter file's content
    model_path: str
    params_path: str
    #: the written file in-process at noise 0 (:func:`~.commission_verify.verify_clean`)
    clean: dict = None
    clean_wall_s: float = 0.0
    #: the same in-process run at the commissioning noise (the graph's seed)
    inprocess: dict = None


@dataclass
class Commissioning:
    """The one record a commissioning run passes from stage to stage."""

    settings: CommissionSettings
    plant: dict                     #: the simulated pipe's parameters
    velocity_m_s: float             #: its oil velocity [m/s]
    started: float = field(default_factory=time.monotonic)
    port: int = None                #: the field device's TCP port (field mode)
    experiment: ExperimentResult = None
    identification: IdentificationResult = None
    tuning: TuningResult = None
    verification: VerificationResult = None
    applied_live: dict = None       #: what --apply-live set on a running controller


def start(settings):
    """The record of a new run (its output directory checked and made)."""
    s = settings
    noise = 0.0 if s.noise_c is None else s.noise_c
    for name, v in (('--setpoint-c', s.setpoint_c), ('--max-temperature-c', s.max_temperature_c),
                    ('--noise-c', noise)):
        if not math.isfinite(v):
            raise CliError(f'{name} must be finite, got {v}')
    if s.max_temperature_c <= s.setpoint_c:
        raise CliError(f'--max-temperature-c ({s.max_temperature_c:g}) must be above '
                       f'--setpoint-c ({s.setpoint_c:g})')
    if noise < 0:
        raise CliError(f'--noise-c must be >= 0, got {s.noise_c}')
    # the safety envelope (docs/parameters.md): the experiment's limit and the
    # commissioned controller's setpoint with its alarm band below the trip
    from .parameters import check_flags
    check_flags('exciter', {'setpoint_c': s.setpoint_c, 'max_temperature_c': s.max_temperature_c},
                {'setpoint_c': '--setpoint-c', 'max_temperature_c': '--max-temperature-c'})
    check_flags('ladrc_controller', {'setpoint_c': s.setpoint_c}, {'setpoint_c': '--setpoint-c'})
    if s.field:
        from dataclasses import replace
        from .commission_field import check_settings, default_field_config
        if s.field_config is None:
            s = settings = replace(s, field_config=default_field_config())
        check_settings(s)
    if os.path.exists(s.out_dir) and os.listdir(s.out_dir):
        raise CliError(f'--out {s.out_dir} exists and is not empty; choose a new directory')
    os.makedirs(s.out_dir, exist_ok=True)
    try:
        pp, v0 = plant_params(s, s.sample_period_s, s.f_max_hz)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    run = Commissioning(settings=s, plant=pp, velocity_m_s=v0)
    if s.field:
        from .commission_field import port_of
        run.port = port_of(s)
    return run


def run_stages(run, pool=None, on_stage=None, progress=None, after_verify=None):
    """Every stage in order on ``run``; returns the summary.

    ``pool``: a one-process pool for the baselines' search (None: no baselines
    searched beside the tuning); ``on_stage(name, phase, elapsed_s)``, phase
    ``'start'`` or ``'end'`` (``elapsed_s`` None at the start); ``progress(name,
    samples)`` while a graph runs; ``after_verify(run)`` runs between the
    verification and the report (``--apply-live``).
    """
    def samples_of(name):
        return None if progress is None else (lambda n: progress(name, n))

    steps = (('experiment', lambda: experiment(run, samples_of('experiment'))),
             ('identify', lambda: identify(run)),
             ('tune', lambda: tune(run, pool)),
             ('verify', lambda: verify(run, samples_of('verify'))),
             ('report', lambda: report(run)))
    out = None
    for name, step in steps:
        if name == 'report' and after_verify is not None:
            after_verify(run)
        t0 = time.monotonic()
        if on_stage:
            on_stage(name, 'start', None)
        out = step()
        if on_stage:
            on_stage(name, 'end', time.monotonic() - t0)
    return out


# --- graph runs --------------------------------------------------------------------
def run_graph(launch, largs, record_dir, log_dir, expectations, end_execs, timeout_s,
              temperature_subscribers=2, progress=None, timings=None, field_device=None):
    """Start a launch file's nodes, release the plant, wait until one of ``end_execs``
    exits; stop everything (the recorder last). Returns (exit codes, failure or None).
    ``timings`` (a dict), when given, receives the wall time [s] of the start-up (processes
    started until the graph is discovered and the plant released: ``startup_s``), of the
    run (``run_s``) and of the stop (``stop_s``). ``field_device`` (True, False: a field
    graph with or without the simulated device; None: a graph with a plant): a field
    graph is released through its temperature_bridge once ``expectations`` are met
    (:func:`skintrace_bringup.field_run.release_field`)."""
    from .graph_session import GraphSession, build_specs, graph_env
    from .isolation import foreign_publishers, pick_domain
    from .launch_file import resolve_launch_path
    specs, info = build_specs(resolve_launch_path(launch), largs, 1, record_dir)
    # a domain of its own: the experiment and the verification never share topics with
    # a live circuit (checked again below, before the plant is released)
    domain = pick_domain()
    env = graph_env()
    env['ROS_DOMAIN_ID'] = str(domain)
    session = GraphSession(specs, info, log_dir, expectations=expectations,
                           finite=end_execs, end_on_first=True, respawn_ok=False,
                           tail_lines=3, compact=True, env=env, domain_id=domain)
    own = ['/' + (s.name or s.executable) for s in specs]
    if progress:
        session.tick_hooks.append(
            lambda s: progress(len(s.circuits[0]['states'])) if s.circuits[0]['states'] else None)
    failure = None
    try:
        with session:
            session.wait_ready(60.0)
            topics = ['/' + t for t in expectations]
            foreign = foreign_publishers(session.monitor.node, topics, own,
                                         spin=session.monitor.spin)
            if foreign:
                raise RuntimeError(f'the graph in ROS domain {domain} is not isolated: foreign '
                                   'publishers ' + ', '.join(foreign) + '; nothing was sent')
            if field_device is None:
                session.release(temperature_subscribers)
            else:
                from .field_run import release_field
                release_field(session, lambda c: expectations, field_device, 60.0,
                              'field graph not ready within 60 s')
            failure = session.run_until_done(timeout_s)
    except (TimeoutError, RuntimeError) as exc:
        failure = str(exc)
    if timings is not None:
        timings.update(_graph_timings(session.marks))
    return session.codes, failure


def _graph_timings(marks):
    """Start-up, run and stop wall times [s] of a graph session from its marks."""
    t0, t_stop = marks['start'], marks.get('drained', marks['start'])
    t_run = marks.get('released', t_stop)
    out = {'startup_s': t_run - t0, 'run_s': t_stop - t_run,
           'stop_s': marks.get('stopped', t_stop) - t_stop}
    if 'discovered' in marks and 'released' in marks:
        # of the start-up: processes started until the monitor saw every endpoint,
        # then the plant's release (min_temperature_subscribers, paused)
        out.update(discovery_s=marks['discovered'] - t0,
                   release_s=marks['released'] - marks['discovered'])
    return out


# --- 1. the experiment --------------------------------------------------------------
def experiment(run, progress=None):
    """Stage 1: the experiment through the graph; sets ``run.experiment``."""
    s = run.settings
    h = s.sample_period_s
    out = s.out_dir
    exp_bag = os.path.join(out, 'experiment_bag')
    status_file = os.path.join(out, 'experiment_status.json')
    exciter = {'use_sim_time': True, 'experiment': s.experiment, 'sample_period_s': h,
               'f_max_hz': s.f_max_hz, 'setpoint_c': s.setpoint_c,
               'max_temperature_c': s.max_temperature_c,
               'max_samples': int(s.max_samples), 'seed': int(s.seed),
               'status_file': status_file}
    t0 = time.monotonic()
    timings = {}
    if s.field:
        # through the bridges: one parameter file for every node of the field graph
        from .commission_field import experiment_doc, launch_args
        cfg = os.path.join(out, 'experiment_field.yaml')
        atomic_yaml(cfg, experiment_doc(run, exciter))
        _, failure = run_graph(
            'commission_field.launch.yaml',
            launch_args(s, cfg, float(s.max_samples + 2) * h, run.port),
            exp_bag, os.path.join(s.logs_dir, 'experiment'),
            {'pipe/temperature': (1, 2), 'heating/frequency': (1, 2),
             'heating/applied': (1, 1)},
            ('exciter', 'temperature_bridge'), s.timeout_s, timings=timings,
            field_device=s.field_host is None)
    else:
        plant_cfg = os.path.join(out, 'experiment_plant.yaml')
        exc_cfg = os.path.join(out, 'experiment_exciter.yaml')
        atomic_yaml(plant_cfg, {'/**/pipe_plant': {'ros__parameters': run.plant},
                                '/**/bag_recorder': {'ros__parameters': {'use_sim_time': True}}})
        atomic_yaml(exc_cfg, {'/**/exciter': {'ros__parameters': exciter}})
        _, failure = run_graph(
            'commission.launch.yaml',
            {'plant_config': plant_cfg, 'exciter_config': exc_cfg,
             'duration_s': repr(float(s.max_samples) * h)},
            exp_bag, os.path.join(s.logs_dir, 'experiment'),
            {'pipe/temperature': (1, 2), 'heating/frequency': (1, 2), 'pipe/state': (1, 1)},
            ('exciter', 'pipe_plant'), s.timeout_s, progress=progress, timings=timings)
    wall = time.monotonic() - t0
    status = None
    if os.path.exists(status_file):
        with open(status_file, encoding='utf-8') as fh:
            status = json.load(fh)
    if failure:
        raise CliError(f'experiment failed: {failure} (bag kept in {exp_bag})')
    if status and status.get('phase') == 'aborted':
        raise CliError(f'experiment aborted: {status["reason"]} (bag kept in {exp_bag})')
    data = identification_samples(exp_bag)
    run.experiment = ExperimentResult(data=data, status=status,
                                      max_temperature_c=float(np.nanmax(data['y'])),
                                      bag=exp_bag, wall_s=wall, timings=timings)
    return run.experiment


# --- 2. identification -------------------------------------------------------------
def identify(run):
    """Stage 2: the model from the experiment's bag; sets ``run.identification``."""
    from skintrace_plant.thermal import DiscreteFOPDT
    t0 = time.monotonic()
    try:
        res, k0, curve, note = identify_from_bag(run.experiment.data, run.settings.f_max_hz)
    except ValueError as exc:
        raise CliError(f'identification failed: {exc}') from None
    model = DiscreteFOPDT(res.a1, res.b1, res.d, run.settings.sample_period_s)
    run.identification = IdentificationResult(result=res, k0_w_per_hz2=k0, curve=curve,
                                              note=note, model=model,
                                              wall_s=time.monotonic() - t0)
    return run.identification


def fit_static_curve(f, p, f_max_hz):
    """:func:`skintrace_control.identification.static_curve.fit_static_curve`, errors as CliError."""
    from skintrace_control.identification.static_curve import fit_static_curve as fit
    try:
        return fit(f, p, f_max_hz)
    except ValueError as exc:
        raise CliError(str(exc)) from None


def identify_from_bag(data, f_max_hz, d_max=20):
    """Identify the plant from the experiment's samples; returns (result, k0, curve, note)."""
    from skintrace_control.identification import identify
    y, f, p, h = data['y'], data['f'], data['p'], data['h']
    n = y.size
    if n < 40:
        raise CliError(f'the experiment is too short for identification: {n} samples (< 40)')
    # the last sample's command is not applied yet
    f, p = f[:n - 1], p[:n - 1]
    if not (np.all(np.isfinite(f)) and np.all(np.isfinite(p))):
        raise CliError('the bag lacks the delivered power (/pipe/state or /heating/applied) of '
                       'some samples')
    if np.ptp(y) < 1.0:
        raise CliError(f'the plant does not respond: the temperature moved by {np.ptp(y):.2f} K '
                       'over the experiment (disconnected sensor or heater?)')
    k0, curve, note = fit_static_curve(f, p, f_max_hz)
    d_range = (0, min(d_max, n // 4))
    # 'standard' PSO settings: the paper's (c1 = c2 = 0.15) stalled on a slow plant with D(z)
    # (d = 14 at J = 5424 against d = 10 at J = 51 found by 'standard' and by least squares)
    kwargs = dict(power_w=p, scale='measured-power', power_input='measured', method='pso',
                  pso='standard',
                  window=n - 1, warmup=0, d_range=d_range, sample_period_s=h, seed=0,
                  name='commissioned')
    res = identify(f, y, ambient_c=float(y[0]), **kwargs)
    # the rest temperature: the samples before any input could have acted
    amb = float(np.mean(y[:max(1, min(res.d + 1, 3))]))
    res = identify(f, y, ambient_c=amb, **kwargs)
    if res.d >= d_range[1]:
        raise CliError(f'the identified delay d = {res.d} samples is at the edge of the search '
                       f'range {d_range[0]}..{d_range[1]}: the experiment cannot resolve it')
    gain = res.dc_gain_k_per_w
    if not (gain > 1e-9 and math.isfinite(gain)):
        raise CliError(f'the plant does not respond: identified static gain {gain:.3g} K/W')
    return res, k0, curve, note



# --- 3. tuning ---------------------------------------------------------------------
def tune(run, pool=None):
    """Stage 3: the LADRC search on the identified model (the baselines' search in
    ``pool`` beside it, when given); sets ``run.tuning``."""
    from skintrace_control import commission_tuning as ct
    from skintrace_plant.presets import HammersteinPreset
    s, ident = run.settings, run.identification
    res, model = ident.result, ident.model
    pre = HammersteinPreset('commissioned', ident.k0_w_per_hz2, res.a1, res.b1, res.d,
                            sample_period_s=s.sample_period_s, ambient_c=res.ambient_c,
                            power_curve=ident.curve)
    nl = pre.nonlinearity(s.f_max_hz)
    pmin, pmax = float(nl.power_w(0.0)), float(nl.max_power_w)
    rise = s.setpoint_c - res.ambient_c
    if rise <= 0:
        raise CliError(f'the setpoint {s.setpoint_c:g} C is not above the rest temperature '
                       f'{res.ambient_c:.2f} C')
    if pmax * model.gain_k_per_w < rise:
        raise CliError(f'the identified pipe cannot reach {s.setpoint_c:g} C: at f_max it holds '
                       f'{res.ambient_c + pmax * model.gain_k_per_w:.1f} C')
    t0 = time.monotonic()
    # the baselines (the PID search) run in the second process beside the LADRC search and
    # the verification graph: only the LADRC is needed before the verification
    pending = None if pool is None else pool.apply_async(ct.baselines,
                                                         (model, rise, pmin, pmax, s.seed))
    scored = ct.commissioned_ladrc(model, rise, pmin, pmax, seed=s.seed)
    run.tuning = TuningResult(rise_k=rise, power_min_w=pmin, power_max_w=pmax, scored=scored,
                              wall_s=time.monotonic() - t0, pending=pending)
    return run.tuning


# --- 4. verification ---------------------------------------------------------------
def verify(run, progress=None):
    """Stage 4: the model file, the verification graph (a setpoint step, then a flow
    step 0.5 -> 0.8 m/s, or 0.8 -> 0.5 when the pipe already runs at 0.8), the
    prediction; then the parameter file, once the baselines are in. Sets
    ``run.verification``."""
    from skintrace_control import commission_tuning as ct
    from .graph import circuit_expectations
    s, ident, tuning = run.settings, run.identification, run.tuning
    h, model, res = s.sample_period_s, ident.model, ident.result
    lad = tuning.ladrc
    # the model and parameter files (atomic, only now that identification and tuning worked)
    model_path = os.path.join(s.out_dir, 'model.yaml')
    params_path = os.path.join(s.out_dir, 'params.yaml')
    from skintrace_plant.presets import model_inline
    # the parameter file embeds the model (model.yaml beside it is the same model, for
    # people and --plant): a run directory moved or copied elsewhere still loads
    inline = model_inline(write_model(model_path, res, ident.k0_w_per_hz2, ident.curve,
                                      ident.note))
    pdoc = params_doc(lad, inline, s.setpoint_c, s.f_max_hz, h, ambient_c=res.ambient_c)
    n_sp = max(60, ct.horizon_samples(model))
    if s.field:
        # the setpoint step alone: its settling target (6 floors of d + 1 samples) and 4
        # time constants beyond it (at 1x every sample is h of wall time)
        n_field = max(40, math.ceil(6 * (model.d + 1) + 4 * model.time_constant_s / h))
        return _verify_field(run, pdoc, inline, n_field, model_path, params_path, progress)
    n_load = n_sp
    v0 = run.velocity_m_s
    v1 = 0.8 if v0 < 0.8 else 0.5
    vp, _ = plant_params(s, h, s.f_max_hz, {'velocity_step_times_s': [n_sp * h],
                                            'velocity_step_values_m_s': [v1]})
    vp['noise_seed'] = int(s.seed) + 1
    verify_cfg = os.path.join(s.out_dir, 'verify_config.yaml')
    atomic_yaml(verify_cfg, {'/**/pipe_plant': {'ros__parameters': vp}, **pdoc,
                             '/**/bag_recorder': {'ros__parameters': {'use_sim_time': True}}})
    ver_bag = os.path.join(s.out_dir, 'verify_bag')
    timings = {}
    t0 = time.monotonic()
    _, failure = run_graph('paper.launch.yaml',
                           {'config': verify_cfg, 'duration_s': repr((n_sp + n_load) * h)},
                           ver_bag, os.path.join(s.logs_dir, 'verify'),
                           circuit_expectations(recording=True), ('pipe_plant',),
                           s.timeout_s, progress=progress, timings=timings)
    wall = time.monotonic() - t0
    if failure:
        raise CliError(f'verification failed: {failure}')
    verification, predicted = _verification_metrics(run, ver_bag, n_sp, v0, v1)
    # the written file in-process on a clean measurement (noise 0), on the same plant and
    # flow step (the graph ran at the commissioning noise): a clean reading must not be
    # the hard case (docs/commissioning.md)
    return _finish_verification(
        run, (verify_cfg, vp, inline, n_sp, n_load, step_report, load_report), s.noise_c,
        pdoc, dict(verification=verification, predicted=predicted, bag=ver_bag, wall_s=wall,
                   timings=timings, model_path=model_path, params_path=params_path))


def _finish_verification(run, clean_args, noise_c, doc, graph):
    """The in-process runs of the written file (clean, then at ``noise_c``), the
    baselines awaited, the parameter file ``doc`` written; sets and returns
    ``run.verification`` (``graph``: the graph run's fields of it).

    ``clean_args``: (config file, plant parameters or None, inline model, setpoint
    samples, load samples, step report, load report) of
    :func:`~skintrace_bringup.commission_verify.verify_clean`."""
    from .commission_verify import verify_clean
    cfg, plant, inline, n_sp, n_load, step_report, load_report = clean_args
    sp = run.settings.setpoint_c
    t1 = time.monotonic()
    clean = verify_clean(cfg, plant, inline, n_sp, n_load, sp, step_report, load_report)
    clean_wall = time.monotonic() - t1
    noisy = verify_clean(cfg, plant, inline, n_sp, n_load, sp, step_report, load_report,
                         noise_c=noise_c)
    run.tuning.wait_baselines()
    atomic_yaml(graph['params_path'], doc)
    run.verification = VerificationResult(params=doc, clean=clean, clean_wall_s=clean_wall,
                                          inprocess=noisy, **graph)
    return run.verification


def _verify_field(run, pdoc, inline, n_sp, model_path, params_path, progress=None):
    """Stage 4 in field mode: ``field.launch.yaml`` with the field parameter file (the
    one written as params.yaml), a setpoint step from the state the experiment left
    the pipe in (a new simulated device starts at the rest temperature); no flow step
    (:data:`~.commission_field.FLOW_STEP_SKIPPED`). Metrics from the measured
    temperature."""
    from .commission_field import launch_args, params_doc_field
    s = run.settings
    h = s.sample_period_s
    fdoc = params_doc_field(run, pdoc, plant=run.plant)
    verify_cfg = os.path.join(s.out_dir, 'verify_config.yaml')
    atomic_yaml(verify_cfg, fdoc)
    ver_bag = os.path.join(s.out_dir, 'verify_bag')
    timings = {}
    t0 = time.monotonic()
    largs = launch_args(s, verify_cfg, n_sp * h, run.port)
    _, failure = run_graph('field.launch.yaml', largs, ver_bag,
                           os.path.join(s.logs_dir, 'verify'),
                           {'pipe/temperature': (1, 2), 'heating/power': (1, 1),
                            'heating/frequency': (1, 1), 'heating/applied': (1, 1),
                            'ladrc_controller/state': (1, 1)},
                           ('temperature_bridge',), s.timeout_s, timings=timings,
                           field_device=s.field_host is None)
    wall = time.monotonic() - t0
    if failure:
        raise CliError(f'verification failed: {failure}')
    vd = read_samples(ver_bag, measured=True)
    y, t = vd['y'], vd['t']
    if y.size < n_sp - 2:
        raise CliError(f'verification bag incomplete: {y.size} of {n_sp} samples')
    y0 = float(y[0])
    verification = step_report(t, y, s.setpoint_c, y0)
    verification['load'] = None
    verification['samples'] = int(y.size)
    verification['temperature_source'] = 'measured (/pipe/temperature)'
    res, tuning = run.identification.result, run.tuning
    from skintrace_control import commission_tuning as ct
    yp, _ = ct.simulate_model(ct.controller_from_config(tuning.ladrc), run.identification.model,
                              tuning.rise_k, n_sp, tuning.power_min_w, tuning.power_max_w)
    predicted = step_report(t[:n_sp], (yp + res.ambient_c)[:t[:n_sp].size], s.setpoint_c,
                            res.ambient_c)
    # in-process: the simulated device's pipe when it is the one (its true plant), else
    # the identified model (a real pipe's truth is unknown)
    plant = None if s.field_host is not None else dict(run.plant)
    return _finish_verification(
        run, (verify_cfg, plant, inline, n_sp, 0, step_report, load_report), s.noise_c or 0.0,
        fdoc, dict(verification=verification, predicted=predicted, bag=ver_bag, wall_s=wall,
                   timings=timings, model_path=model_path, params_path=params_path))


def _verification_metrics(run, ver_bag, n_sp, v0, v1):
    """(graph's metrics, model's prediction) of the verification run."""
    from skintrace_control import commission_tuning as ct
    s, res, tuning = run.settings, run.identification.result, run.tuning
    vd = read_samples(ver_bag)
    if vd['true'].size < n_sp + 1 or not np.all(np.isfinite(vd['true'][:n_sp])):
        raise CliError(f'verification bag incomplete: {vd["true"].size} samples')
    t = vd['t']
    y_true = vd['true']
    y0 = float(y_true[0])
    verification = step_report(t[:n_sp], y_true[:n_sp], s.setpoint_c, y0)
    verification['load'] = load_report(t, y_true, s.setpoint_c, n_sp, s.setpoint_c - y0)
    verification['load']['flow_step_m_s'] = [v0, v1]
    verification['samples'] = int(y_true.size)
    yp, _ = ct.simulate_model(ct.controller_from_config(tuning.ladrc), run.identification.model,
                              tuning.rise_k, n_sp, tuning.power_min_w, tuning.power_max_w)
    predicted = step_report(t[:n_sp], yp + res.ambient_c, s.setpoint_c, res.ambient_c)
    return verification, predicted


def step_report(t, y, setpoint_c, y0):
    from skintrace_control import metrics as M
    from skintrace_control.commission_tuning import undershoot_pct
    return {'settling_time_s': M.settling_time_s(t, y, setpoint_c, initial=y0),
            'overshoot_pct': M.overshoot_pct(y, setpoint_c, initial=y0),
            'undershoot_pct': undershoot_pct(y, setpoint_c, y0),
            'iae': M.iae(t, y, setpoint_c),
            'final_temperature_c': float(y[-1])}


def load_report(t, y, setpoint_c, k_load, step_k):
    seg = y[k_load:]
    band = 0.02 * step_k
    out = np.flatnonzero(np.abs(seg - setpoint_c) > band)
    return {'max_deviation_k': float(np.max(np.abs(seg - setpoint_c))),
            'iae': float(np.sum(np.abs(seg - setpoint_c)) * (t[1] - t[0])),
            'recovery_time_s': (float((out[-1] + 1) * (t[1] - t[0])) if out.size else 0.0)
            if not out.size or out[-1] + 1 < seg.size else None}



# --- 5. the report -----------------------------------------------------------------
def _baselines_summary(scored):
    out = {}
    for name, v in scored.items():
        det = v['details']
        out[name] = {'objective': v['objective'],
                     'iae_setpoint': det['nominal']['iae'], 'iae_load': det['load_iae'],
                     'settling_time_s': det['nominal']['settling_time_s'],
                     'overshoot_pct': det['nominal']['overshoot_pct'],
                     'undershoot_pct': det['nominal']['undershoot_pct'],
                     'worst_box_settling_time_s': det['worst_settling_time_s'],
                     'worst_box_overshoot_pct': det['worst_overshoot_pct'],
                     'config': v['config'].describe(),
                     'search': v['search']}
    return out


def _field_summary(run):
    """The report's ``field`` object (None without --field)."""
    from .commission_field import up_command
    s = run.settings
    if not s.field:
        return None
    return {'profile': s.field_profile,
            'device': 'simulated' if s.field_host is None else f'{s.field_host}:{run.port}',
            'port': run.port, 'real_time_factor': s.real_time_factor,
            'field_config': s.field_config,
            'up_command': up_command(s, run.verification.params_path)}


def report(run):
    """Stage 5: the summary, also written to ``report.json``."""
    from skintrace_control import commission_tuning as ct
    s, exp, ident = run.settings, run.experiment, run.identification
    tuning, ver = run.tuning, run.verification
    res, model, k0 = ident.result, ident.model, ident.k0_w_per_hz2
    h = s.sample_period_s
    summary = {
        'model': {'k0_w_per_hz2': k0, 'a1': res.a1, 'b1': res.b1, 'd': int(res.d),
                  'product_k0_b1': k0 * res.b1, 'sample_period_s': h,
                  'static_gain_k_per_w': model.gain_k_per_w,
                  'static_gain_k_per_hz2': k0 * model.gain_k_per_w,
                  'ambient_c': res.ambient_c, 'rmse_k': res.rmse, 'static_curve': ident.note,
                  'power_curve': ident.curve or {'type': 'quadratic', 'k0_w_per_hz2': k0}},
        'experiment': s.experiment,
        'experiment_s': float(exp.data['y'].size * h),
        'experiment_samples': int(exp.data['y'].size),
        'experiment_max_temperature_c': exp.max_temperature_c,
        'max_temperature_c': s.max_temperature_c,
        'experiment_design': exp.status,
        'params_file': ver.params_path,
        'model_file': ver.model_path,
        'controller': tuning.ladrc.describe(),
        'tuning_objective': tuning.scored['ladrc']['objective'],
        'baselines': _baselines_summary(tuning.scored),
        'verification': ver.verification,
        'verification_clean': ver.clean,
        'verification_inprocess': ver.inprocess,
        'predicted': ver.predicted,
        'floor_s': ct.floor_s(model),
        'bag': exp.bag,
        'verify_bag': ver.bag,
        'wall_experiment_s': exp.wall_s,
        'wall_tune_s': tuning.wall_s,
        'wall_baselines_wait_s': tuning.baselines_wait_s,
        'wall_verify_s': ver.wall_s,
        'wall_verify_clean_s': ver.clean_wall_s,
        # where the time went: each graph's start-up (processes started until discovered
        # and the plant released), run and stop; identification
        'wall_breakdown_s': {'experiment': exp.timings, 'identify_s': ident.wall_s,
                             'verify': ver.timings},
        'applied_live': run.applied_live,
        # where the identification's delivered power came from (pipe/state: the simulated
        # converter; heating/applied: the converter's reports, the drive's meter in the field)
        'power_source': exp.data.get('power_source'),
        'verification_flow_step': ('run' if not s.field else FLOW_STEP_SKIPPED),
        'field': _field_summary(run),
        'wall_s': time.monotonic() - run.started,
    }
    with open(os.path.join(s.out_dir, 'report.json'), 'w', encoding='utf-8') as fh:
        json.dump(summary, fh, indent=1, default=str)
    return summary
