"""Top-level identification: data in, Hammerstein model {k0, a1, b1, d} out.

    result = identify(f, T, scale='fixed-k0', k0=0.67, method='pso')
    result.write_model('model.yaml')          # read by presets.get_preset('model.yaml')

Scale (docs/paper.md, C4). On f and y alone only the product k0*b1 acts on
the output, so one of three choices fixes the split, and the result says
which (``scale``):

- ``'fixed-k0'``: k0 is given (physics or datasheet; default 0.67 W/Hz^2), the
  criterion's input is ``k0 f^2`` and (a1, b1, d) are identified.
- ``'measured-power'``: a measured power signal P (supply V and I) is given;
  k0 is the least-squares fit of ``P = k0 f^2`` and (a1, b1, d) are
  identified from y against the measured P.
- ``'normalised'``: the input is ``f^2``, its coefficient is the product
  k0*b1; the model is written with ``b1 = 1`` and ``k0 = k0*b1`` (units of
  k0 then K/Hz^2 and of "power" K: the product, the pole and the delay are
  what a controller needs).

The dead time d is enumerated over ``d_range`` inside the criterion (see
:mod:`.criterion`): every PSO particle is scored with its best d, and the d
of the final best particle is the estimate. So the swarm searches the two
continuous coordinates (a1, b1) only; d is exact, never a rounded float.
"""

from dataclasses import asdict, dataclass, field
import math
import time

import numpy as np
import yaml

from .criterion import AuxiliaryModelCriterion, _finite_array
from .least_squares import lsq_minimise
from .pso import PSOSettings, pso_minimise, pso_settings

SCALES = ('fixed-k0', 'measured-power', 'normalised')
METHODS = ('pso', 'lsq')
#: k0 of the paper (Eq. 28) [W/Hz^2], the default of the fixed-k0 scale.
DEFAULT_K0 = 0.67
#: Default search box of a1 (the plant model needs -1 < a1 < 0).
DEFAULT_A1_BOUNDS = (-0.995, -0.001)
#: Default delay range [samples] (0 to 150 s at h = 10 s).
DEFAULT_D_RANGE = (0, 15)
#: Upper bound of the input coefficient as a multiple of the data scale std(y)/std(u).
GAIN_BOUND_FACTOR = 4.0
#: Smallest identifiability (AuxiliaryModelCriterion.identifiability) of a window with
#: enough excitation: a multi-level experiment gives about 0.3, a cold start's rise 0.06,
#: a settled closed loop below 0.003 (and a model with the wrong dead time).
MIN_IDENTIFIABILITY = 0.02


@dataclass
class IdentificationResult:
    """An identified Hammerstein model and how it was obtained."""

    k0: float
    a1: float
    b1: float
    d: int
    product_k0_b1: float
    rmse: float                 # sqrt(J / L): residual RMS over the window [K]
    criterion: float            # J of Eq. 27 at the estimate [K^2]
    seconds: float
    scale: str
    method: str
    k0_source: str
    window: int
    start: int
    n_samples: int
    d_range: tuple
    iterations: int
    evaluations: int
    converged: bool
    sample_period_s: float
    ambient_c: float
    y_init: float
    bounds: dict
    pso: dict = None
    criterion_by_delay: dict = field(default_factory=dict)
    nominal_velocity_m_s: float = 0.5
    name: str = 'identified'
    source: str = ''
    #: the excitation the window carried (:func:`excitation_report`)
    excitation: dict = None

    @property
    def sufficient_excitation(self):
        """False when the window's excitation was too small to trust the model."""
        return bool((self.excitation or {}).get('sufficient', True))

    @property
    def dc_gain_k_per_w(self):
        return self.b1 / (1.0 + self.a1)

    @property
    def time_constant_s(self):
        return -self.sample_period_s / math.log(-self.a1)

    def to_preset(self, name=None):
        """The model as a :class:`skintrace_plant.presets.HammersteinPreset`."""
        from skintrace_plant.presets import HammersteinPreset
        return HammersteinPreset(name or self.name, self.k0, self.a1, self.b1, self.d,
                                 sample_period_s=self.sample_period_s,
                                 nominal_velocity_m_s=self.nominal_velocity_m_s,
                                 ambient_c=self.ambient_c, source=self.describe_source())

    def describe_source(self):
        return (f'identified ({self.method}, scale {self.scale}, L={self.window}'
                + (f', {self.source}' if self.source else '') + ')')

    def to_dict(self):
        """Plain dict (JSON/YAML); the CLI's JSON keys come from here."""
        d = asdict(self)
        d['d_range'] = list(self.d_range)
        d['criterion_by_delay'] = {int(k): float(v) for k, v in self.criterion_by_delay.items()}
        d['dc_gain_k_per_w'] = self.dc_gain_k_per_w
        d['time_constant_s'] = self.time_constant_s
        return _plain(d)

    def write_model(self, path, name=None):
        """Write the model file: ``model:`` (read by presets.get_preset) + ``identification:``."""
        path = str(path)
        if not path.endswith(('.yaml', '.yml')):
            raise ValueError(f'model file name must end in .yaml or .yml (so that '
                             f'presets.get_preset recognises it), got {path!r}')
        doc = {'model': _plain(self.to_preset(name).to_dict()),
               'identification': self.to_dict()}
        with open(path, 'w', encoding='utf-8') as fh:
            yaml.safe_dump(doc, fh, sort_keys=False)
        return path


def _plain(value):
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def estimate_k0(frequency_hz, power_w):
    """Least-squares ``k0`` of ``P = k0 f^2`` over the samples with f > 0.

    Returns ``(k0, rms_residual_w)``.
    """
    f = _finite_array('frequency', frequency_hz)
    p = _finite_array('power', power_w)
    n = min(f.size, p.size)
    f, p = f[:n], p[:n]
    on = f > 0
    if np.count_nonzero(on) < 2:
        raise ValueError('measured power: fewer than 2 samples with f > 0 to fit P = k0 f^2')
    f2 = f[on] ** 2
    den = float(f2 @ f2)
    k0 = float(f2 @ p[on]) / den
    if not k0 > 0:
        raise ValueError(f'measured power does not grow with f^2 (fitted k0 = {k0:g})')
    rms = float(np.sqrt(np.mean((p[on] - k0 * f2) ** 2)))
    return k0, rms


def _checked_record(scale, method, frequency_hz, temperature_c, ambient_c, sample_period_s):
    """The options and the record checked: (frequency [Hz], temperature [degC]) arrays."""
    if scale not in SCALES:
        raise ValueError(f'scale must be one of {", ".join(SCALES)}, got {scale!r}')
    if method not in METHODS:
        raise ValueError(f'method must be one of {", ".join(METHODS)}, got {method!r}')
    f = _finite_array('frequency', frequency_hz)
    y = _finite_array('temperature', temperature_c)
    if not math.isfinite(float(ambient_c)):
        raise ValueError(f'ambient_c must be finite, got {ambient_c!r}')
    if not (math.isfinite(float(sample_period_s)) and sample_period_s > 0):
        raise ValueError(f'sample_period_s must be > 0, got {sample_period_s!r}')
    if f.size < y.size - 1:
        raise ValueError(f'too few frequency samples: {f.size} for {y.size} temperature samples '
                         f'(need at least N - 1)')
    return f, y


def _model_input(scale, f, y, power_w, k0, power_input):
    """The model input u(k) of the scale: (u, k0 [W/Hz^2], how k0 was fixed)."""
    f2 = np.where(f > 0, f * f, 0.0)          # Eq. 24: P = 0 for f <= 0
    if scale == 'fixed-k0':
        k0 = float(k0)
        if not (math.isfinite(k0) and k0 > 0):
            raise ValueError(f'k0 must be > 0 for the fixed-k0 scale, got {k0!r}')
        u = k0 * f2
        k0_source = f'fixed k0 = {k0:g} W/Hz^2'
    elif scale == 'measured-power':
        if power_w is None:
            raise ValueError("scale 'measured-power' needs a measured power signal (power_w)")
        p = _finite_array('power', power_w)
        if p.size < y.size - 1:
            raise ValueError(f'too few power samples: {p.size} for {y.size} temperature samples')
        if power_input not in ('measured', 'fitted'):
            raise ValueError(f"power_input must be 'measured' or 'fitted', got {power_input!r}")
        k0, rms = estimate_k0(f, p)
        u = p if power_input == 'measured' else k0 * f2
        k0_source = (f'least squares P = k0 f^2 on the measured power (rms residual {rms:.4g} W);'
                     f' linear part from y against the {power_input} power')
    else:
        u = f2
        k0_source = 'normalised: b1 := 1, k0 := k0*b1 (only the product is identifiable)'
    return u, k0, k0_source


def _criterion(u, y, start, warmup, window, ambient_c, d_range, y_init):
    """The auxiliary-model criterion of the window after ``start`` (checked): (criterion,
    start)."""
    start, warmup = int(start), int(warmup)
    if start < 0 or warmup < 0:
        raise ValueError(f'start and warmup must be >= 0, got {start}, {warmup}')
    if y.size < start + int(window) + 1:
        raise ValueError(f'too few samples: window L={int(window)} after start={start} needs '
                         f'{start + int(window) + 1} temperature samples, got {y.size}')
    s0 = max(0, start - warmup)
    crit = AuxiliaryModelCriterion(u[s0:], y[s0:] - float(ambient_c), window=window,
                                   start=start - s0, d_range=d_range, y_init=y_init)
    return crit, start


def _search_box(crit, a1_bounds, gain_bounds):
    """The checked search box (a1 lower, a1 upper, gain lower, gain upper)."""
    a_lo, a_hi = (float(v) for v in a1_bounds)
    if not (-1.0 < a_lo < a_hi < 0.0):
        raise ValueError(f'a1_bounds must satisfy -1 < lower < upper < 0, got {a1_bounds!r}')
    if gain_bounds is None:
        g_hi = GAIN_BOUND_FACTOR * crit.gain_scale()
        gain_bounds = (1e-6 * g_hi, g_hi)
    g_lo, g_hi = (float(v) for v in gain_bounds)
    if not (0.0 <= g_lo < g_hi):
        raise ValueError(f'gain_bounds must satisfy 0 <= lower < upper, got {gain_bounds!r}')
    return a_lo, a_hi, g_lo, g_hi


def _minimise(method, crit, lower, upper, pso, seed, progress):
    """Minimise the criterion over the box by ``method``: (a1, gain, d, cost, iterations,
    evaluations, converged, criterion by delay, the PSO settings or None)."""
    settings = None
    if method == 'pso':
        settings = pso_settings(pso)

        def objective(x):
            return crit.profile(x[:, 0], x[:, 1])[0]

        res = pso_minimise(objective, lower, upper, settings, seed=seed, progress=progress,
                           cost_scale=lambda j: j / crit.window)
        a1, c = (float(v) for v in res.x)
        j_by_d = crit.evaluate([a1], [c])[0]
        d = int(crit.d_values[int(np.argmin(j_by_d))])
        cost = float(j_by_d.min())
        iterations, evaluations, converged = res.iterations, res.evaluations, res.converged
        by_delay = dict(zip(crit.d_values.tolist(), j_by_d.tolist()))
    else:
        res = lsq_minimise(crit, lower, upper)
        (a1, c), d, cost = (float(v) for v in res.x), res.d, res.cost
        iterations, evaluations, converged = 0, res.evaluations, True
        by_delay = dict(res.profile)
    return a1, c, d, cost, iterations, evaluations, converged, by_delay, settings


def identify(frequency_hz, temperature_c, *, power_w=None, scale='fixed-k0', k0=DEFAULT_K0,
             method='pso', window=100, start=0, warmup=100, d_range=DEFAULT_D_RANGE, pso='paper',
             power_input='measured', seed=0, ambient_c=0.0, sample_period_s=10.0, y_init='auto',
             a1_bounds=DEFAULT_A1_BOUNDS, gain_bounds=None, nominal_velocity_m_s=0.5,
             name='identified', source='', progress=None):
    """Identify {k0, a1, b1, d} by the auxiliary-model criterion (Eq. 27).

    Parameters
    ----------
    frequency_hz : sequence, length >= N - 1
        Supply frequency f(k) held over ``[t_k, t_k + h)`` [Hz].
    temperature_c : sequence, length N
        Measured pipe temperature at ``t_k`` [degC].
    power_w : sequence, optional
        Measured heating power over each sample [W] (scale 'measured-power').
    scale : {'fixed-k0', 'measured-power', 'normalised'}
        How the k0/b1 split is fixed (module doc).
    k0 : float
        k0 for the 'fixed-k0' scale [W/Hz^2].
    power_input : {'measured', 'fitted'}
        'measured-power' scale only: the linear part is identified from y
        against the measured P itself ('measured', robust to a power law
        that is not exactly k0 f^2, but the meter's noise enters the model
        input), or against the fitted ``k0 f^2`` ('fitted', noise-free input,
        assumes the square law).
    method : {'pso', 'lsq'}
        Standard PSO or the least-squares baseline, same criterion.
    window : int
        Window length L [samples].
    start : int
        Sample before the window (the window is ``start+1 .. start+L``).
    warmup : int
        Samples before ``start`` the auxiliary model runs over unscored (it
        starts from the steady state at ``y_init`` ``warmup`` samples before
        the window, or at the record's start if that is later). Bounds the
        cost of a window late in a long record.
    d_range : (int, int)
        Delays enumerated [samples].
    pso : str or PSOSettings
        'paper' (the paper's settings), 'standard', or explicit settings.
    seed : int
        PSO random stream.
    ambient_c : float
        Ambient the rise is measured from [degC] (written into the model).
    sample_period_s : float
        h [s].
    y_init : float or 'auto'
        Initial steady rise of the auxiliary model (see :mod:`.criterion`).
    a1_bounds, gain_bounds : (float, float), optional
        Search box; the gain box defaults to ``(0, 4 std(y)/std(u)]``.
    progress : callable, optional
        ``progress(t, n_max, best_cost)`` (PSO only).

    Returns
    -------
    IdentificationResult

    Raises
    ------
    ValueError
        Bad option, too few samples, NaN in the data, constant excitation,
        a missing power signal for 'measured-power'.
    """
    t0 = time.perf_counter()
    f, y = _checked_record(scale, method, frequency_hz, temperature_c, ambient_c,
                           sample_period_s)
    u, k0, k0_source = _model_input(scale, f, y, power_w, k0, power_input)
    crit, start = _criterion(u, y, start, warmup, window, ambient_c, d_range, y_init)
    a_lo, a_hi, g_lo, g_hi = _search_box(crit, a1_bounds, gain_bounds)
    lower, upper = np.array([a_lo, g_lo]), np.array([a_hi, g_hi])

    (a1, c, d, cost, iterations, evaluations, converged, by_delay,
     settings) = _minimise(method, crit, lower, upper, pso, seed, progress)
    if c <= 0:
        raise ValueError('identification found no positive input gain: the temperature does not '
                         'respond to the frequency in this record')
    excitation = excitation_report(crit, a1, c, d)
    if scale == 'normalised':
        k0_out, b1_out = c, 1.0
    else:
        k0_out, b1_out = float(k0), c
    return IdentificationResult(
        k0=k0_out, a1=a1, b1=b1_out, d=d, product_k0_b1=k0_out * b1_out,
        rmse=math.sqrt(cost / crit.window), criterion=cost,
        seconds=time.perf_counter() - t0, scale=scale, method=method, k0_source=k0_source,
        window=crit.window, start=start, n_samples=int(y.size),
        d_range=(int(crit.d_values[0]), int(crit.d_values[-1])), iterations=iterations,
        evaluations=evaluations, converged=bool(converged),
        sample_period_s=float(sample_period_s), ambient_c=float(ambient_c), y_init=crit.y_init,
        bounds={'a1': [a_lo, a_hi], 'gain': [g_lo, g_hi]},
        pso=settings.to_dict() if isinstance(settings, PSOSettings) else None,
        criterion_by_delay=by_delay, nominal_velocity_m_s=float(nominal_velocity_m_s),
        name=name, source=source, excitation=excitation)


def excitation_report(crit, a1, c, d):
    """The excitation of the criterion's window at the estimate (a1, c, d).

    Returns
    -------
    dict
        ``identifiability`` (:meth:`AuxiliaryModelCriterion.identifiability`, 0..1),
        ``min_identifiability`` (:data:`MIN_IDENTIFIABILITY`), ``input_cv`` (std / mean
        of the absolute input over the samples that reach the window), ``output_std_k``
        (std of the temperature over the window [K]) and ``sufficient``.
    """
    ident = crit.identifiability(a1, c, d)
    lo = max(0, crit.start - int(crit.d_values[-1]))
    seen = np.abs(crit.u[lo:])
    mean = float(np.mean(seen)) if seen.size else 0.0
    return {'identifiability': ident, 'min_identifiability': MIN_IDENTIFIABILITY,
            'input_cv': float(np.std(seen) / mean) if mean > 0 else 0.0,
            'output_std_k': float(np.std(crit.y_window)),
            'sufficient': bool(ident >= MIN_IDENTIFIABILITY)}


# --- synthetic experiments ---------------------------------------------------
@dataclass
class SyntheticData:
    """A simulated identification experiment on the plant simulator."""

    frequency_hz: np.ndarray      # f(0..N-2)
    temperature_c: np.ndarray     # measured T(0..N-1)
    power_w: np.ndarray           # measured power over each sample (relative noise)
    true_power_w: np.ndarray
    truth: dict                   # k0, a1, b1, d, product_k0_b1 of the simulated plant
    sample_period_s: float
    ambient_c: float
    noise_std_c: float
    seed: int


def synthetic_data(noise_std_c=0.2, seed=0, n_samples=101, excitation='multilevel', hold=2,
                   levels=5, f_low=100.0, f_high=250.0, power_noise_rel=0.002, preset='paper',
                   disturbance='none', excitation_seed=None, sample_period_s=10.0):
    """Run the plant simulator open loop on an excitation signal.

    Parameters
    ----------
    noise_std_c : float
        Std of the white measurement noise of the temperature [K] (the
        ``noise_std_c`` of :class:`skintrace_plant.simulator.PlantConfig`).
    seed : int
        Seeds the measurement noise, the power-meter noise and (unless
        ``excitation_seed`` is given) the excitation.
    n_samples : int
        Temperature samples N (inputs: N - 1).
    excitation : {'multilevel', 'prbs'}
    power_noise_rel : float
        Relative std of the simulated power measurement per sample (V and I
        meters averaged over the sample; 0.2 % by default).
    """
    from skintrace_plant.simulator import PlantConfig, PlantSimulator
    from . import excitation as exc

    n = int(n_samples)
    if n < 3:
        raise ValueError(f'n_samples must be >= 3, got {n}')
    sim = PlantSimulator(PlantConfig(preset=preset, noise_std_c=noise_std_c, seed=seed,
                                     disturbance=disturbance, sample_period_s=sample_period_s))
    es = seed if excitation_seed is None else excitation_seed
    fmax = sim.nonlinearity.f_max_hz
    if excitation == 'multilevel':
        f = exc.multilevel(n - 1, f_low, f_high, levels=levels, hold=hold, seed=es, f_max_hz=fmax)
    elif excitation == 'prbs':
        f = exc.prbs(n - 1, f_low, f_high, hold=hold, seed=es, f_max_hz=fmax)
    else:
        raise ValueError(f"excitation must be 'multilevel' or 'prbs', got {excitation!r}")
    y0 = sim.measurement()
    records, meas = sim.run_open_loop(f)
    y = np.concatenate([[y0], meas])
    p_true = np.array([r.power_w for r in records])
    rng = np.random.default_rng([int(seed), 2])
    p_meas = p_true * (1.0 + float(power_noise_rel) * rng.standard_normal(p_true.size))
    m = sim.model
    k0 = float(getattr(sim.nonlinearity, 'k0_w_per_hz2', float('nan')))
    truth = {'k0': k0, 'a1': m.a1, 'b1': m.b1, 'd': int(m.d), 'product_k0_b1': k0 * m.b1}
    return SyntheticData(frequency_hz=np.asarray(f, dtype=float), temperature_c=y,
                         power_w=p_meas, true_power_w=p_true, truth=truth,
                         sample_period_s=float(sample_period_s), ambient_c=sim.ambient_c,
                         noise_std_c=float(noise_std_c), seed=int(seed))


def identify_synthetic(noise_std_c=0.2, seed=0, *, window=100, data_kwargs=None, **kwargs):
    """Simulate (:func:`synthetic_data`, ``window + 1`` samples) and identify.

    Returns ``(result, data)``; ``kwargs`` go to :func:`identify`.
    """
    n = int(window) + 1 + int(kwargs.get('start', 0))
    data = synthetic_data(noise_std_c, seed, n_samples=n,
                          **(data_kwargs or {}))
    kwargs.setdefault('seed', seed)
    kwargs.setdefault('source', f'synthetic, noise {noise_std_c:g} K, seed {seed}')
    res = identify(data.frequency_hz, data.temperature_c, power_w=data.power_w, window=window,
                   ambient_c=data.ambient_c, sample_period_s=data.sample_period_s, **kwargs)
    return res, data


def errors_vs_truth(result, truth):
    """Relative errors of a1, b1, k0, product and whether d is exact."""
    out = {}
    for key, val in (('k0', result.k0), ('a1', result.a1), ('b1', result.b1),
                     ('product_k0_b1', result.product_k0_b1)):
        t = truth.get(key)
        if t:
            out[key] = (val - t) / abs(t)
    out['d_exact'] = int(result.d) == int(truth['d'])
    return out


__all__ = ['SCALES', 'METHODS', 'DEFAULT_K0', 'IdentificationResult', 'identify',
           'estimate_k0', 'SyntheticData', 'synthetic_data', 'identify_synthetic',
           'errors_vs_truth']
