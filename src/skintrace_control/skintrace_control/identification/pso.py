"""Standard (global-best) particle swarm optimisation, vectorised over the particles.

The update is the inertia-weight PSO of Shi and Eberhart, the "standard PSO"
the paper names (Sec. 4.1), in coordinates scaled to the unit box
``[0, 1]^dim`` of the search bounds:

    w(t)  = w_start - (w_start - w_end) t / N_max          (paper: 0.9 - 0.5 t / N_max)
    v    <- w(t) v + c1 r1 (pbest - x) + c2 r2 (gbest - x),  r1, r2 ~ U(0, 1) per coordinate
    v    <- clip(v, -v_max, v_max)                          (velocity clamp)
    x    <- clip(x + v, 0, 1)                               (positions stay in the box)

Each iteration calls the objective once with all particles' positions (an
``(n, dim)`` array in the caller's units) and expects ``n`` costs back.

Stopping: after ``iterations`` updates (N_max), or earlier at the search
precision: when the personal-best costs of all particles lie within
``precision * cost_scale`` of the global best, i.e. the swarm can no longer
tell its members apart at that resolution. ``cost_scale`` is supplied by the
caller; identification passes the residual variance J/L (the noise level
the data allow), so the paper's ``precision = 0.01`` reads "every particle's
best fit is within 1 % of the noise variance of the swarm's best". Checked
on the paper's scenario, the stop lands within 0.005 sigma^2 of the cost a
full N_max = 1000 run reaches, after 130-180 iterations. Without a
``cost_scale`` the scale is ``|best cost|`` (a relative spread). The paper
gives "search precision 0.01" without saying of what; a precision on the
raw cost would depend on the units and the noise, one on the swarm's extent
in the search box on how wide the box was drawn (and, tried here, a 1 %
agreement of the positions stops at 70-95 iterations, 0.3-0.5 sigma^2 short
of the optimum). 0 disables the rule (all N_max iterations).
"""

from dataclasses import asdict, dataclass, replace
import time

import numpy as np


@dataclass(frozen=True)
class PSOSettings:
    """Settings of the standard PSO.

    Parameters
    ----------
    particles : int >= 2
        Swarm size N.
    iterations : int >= 1
        Largest number of swarm updates N_max.
    w_start, w_end : float
        Inertia weight at t = 0 and (extrapolated) at t = N_max.
    c1, c2 : float >= 0
        Cognitive and social acceleration factors.
    velocity_clamp : float > 0
        Largest step per iteration, as a fraction of each search range.
    precision : float >= 0
        Swarm-extent stop (see module doc); 0 runs all iterations.
    name : str
        Label reported with results.
    """

    particles: int = 20
    iterations: int = 1000
    w_start: float = 0.9
    w_end: float = 0.4
    c1: float = 0.15
    c2: float = 0.15
    velocity_clamp: float = 0.2
    precision: float = 0.01
    name: str = 'paper'

    def __post_init__(self):
        if int(self.particles) != self.particles or self.particles < 2:
            raise ValueError(f'particles must be an integer >= 2, got {self.particles!r}')
        if int(self.iterations) != self.iterations or self.iterations < 1:
            raise ValueError(f'iterations must be an integer >= 1, got {self.iterations!r}')
        for name in ('w_start', 'w_end', 'c1', 'c2', 'precision'):
            v = float(getattr(self, name))
            if not np.isfinite(v) or v < 0:
                raise ValueError(f'{name} must be finite and >= 0, got {v!r}')
        if not (0 < float(self.velocity_clamp) <= 1):
            raise ValueError(f'velocity_clamp must lie in (0, 1], got {self.velocity_clamp!r}')

    def with_(self, **changes):
        return replace(self, **changes)

    def to_dict(self):
        return asdict(self)


#: The paper's settings (Sec. 4.1): 20 particles, w = 0.9 - 0.5 t / N_max,
#: c1 = c2 = 0.15, precision 0.01, N_max = 1000. Velocity clamp: 20 % of the range.
PAPER_PSO = PSOSettings()
#: Same swarm and schedule with the usual acceleration factors c1 = c2 = 1.49445
#: (Eberhart and Shi 2000): converges in far fewer iterations.
STANDARD_PSO = PSOSettings(c1=1.49445, c2=1.49445, name='standard')
PSO_PRESETS = {'paper': PAPER_PSO, 'standard': STANDARD_PSO}


def pso_settings(name_or_settings=None, **overrides):
    """A :class:`PSOSettings` from a preset name ('paper', 'standard') or an instance."""
    if name_or_settings is None:
        s = PAPER_PSO
    elif isinstance(name_or_settings, PSOSettings):
        s = name_or_settings
    elif name_or_settings in PSO_PRESETS:
        s = PSO_PRESETS[name_or_settings]
    else:
        raise ValueError(f'unknown PSO settings {name_or_settings!r}; choose one of '
                         f'{", ".join(PSO_PRESETS)}')
    overrides = {k: v for k, v in overrides.items() if v is not None}
    return s.with_(**overrides) if overrides else s


@dataclass
class PSOResult:
    """Outcome of :func:`pso_minimise`."""

    x: np.ndarray            # best position, caller's units
    cost: float              # its cost
    iterations: int          # swarm updates done
    evaluations: int         # objective calls x particles
    converged: bool          # stopped on the precision rule
    seconds: float
    history: np.ndarray      # best cost after each iteration (index 0: initial swarm)


def _scale_function(cost_scale):
    """The precision stop's unit as a function of the best cost (see :func:`pso_minimise`)."""
    if cost_scale is None:
        def scale_of(g):
            return abs(g)
    elif callable(cost_scale):
        scale_of = cost_scale
    else:
        def scale_of(g, _s=float(cost_scale)):
            return _s
    return scale_of


def pso_minimise(objective, lower, upper, settings=PAPER_PSO, seed=0, progress=None,
                 cost_scale=None):
    """Minimise ``objective`` over the box ``[lower, upper]`` with the standard PSO.

    Parameters
    ----------
    objective : callable
        ``objective(X) -> costs`` for ``X`` of shape ``(n, dim)`` in the caller's
        units; returns shape ``(n,)``. Non-finite costs count as +inf.
    lower, upper : array_like, shape (dim,)
        Search box.
    settings : PSOSettings
        Swarm settings.
    seed : int or numpy.random.Generator
        Random stream (initial swarm and r1, r2).
    progress : callable, optional
        ``progress(t, n_max, best_cost)``, called every 50 iterations and at the end.
    cost_scale : float or callable, optional
        Unit of the precision stop: a number, or ``cost_scale(best_cost)``;
        default ``|best_cost|``.

    Returns
    -------
    PSOResult
    """
    t0 = time.perf_counter()
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    if lo.shape != hi.shape or lo.ndim != 1 or not np.all(hi > lo):
        raise ValueError(f'bounds must be 1-D with upper > lower, got {lower!r}, {upper!r}')
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    n, dim = int(settings.particles), lo.size
    span = hi - lo
    vmax = float(settings.velocity_clamp)
    c1, c2 = float(settings.c1), float(settings.c2)
    w0, w1 = float(settings.w_start), float(settings.w_end)
    n_max = int(settings.iterations)
    prec = float(settings.precision)

    def cost(xu):
        f = np.asarray(objective(lo + xu * span), dtype=float).reshape(n)
        return np.where(np.isfinite(f), f, np.inf)

    x = rng.random((n, dim))
    v = rng.uniform(-vmax, vmax, (n, dim))
    f = cost(x)
    pbest, pcost = x.copy(), f.copy()
    ib = int(np.argmin(pcost))
    gbest, gcost = pbest[ib].copy(), float(pcost[ib])
    history = np.empty(n_max + 1)
    history[0] = gcost
    converged = False
    scale_of = _scale_function(cost_scale)
    d1 = np.empty((n, dim))
    d2 = np.empty((n, dim))
    block = 128
    t = 0
    for t in range(n_max):
        if t % block == 0:   # random numbers for the next iterations in one draw
            rnd = rng.random((min(block, n_max - t), 2, n, dim))
            rnd[:, 0] *= c1
            rnd[:, 1] *= c2
        r = rnd[t % block]
        v *= w0 - (w0 - w1) * t / n_max
        np.subtract(pbest, x, out=d1)
        d1 *= r[0]
        np.subtract(gbest, x, out=d2)
        d2 *= r[1]
        v += d1
        v += d2
        np.minimum(v, vmax, out=v)
        np.maximum(v, -vmax, out=v)
        x += v
        np.minimum(x, 1.0, out=x)
        np.maximum(x, 0.0, out=x)
        f = cost(x)
        better = f < pcost
        if better.any():
            pbest[better] = x[better]
            pcost[better] = f[better]
            ib = int(np.argmin(pcost))
            if pcost[ib] < gcost:
                gcost = float(pcost[ib])
                gbest = pbest[ib].copy()
        history[t + 1] = gcost
        if progress is not None and (t + 1) % 50 == 0:
            progress(t + 1, n_max, gcost)
        if prec > 0 and np.max(pcost) - gcost <= prec * scale_of(gcost):
            converged = True
            break
    done = t + 1
    if progress is not None:
        progress(done, n_max, gcost)
    return PSOResult(x=lo + gbest * span, cost=gcost, iterations=done,
                     evaluations=n * (done + 1), converged=converged,
                     seconds=time.perf_counter() - t0, history=history[:done + 1].copy())


__all__ = ['PSOSettings', 'PAPER_PSO', 'STANDARD_PSO', 'PSO_PRESETS', 'pso_settings',
           'PSOResult', 'pso_minimise']
