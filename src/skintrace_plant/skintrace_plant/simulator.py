"""The one plant step function: supply frequency in, pipe temperature out.

Used by the ``pipe_plant`` node, by the in-process closed-loop simulator of
``skintrace_control`` and by identification; nothing else simulates the plant.

Sample k spans ``[t_k, t_k + h)`` with ``t_k = k h``. ``measurement()`` is the
sensor reading at ``t_k``; ``step(f_k)`` holds ``f_k`` over the sample and moves
to k + 1::

    P(k)    = F(f_k)                                    nonlinearity
    Pe(k)   = P(k) + 0.5 P(k-1)    if disturbance == 'input'   (D(z) = 1 + 0.5 z^-1)
    y(k+1)  = -a1 y(k) + b1 Pe(k-d)                     thermal link, rise above ambient
    T(k)    = ambient + y(k)
    Tm(k)   = T(k - sensor_delay) + n(k)
    Tm(k)   = q round(Tm(k) / q)    with resolution_c = q > 0 (the transmitter's resolution)
    n(k)    = e(k)                  white, std noise_std_c  ('none' and 'input')
    n(k)    = e(k) + 0.5 e(k-1)     if disturbance == 'output_noise' (D(z) colouring the noise)

Disturbance readings (docs/paper.md, C5): ``'input'`` is the paper's
"D(z) = 1 + 0.5 z^-1 at the input port" (raises the steady gain by 1.5);
``'output_noise'`` reads D(z) as the colouring filter of additive output noise.
"""

from collections import deque
from dataclasses import dataclass, field, replace

import numpy as np

from .presets import get_preset
from .validation import require_finite, require_nonnegative, require_positive

DISTURBANCES = ('none', 'input', 'output_noise')
#: D(z) = 1 + 0.5 z^-1 (paper Sec. 5).
DISTURBANCE_COEFFS = (1.0, 0.5)


@dataclass(frozen=True)
class PlantConfig:
    """Everything that defines one plant run.

    Parameters
    ----------
    preset : str
        Preset name (``paper``, ``physical``) or a model YAML path.
    sample_period_s : float > 0
        Sample period h [s].
    flow_velocity_m_s : float >= 0
        Oil flow velocity at the start [m/s]; 0 only for a preset whose
        ``supports_zero_flow`` is True (checked by :class:`PlantSimulator`).
    velocity_steps : tuple of (time_s, velocity_m_s)
        Step changes of the flow during the run, applied at the first sample
        with ``t_k >= time_s``.
    disturbance : {'none', 'input', 'output_noise'}
        Reading of the paper's D(z) (see module doc).
    noise_std_c : float >= 0
        Standard deviation of the white measurement noise e(k) [K].
    seed : int
        Seed of the noise generator (numpy PCG64).
    sensor_delay_samples : int >= 0
        Extra sensor dead time [samples], on top of the process dead time.
    ambient_c : float or None
        Ambient temperature [degC]; None takes the preset's.
    f_max_hz : float > 0
        Converter frequency limit [Hz]; commands are clipped into [0, f_max].
    initial_rise_k : float
        Initial temperature rise above ambient [K].
    resolution_c : float >= 0
        Resolution of the transmitter [K]: the reading (noise included) is rounded to
        the nearest multiple of it; 0: not quantised.
    """

    preset: str = 'paper'
    sample_period_s: float = 10.0
    flow_velocity_m_s: float = 0.5
    velocity_steps: tuple = ()
    disturbance: str = 'none'
    noise_std_c: float = 0.0
    seed: int = 0
    sensor_delay_samples: int = 0
    ambient_c: float = None
    f_max_hz: float = 300.0
    initial_rise_k: float = 0.0
    resolution_c: float = 0.0

    def __post_init__(self):
        require_positive('sample_period_s', self.sample_period_s)
        require_nonnegative('flow_velocity_m_s', self.flow_velocity_m_s)
        require_nonnegative('noise_std_c', self.noise_std_c)
        require_positive('f_max_hz', self.f_max_hz)
        require_finite('initial_rise_k', self.initial_rise_k)
        require_nonnegative('resolution_c', self.resolution_c)
        if self.disturbance not in DISTURBANCES:
            raise ValueError(f'disturbance must be one of {DISTURBANCES}, got {self.disturbance!r}')
        if int(self.sensor_delay_samples) != self.sensor_delay_samples or self.sensor_delay_samples < 0:
            raise ValueError(f'sensor_delay_samples must be an integer >= 0, got {self.sensor_delay_samples!r}')
        if self.ambient_c is not None:
            require_finite('ambient_c', self.ambient_c)
        for item in self.velocity_steps:
            if len(item) != 2:
                raise ValueError(f'velocity_steps entries are (time_s, velocity_m_s), got {item!r}')
            require_nonnegative('velocity_steps time_s', item[0])
            require_nonnegative('velocity_steps velocity_m_s', item[1])
        if 0.0 in self.flow_velocities() and isinstance(self.preset, str):
            try:
                holds = get_preset(self.preset).supports_zero_flow
            except ValueError:
                holds = True        # an unknown preset: the simulator says so when built
            if not holds:
                raise ValueError(f'flow_velocity_m_s must be > 0 for the {self.preset!r} plant '
                                 '(velocity_steps included): its model does not hold at zero '
                                 "flow; the 'pipeline' plant does")

    def with_(self, **changes):
        """A copy with some fields changed."""
        return replace(self, **changes)

    def flow_velocities(self):
        """Every flow the run uses [m/s] (the start and the scheduled steps)."""
        return (float(self.flow_velocity_m_s),) + tuple(float(v) for _, v in self.velocity_steps)

    @classmethod
    def from_node_parameters(cls, params):
        """The configuration that ``pipe_plant`` builds from its parameters.

        Parameters
        ----------
        params : dict
            Parameter name -> value, names as the node declares them (``preset``,
            ``sample_period_s``, ``flow_velocity_m_s``, ``velocity_step_times_s`` and
            ``velocity_step_values_m_s``, ``disturbance``, ``noise_std_c``,
            ``noise_seed``, ``sensor_delay_samples``, ``ambient_c``, ``f_max_hz``,
            ``resolution_c``,
            ``scenario``: a scenario file whose flow profile and initial temperature
            replace the flow parameters);
            others are ignored, missing ones take the node's defaults (flow velocity
            and ambient from the preset). The node and the in-process reproduction
            of a parameter file (:mod:`skintrace_bringup.scenario`) both use this.

        Raises
        ------
        ValueError
            For invalid values (see the class).
        """
        preset = get_preset(params.get('preset', 'paper'))
        steps = tuple((float(t), float(v)) for t, v in zip(
            params.get('velocity_step_times_s', [0.0]), params.get('velocity_step_values_m_s', [0.0]))
            if v > 0.0)
        ambient = params.get('ambient_c')
        amb = float(preset.ambient_c if ambient is None else ambient)
        v0 = float(params.get('flow_velocity_m_s', preset.nominal_velocity_m_s))
        rise = 0.0
        if params.get('scenario'):          # the announced flow of an operating scenario
            from .flow_profile import plant_settings
            sc = plant_settings(params['scenario'])
            v0, steps = sc['flow_velocity_m_s'], sc['velocity_steps']
            if sc['initial_temperature_c'] is not None:
                rise = sc['initial_temperature_c'] - amb
        return cls(
            preset=params.get('preset', 'paper'),
            sample_period_s=float(params.get('sample_period_s', 10.0)),
            flow_velocity_m_s=v0,
            initial_rise_k=rise,
            velocity_steps=steps,
            disturbance=params.get('disturbance', 'none'),
            noise_std_c=float(params.get('noise_std_c', 0.0)),
            seed=int(params.get('noise_seed', 0)),
            sensor_delay_samples=int(params.get('sensor_delay_samples', 0)),
            ambient_c=amb,
            f_max_hz=float(params.get('f_max_hz', 300.0)),
            resolution_c=float(params.get('resolution_c', 0.0)))


@dataclass(frozen=True)
class StepRecord:
    """What happened over sample k, ``[t_k, t_k + h)``."""

    step: int
    time_s: float
    true_temperature_c: float      # T(k)
    measured_temperature_c: float  # Tm(k), what the sensor reported at t_k
    frequency_hz: float            # applied (after clipping)
    commanded_frequency_hz: float  # as received
    power_w: float                 # P(k)
    effective_power_w: float       # Pe(k)
    flow_velocity_m_s: float
    clipped: bool


@dataclass
class _State:
    y: float
    inputs: deque           # Pe(k-d) ... Pe(k-1)
    true_history: deque     # T(k - sensor_delay) ... T(k)
    last_power_w: float = 0.0
    last_noise: float = 0.0
    noise_now: float = 0.0
    velocity: float = 0.5
    step: int = 0
    pending_steps: list = field(default_factory=list)


class PlantSimulator:
    """Deterministic, seeded Hammerstein pipe plant.

    Parameters
    ----------
    config : PlantConfig
        Run definition.
    preset : PlantPreset, optional
        A preset object to use instead of ``config.preset`` (e.g. an identified
        model held in memory).

    Examples
    --------
    >>> sim = PlantSimulator(PlantConfig())
    >>> for _ in range(7):
    ...     rec = sim.step(200.0)
    >>> round(sim.measurement(), 3)   # 7 samples of delay, then the first rise
    61.64
    """

    def __init__(self, config=PlantConfig(), preset=None):
        self.config = config
        self.preset = preset if preset is not None else get_preset(config.preset)
        self.nonlinearity = self.preset.nonlinearity(config.f_max_hz)
        self.ambient_c = (self.preset.ambient_c if config.ambient_c is None
                          else float(config.ambient_c))
        self._rng = None   # the noise generator, made on the first draw (numpy.random costs start-up time)
        self._models = {}
        for v in config.flow_velocities():
            self._check_flow(v)
        y0 = float(config.initial_rise_k)
        #: the spatial thermal state (None: the lumped presets, stepped as the discrete FOPDT)
        self.line = self.preset.distributed_state(self.ambient_c, self.ambient_c + y0)
        self.model = self._model_for(config.flow_velocity_m_s)
        # the discrete dead time the simulator holds; a spatial model has its own transport
        d = self.model.d if self.line is None else 0
        if self.line is not None:
            y0 = self.line.sensor_c(self.sensor) - self.ambient_c
        self._s = _State(
            y=y0,
            inputs=deque([0.0] * d, maxlen=max(d, 1)) if d > 0 else deque(maxlen=1),
            true_history=deque([self.ambient_c + y0] * (config.sensor_delay_samples + 1),
                               maxlen=config.sensor_delay_samples + 1),
            velocity=float(config.flow_velocity_m_s),
            pending_steps=sorted((float(t), float(v)) for t, v in config.velocity_steps),
        )
        self._draw_noise()
        self._apply_scheduled_velocity()

    #: the sensor that ``measurement()`` reads on a spatial model (the flow meter's line end)
    sensor = 'outlet'

    # --- model handling ----------------------------------------------------
    def _check_flow(self, velocity):
        v = require_nonnegative('flow_velocity_m_s', velocity)
        if v == 0.0 and not getattr(self.preset, 'supports_zero_flow', False):
            raise ValueError(f"flow_velocity_m_s must be > 0 for the {self.preset.name!r} plant "
                             "(its model does not hold at zero flow; the 'pipeline' plant "
                             "does)")
        return v

    def _model_for(self, velocity):
        key = float(velocity)
        if key not in self._models:
            m = self.preset.discrete_model(key, self.config.sample_period_s)
            if self.line is None and self._models and m.d != next(iter(self._models.values())).d:
                raise ValueError('a flow change may not change the dead time in samples')
            self._models[key] = m
        return self._models[key]

    def set_flow_velocity(self, velocity_m_s):
        """Change the flow from the next sample on; the temperature state is kept."""
        v = self._check_flow(velocity_m_s)
        self.model = self._model_for(v)
        self._s.velocity = v

    def _apply_scheduled_velocity(self):
        t = self.time_s
        while self._s.pending_steps and self._s.pending_steps[0][0] <= t + 1e-9:
            _, v = self._s.pending_steps.pop(0)
            self.set_flow_velocity(v)

    def _draw_noise(self):
        sd = self.config.noise_std_c
        if sd > 0 and self._rng is None:
            self._rng = np.random.default_rng(self.config.seed)
        e = float(self._rng.standard_normal()) * sd if sd > 0 else 0.0
        if self.config.disturbance == 'output_noise':
            self._s.noise_now = DISTURBANCE_COEFFS[0] * e + DISTURBANCE_COEFFS[1] * self._s.last_noise
        else:
            self._s.noise_now = e
        self._s.last_noise = e

    def resume(self, step, temperature_c, power_w=0.0, powers_w=()):
        """Continue a pipe that was running: sample index ``step``, temperature
        ``temperature_c`` [degC] (true and measured), and ``power_w`` [W] as the
        power of the dead-time history (the intervals still in flight).

        ``powers_w`` [W]: the powers applied over the intervals before ``step``,
        oldest first (a converter's reports), when known: the newest of them fill
        the dead-time history instead (older intervals than it holds are dropped,
        missing older ones take the oldest given), so that heat applied before the
        restart still shows, and a 0 Hz gap still in flight still dips.

        For a converter/plant process that restarts beside a live loop: sim time
        and the pipe's temperature go on from where they were instead of from
        t = 0 at ambient.
        """
        k = int(step)
        if k < 0:
            raise ValueError(f'step must be >= 0, got {step!r}')
        t = require_finite('temperature_c', temperature_c)
        p = require_finite('power_w', power_w)
        hist = [require_finite('powers_w', x) for x in powers_w]
        s = self._s
        s.y = t - self.ambient_c
        s.step = k
        if self.line is not None:   # a spatial model resumes with the line at temperature_c
            self.line = self.preset.distributed_state(self.ambient_c, t)
        d = self.model.d if self.line is None else 0
        # the history the pipe's input went through: p for every interval, or the given
        # powers (the newest d + 1: d in flight and the one before, for D(z))
        raw = [p] * (d + 1)
        if hist:
            hist = hist[-(d + 1):]
            raw = [hist[0]] * (d + 1 - len(hist)) + hist
        s.last_power_w = raw[-1]
        c0, c1 = DISTURBANCE_COEFFS[0], DISTURBANCE_COEFFS[1]
        if d > 0:
            for i in range(len(s.inputs)):
                cur, prev = raw[i + 1], raw[i]
                s.inputs[i] = (c0 * cur + c1 * prev) if self.config.disturbance == 'input' \
                    else cur
        for i in range(len(s.true_history)):
            s.true_history[i] = t
        self._apply_scheduled_velocity()

    # --- read-outs ------------------------------------------------------------
    @property
    def step_index(self):
        """Current sample index k."""
        return self._s.step

    @property
    def time_s(self):
        """Current sample time t_k = k h [s]."""
        return self._s.step * self.config.sample_period_s

    @property
    def flow_velocity_m_s(self):
        return self._s.velocity

    def true_temperature_c(self):
        """Pipe temperature T(k) without noise or sensor delay [degC]."""
        return self.ambient_c + self._s.y

    def measurement(self):
        """Sensor reading Tm(k) at t_k [degC]."""
        value = self._s.true_history[0] + self._s.noise_now
        q = self.config.resolution_c
        return q * round(value / q) if q else value

    def flow_reading(self):
        """What the flow meter reads over the current sample: ``velocity_m_s`` [m/s] and
        ``mass_flow_kg_per_s`` [kg/s] (NaN when the preset has no line data)."""
        v = float(self._s.velocity)
        line = getattr(self.preset, 'line', None)
        return {'velocity_m_s': v,
                'mass_flow_kg_per_s': (line.mass_flow_kg_per_s(v) if line is not None
                                       else float('nan'))}

    # --- the step -----------------------------------------------------------
    def step(self, frequency_hz):
        """Hold ``frequency_hz`` over the current sample and advance to k + 1.

        Parameters
        ----------
        frequency_hz : float
            Commanded supply frequency [Hz]; clipped into [0, f_max_hz]
            (``StepRecord.clipped`` tells). NaN raises ValueError.

        Returns
        -------
        StepRecord
            The sample just completed.
        """
        s = self._s
        f_cmd = float(frequency_hz)
        f, clipped = self.nonlinearity.clip_frequency_hz(f_cmd)
        p = self.nonlinearity.power_w(f)
        if self.config.disturbance == 'input':
            pe = DISTURBANCE_COEFFS[0] * p + DISTURBANCE_COEFFS[1] * s.last_power_w
        else:
            pe = p
        rec = StepRecord(step=s.step, time_s=self.time_s,
                         true_temperature_c=self.true_temperature_c(),
                         measured_temperature_c=self.measurement(), frequency_hz=f,
                         commanded_frequency_hz=f_cmd, power_w=p, effective_power_w=pe,
                         flow_velocity_m_s=s.velocity, clipped=clipped)
        m = self.model
        if self.line is not None:
            self.line.step(pe, s.velocity, self.config.sample_period_s)
            s.y = self.line.sensor_c(self.sensor) - self.ambient_c
        else:
            if m.d > 0:
                delayed = s.inputs[0]
                s.inputs.append(pe)
            else:
                delayed = pe
            s.y = -m.a1 * s.y + m.b1 * delayed
        s.last_power_w = p
        s.step += 1
        s.true_history.append(self.ambient_c + s.y)
        self._draw_noise()
        self._apply_scheduled_velocity()
        return rec

    def run_open_loop(self, frequencies_hz):
        """Apply a sequence of frequencies; returns (records, measurements after each step)."""
        records, meas = [], []
        for f in frequencies_hz:
            records.append(self.step(f))
            meas.append(self.measurement())
        return records, np.asarray(meas)


def make_simulator(**kwargs):
    """Shorthand: ``PlantSimulator(PlantConfig(**kwargs))``."""
    preset = kwargs.pop('preset_object', None)
    return PlantSimulator(PlantConfig(**kwargs), preset=preset)


__all__ = ['PlantConfig', 'PlantSimulator', 'StepRecord', 'DISTURBANCES', 'make_simulator']
