"""The baseline controllers the commissioned LADRC is scored against, and the
wrappers that give any controller the LADRC's reference path (pure numpy).

- :class:`SmithPredictorPi` (:func:`smith_pi`: IMC-tuned on the identified model)
  and :func:`simc_pi` (Skogestad's SIMC PI as a :class:`~skintrace_control.pid.PidConfig`);
- :class:`Prefiltered`: any controller behind the setpoint prefilter;
- :class:`Referenced`: any controller following the model reference's planned
  trajectory with its feedforward;
- :func:`controller_from_config`: the controller object of any of these
  configurations, of a LadrcConfig or of a PidConfig.

Same interface as :class:`~skintrace_control.ladrc.Ladrc` and
:class:`~skintrace_control.pid.Pid` (``reset``, ``set_applied_power``, ``update``).
"""

from dataclasses import dataclass, replace

from skintrace_plant.thermal import DiscreteFOPDT

from .control_output import make_output as _output
from .ladrc import Ladrc, LadrcConfig
from .model_reference import ModelReference
from .pid import Pid, PidConfig
from .setpoint_filter import SetpointFilter
from .tuning import simc_pid


# --- the Smith-predictor PI --------------------------------------------------------
@dataclass(frozen=True)
class SmithPiConfig:
    """PI around a Smith predictor; ``model`` is the predictor's plant model."""

    kp: float
    ti_s: float
    model: DiscreteFOPDT
    power_min_w: float = 0.0
    power_max_w: float = 1e9
    name: str = 'pi-smith-imc'

    @property
    def sample_period_s(self):
        return self.model.sample_period_s

    def describe(self):
        return {'kp': self.kp, 'ti_s': self.ti_s, 'model': self.model.describe(),
                'power_min_w': self.power_min_w, 'power_max_w': self.power_max_w,
                'name': self.name}


class SmithPredictorPi:
    """The industrial dead-time compensator: PI on ``y + ym(k) - ym(k-d)``.

    ``ym`` is the delay-free model driven by the applied power; the PI
    integrator tracks the applied power (back-calculation with gain 1 per
    sample) so it does not wind up at a limit. Same interface as Ladrc/Pid.
    """

    def __init__(self, config):
        self._config = config
        self.reset(0.0, 0.0)
        self._initialised = False

    @property
    def config(self):
        return self._config

    def reset(self, measurement_c, applied_power_w=0.0, setpoint_c=None, earlier_power_w=()):
        """Bumpless start; ``earlier_power_w`` [W] (oldest first) drives the model's
        history as in :class:`~skintrace_control.dead_time.SmithPredictor`."""
        from collections import deque
        m = self._config.model
        u = float(applied_power_w)
        earlier = [float(p) for p in earlier_power_w]
        self._ym = m.gain_k_per_w * (earlier[0] if earlier else u)
        self._hist = deque([self._ym] * (int(m.d) + 1), maxlen=int(m.d) + 1)
        for p in earlier:
            self._ym = -m.a1 * self._ym + m.b1 * p
            self._hist.append(self._ym)
        self._i = u
        self._u = u
        self._last = None          # (e, v) of the last update
        self._initialised = True

    def set_applied_power(self, applied_power_w):
        self._u = float(applied_power_w)

    def update(self, measurement_c, setpoint_c):
        c = self._config
        m = c.model
        y = float(measurement_c)
        if not self._initialised:
            self.reset(y, 0.0)
        if self._last is not None:
            e_last, v_last = self._last
            # integrator step of the last sample plus tracking of the applied power
            self._i += c.kp * m.sample_period_s / c.ti_s * e_last + (self._u - v_last)
        self._ym = -m.a1 * self._ym + m.b1 * self._u
        self._hist.append(self._ym)          # ym(k-d) ... ym(k)
        yp = y - self._hist[0] + self._ym
        e = float(setpoint_c) - yp
        v = c.kp * e + self._i
        p = min(max(v, c.power_min_w), c.power_max_w)
        self._last = (e, v)
        self._u = p
        return _output(p, v, p != v, c.kp * e, self._i, 0.0, 0.0, (), 0.0, yp)


# --- the setpoint prefilter for any controller ------------------------------------------
class _WrapsConfig:
    """What a configuration that wraps another (``inner``) passes through unchanged."""

    @property
    def sample_period_s(self):
        return self.inner.sample_period_s

    @property
    def name(self):
        return self.inner.name

    @property
    def power_min_w(self):
        return self.inner.power_min_w

    @property
    def power_max_w(self):
        return self.inner.power_max_w


@dataclass(frozen=True)
class PrefilteredConfig(_WrapsConfig):
    """A controller configuration (``inner``: PidConfig, ...) behind the setpoint prefilter
    :class:`~skintrace_control.setpoint_filter.SetpointFilter` (what ``setpoint_lead`` and
    ``setpoint_filter_s`` give the LADRC: the searched PID gets the same freedom)."""

    inner: object
    setpoint_lead: float = 1.0
    setpoint_filter_s: float = 0.0

    def describe(self):
        return dict(self.inner.describe(), setpoint_lead=self.setpoint_lead,
                    setpoint_filter_s=self.setpoint_filter_s)


class Prefiltered:
    """``controller`` fed the prefiltered setpoint; the filter starts at the measurement
    (at the setpoint after a reset with ``setpoint_c``), as in the LADRC."""

    def __init__(self, config):
        self._config = config
        self._inner = controller_from_config(config.inner)
        self._filter = SetpointFilter(config.setpoint_lead, config.setpoint_filter_s,
                                      config.sample_period_s)
        self._started = False

    @property
    def config(self):
        return self._config

    def reset(self, measurement_c, applied_power_w=0.0, setpoint_c=None, earlier_power_w=()):
        self._filter.reset(measurement_c if setpoint_c is None else setpoint_c)
        self._started = True
        return self._inner.reset(measurement_c, applied_power_w, setpoint_c=setpoint_c,
                                 earlier_power_w=earlier_power_w)

    def set_applied_power(self, applied_power_w):
        self._inner.set_applied_power(applied_power_w)

    def update(self, measurement_c, setpoint_c):
        if not self._started:
            self.reset(measurement_c, 0.0)
        return self._inner.update(measurement_c, self._filter.filter(setpoint_c))


# --- the model reference for any controller -------------------------------------------
@dataclass(frozen=True)
class ReferencedConfig(_WrapsConfig):
    """A controller configuration (``inner``: PidConfig) behind the model reference
    :class:`~skintrace_control.model_reference.ModelReference` (what ``reference_tau1_s``,
    ``reference_tau2_s``, ``reference_partial_fraction`` and ``reference_check_samples``
    give the LADRC: the searched PID gets the same planned trajectory and feedforward)."""

    inner: object
    model: DiscreteFOPDT
    tau1_s: float
    tau2_s: float
    partial_fraction: float = 1.0
    check_samples: int = 0
    peak_ratio: float = 0.0

    def describe(self):
        return dict(self.inner.describe(), reference_tau1_s=self.tau1_s,
                    reference_tau2_s=self.tau2_s,
                    reference_partial_fraction=self.partial_fraction,
                    reference_check_samples=self.check_samples,
                    reference_peak_ratio=self.peak_ratio)


class Referenced:
    """``controller`` on the deviation from the model reference's plan, plus its
    feedforward, as :class:`~skintrace_control.ladrc.Ladrc` does with ``reference_tau1_s``.

    The inner controller runs in a shifted power domain ``w = P - u_ff + offset`` (offset
    twice the power range, its own limits wide), so that only the real limits
    ``[power_min_w, power_max_w]`` on P act, through the applied power it is told.
    """

    def __init__(self, config):
        c = config
        self._config = c
        self._lo, self._hi = float(c.inner.power_min_w), float(c.inner.power_max_w)
        span = self._hi - self._lo
        self._off = 2.0 * span + abs(self._lo)
        self._inner = controller_from_config(replace(c.inner, power_min_w=0.0,
                                                     power_max_w=6.0 * span + 4.0 * abs(self._lo)))
        self._ref = ModelReference(c.model, c.tau1_s, c.tau2_s or c.tau1_s, c.partial_fraction,
                                   c.check_samples, self._lo, self._hi, c.peak_ratio)
        self._started = False

    @property
    def config(self):
        return self._config

    def reset(self, measurement_c, applied_power_w=0.0, setpoint_c=None, earlier_power_w=()):
        level = measurement_c if setpoint_c is None else setpoint_c
        self._ref.reset(level, applied_power_w)
        self._uff = 0.0
        self._u = float(applied_power_w)
        self._started = True
        return self._inner.reset(measurement_c, self._u + self._off,
                                 setpoint_c=setpoint_c,
                                 earlier_power_w=[p + self._off for p in earlier_power_w])

    def set_applied_power(self, applied_power_w):
        self._u = float(applied_power_w)
        self._inner.set_applied_power(self._u - self._uff + self._off)

    def update(self, measurement_c, setpoint_c):
        if not self._started:
            self.reset(measurement_c, 0.0)
        y_plan, u_ff = self._ref.step(measurement_c, setpoint_c, self._u)
        out = self._inner.update(float(measurement_c) - y_plan, self._ref.level_c)
        v = out.unlimited_power_w - self._off + u_ff
        lo, hi = self._lo, self._hi
        p = lo if v < lo else (hi if v > hi else v)
        self._uff = u_ff
        self._u = p
        self._inner.set_applied_power(p - u_ff + self._off)
        return _output(p, v, p != v, out.proportional_term_w, out.integral_term_w - self._off,
                           out.derivative_term_w, 0.0, (), 0.0, float('nan'))


def simc_pi(model, power_min_w, power_max_w):
    """SIMC PI (tau_c = theta) of the model, as a :class:`Pid`-ready PidConfig."""
    base = simc_pid(model)
    return replace(base, power_min_w=power_min_w, power_max_w=power_max_w, name='pi-simc')


def smith_pi(model, power_min_w, power_max_w, lambda_s=None):
    """IMC-tuned PI around a Smith predictor on the identified model.

    kc = tau / (K lambda), Ti = max(tau, h / 2), lambda = theta = d h + h / 2 by default.
    """
    k = model.gain_k_per_w
    tau = max(model.time_constant_s, 0.5 * model.sample_period_s)
    lam = lambda_s if lambda_s else model.dead_time_s + 0.5 * model.sample_period_s
    return SmithPiConfig(kp=tau / (k * lam), ti_s=tau, model=model, power_min_w=power_min_w,
                         power_max_w=power_max_w)


def controller_from_config(cfg):
    """Ladrc / Pid / SmithPredictorPi for a config object."""
    if isinstance(cfg, LadrcConfig):
        return Ladrc(cfg)
    if isinstance(cfg, PidConfig):
        return Pid(cfg)
    if isinstance(cfg, SmithPiConfig):
        return SmithPredictorPi(cfg)
    if isinstance(cfg, PrefilteredConfig):
        return Prefiltered(cfg)
    if isinstance(cfg, ReferencedConfig):
        return Referenced(cfg)
    raise ValueError(f'unknown controller configuration {type(cfg).__name__}')
