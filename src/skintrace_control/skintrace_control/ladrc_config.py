"""Configuration of one discrete LADRC: :class:`LadrcConfig` and its validation.

Units: temperatures in degC, power in W, time in s; ``b0`` in K/(W s^order)
(K/(W s) for order 1, K/(W s^2) for order 2), omega_c and omega_o in rad/s.
"""

from dataclasses import dataclass, fields
import math

from skintrace_plant.thermal import DiscreteFOPDT

from .control_output import DEFAULT_POWER_MAX_W
from .dead_time import DEAD_TIME_HANDLING, DeadTimeHandling

#: Fields that :meth:`skintrace_control.ladrc.Ladrc.retune` may change at run time.
RETUNABLE = ('omega_c', 'omega_o', 'b0', 'power_min_w', 'power_max_w', 'ramp_limit_w_per_s',
             'setpoint_lead', 'setpoint_filter_s')


def finite(name, value, positive=False, allow_zero=True):
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a number, got {value!r}') from None
    if not math.isfinite(x):
        raise ValueError(f'{name} must be finite, got {value!r}')
    if positive and (x < 0 or (x == 0 and not allow_zero)):
        raise ValueError(f'{name} must be > 0, got {value!r}' if not allow_zero
                         else f'{name} must be >= 0, got {value!r}')
    return x


@dataclass(frozen=True, kw_only=True)
class LadrcConfig:
    """Everything that defines one LADRC (keyword-only).

    Parameters
    ----------
    order : {1, 2}
        Order of the ESO's integrator chain.
    omega_c : float > 0
        Controller bandwidth [rad/s] (order 1: kp = omega_c; order 2:
        kp = omega_c^2, kd = 2 omega_c).
    omega_o : float > 0
        Observer bandwidth [rad/s]; ESO poles at exp(-omega_o h).
    b0 : float > 0
        Input gain of the ESO model [K/(W s^order)].
    sample_period_s : float > 0
        Sample period h [s].
    dead_time_handling : DeadTimeHandling or {'none', 'delayed_input', 'smith'}
        Which :mod:`skintrace_control.dead_time` strategy the controller uses;
        stored as the name.
    delay_samples : int >= 0
        Known dead time d [samples] (not counting the one sample of the hold);
        used by 'delayed_input' and 'smith'.
    power_min_w, power_max_w : float
        Limits of the power request [W].
    ramp_limit_w_per_s : float > 0 or None
        Largest change of the power request [W/s], None for no limit.
    model : DiscreteFOPDT or None
        Plant model of the Smith predictor (required for 'smith'; its d must
        equal ``delay_samples`` and its sample period ``sample_period_s``).
    predictor_filter_s : float >= 0
        Time constant Tf [s] of a first-order low-pass on the Smith
        predictor's model error ``y - ym(k-d)`` (a filtered Smith predictor);
        0 (default) is the plain Smith predictor. Only used by 'smith'.
    setpoint_lead : float > 0
        Share of a setpoint step the law sees at once, the lead of the setpoint
        prefilter :class:`~skintrace_control.setpoint_filter.SetpointFilter`
        (the reference path of a two-degree-of-freedom controller); 1 (default)
        is no prefilter.
    setpoint_filter_s : float >= 0
        Time constant of that prefilter [s]; 0 (default) is no prefilter.
    reference_tau1_s : float >= 0
        The model-based reference path
        (:class:`~skintrace_control.model_reference.ModelReference`): time constant
        of the first lag of its reference filter [s]; the law then acts on the
        deviation from the planned trajectory and adds the planned power. 0
        (default): no model reference (needs ``model``; excludes the prefilter).
    reference_tau2_s : float >= 0
        Time constant of the second lag [s]; 0: equal to ``reference_tau1_s``.
    reference_partial_fraction : float in (0, 1]
        Share of a setpoint step the plan aims at until its check [-] (1: all).
    reference_check_samples : int >= 0
        Samples of response after the model's dead time at which the plan is
        checked against the measurement (gain and delay +-1 refitted); 0: no check.
    reference_peak_ratio : float >= 1, or 0
        The planned power stays within ``(ratio - 1) |hold|`` of the power that
        holds the target (2: between 0 and twice it for a rise); 0: only the limits.
    reference_ambient_c : float or None
        The pipe's rest temperature without heating on the design model [degC]: a
        fresh start (a reset without a setpoint) then plans from the model's power
        for the start temperature, not from the converter's report (which, at a cold
        start, is the converter's floor: it never heated the pipe). None, or below
        -273.15 (the node parameter's "not given"): the reported power.
    name : str
        Label for logs and reports.
    """

    order: int = 1
    omega_c: float
    omega_o: float
    b0: float
    sample_period_s: float = 10.0
    dead_time_handling: str = 'none'
    delay_samples: int = 6
    power_min_w: float = 0.0
    power_max_w: float = DEFAULT_POWER_MAX_W
    ramp_limit_w_per_s: float = None
    model: DiscreteFOPDT = None
    predictor_filter_s: float = 0.0
    setpoint_lead: float = 1.0
    setpoint_filter_s: float = 0.0
    reference_tau1_s: float = 0.0
    reference_tau2_s: float = 0.0
    reference_partial_fraction: float = 1.0
    reference_check_samples: int = 0
    reference_peak_ratio: float = 0.0
    reference_ambient_c: float = None
    name: str = ''

    def __post_init__(self):
        if self.order not in (1, 2):
            raise ValueError(f'order must be 1 or 2, got {self.order!r}')
        for key in ('omega_c', 'omega_o', 'b0', 'sample_period_s'):
            finite(key, getattr(self, key), positive=True, allow_zero=False)
        # a DeadTimeHandling member or its name; stored as the plain name (JSON, YAML, logs)
        object.__setattr__(self, 'dead_time_handling',
                           DeadTimeHandling.parse(self.dead_time_handling).value)
        if int(self.delay_samples) != self.delay_samples or self.delay_samples < 0:
            raise ValueError(f'delay_samples must be an integer >= 0, got {self.delay_samples!r}')
        lo = finite('power_min_w', self.power_min_w)
        hi = finite('power_max_w', self.power_max_w)
        if lo < 0:
            raise ValueError(f'power_min_w must be >= 0 (a heater cannot cool), got {lo!r}')
        if hi <= lo:
            raise ValueError(f'power_max_w ({hi:g}) must be > power_min_w ({lo:g})')
        if self.ramp_limit_w_per_s is not None:
            finite('ramp_limit_w_per_s', self.ramp_limit_w_per_s, positive=True, allow_zero=False)
        finite('predictor_filter_s', self.predictor_filter_s, positive=True)
        finite('setpoint_lead', self.setpoint_lead, positive=True, allow_zero=False)
        finite('setpoint_filter_s', self.setpoint_filter_s, positive=True)
        finite('reference_tau1_s', self.reference_tau1_s, positive=True)
        finite('reference_tau2_s', self.reference_tau2_s, positive=True)
        frac = finite('reference_partial_fraction', self.reference_partial_fraction)
        if not 0.0 < frac <= 1.0:
            raise ValueError(f'reference_partial_fraction must lie in (0, 1], got {frac!r}')
        if (int(self.reference_check_samples) != self.reference_check_samples
                or self.reference_check_samples < 0):
            raise ValueError(f'reference_check_samples must be an integer >= 0, got '
                             f'{self.reference_check_samples!r}')
        amb = self.reference_ambient_c
        if amb is not None:
            amb = finite('reference_ambient_c', amb)
            object.__setattr__(self, 'reference_ambient_c', amb if amb >= -273.15 else None)
        peak = finite('reference_peak_ratio', self.reference_peak_ratio)
        if peak != 0.0 and peak < 1.0:
            raise ValueError(f'reference_peak_ratio must be 0 (no band) or >= 1, got {peak!r}')
        if self.reference_tau1_s > 0:
            if not isinstance(self.model, DiscreteFOPDT):
                raise ValueError('reference_tau1_s > 0 (the model reference) needs '
                                 'model=DiscreteFOPDT(...)')
            if self.setpoint_filter_s > 0 and self.setpoint_lead != 1.0:
                raise ValueError('the setpoint prefilter (setpoint_lead, setpoint_filter_s) and '
                                 'the model reference (reference_tau1_s) are two reference '
                                 'paths: use one')
        if self.dead_time_handling == 'smith':
            if not isinstance(self.model, DiscreteFOPDT):
                raise ValueError("dead_time_handling 'smith' needs model=DiscreteFOPDT(...)")
            if int(self.model.d) != int(self.delay_samples):
                raise ValueError(f'model.d ({self.model.d}) must equal delay_samples '
                                 f'({self.delay_samples})')
            if abs(self.model.sample_period_s - self.sample_period_s) > 1e-12 * self.sample_period_s:
                raise ValueError(f'model.sample_period_s ({self.model.sample_period_s:g} s) must equal '
                                 f'sample_period_s ({self.sample_period_s:g} s)')
        if self.model is not None and self.reference_tau1_s > 0 and (
                abs(self.model.sample_period_s - self.sample_period_s)
                > 1e-12 * self.sample_period_s):
            raise ValueError(f'model.sample_period_s ({self.model.sample_period_s:g} s) must equal '
                             f'sample_period_s ({self.sample_period_s:g} s)')
        if self.model is not None and not isinstance(self.model, DiscreteFOPDT):
            raise ValueError(f'model must be a DiscreteFOPDT or None, got {type(self.model).__name__}')

    @property
    def kp(self):
        """Proportional gain of the law on (r - z1) [1/s^order]."""
        return self.omega_c if self.order == 1 else self.omega_c ** 2

    @property
    def kd(self):
        """Gain on z2 (order 2 only, 2 omega_c) [1/s]."""
        return 0.0 if self.order == 1 else 2.0 * self.omega_c

    @property
    def observer_pole(self):
        """beta = exp(-omega_o h) (Eq. 39)."""
        return math.exp(-self.omega_o * self.sample_period_s)

    def describe(self):
        """Plain dict (model flattened) for logs, JSON and reports."""
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name != 'model'}
        out['model'] = None if self.model is None else self.model.describe()
        out['observer_pole'] = self.observer_pole
        return out


__all__ = ['LadrcConfig', 'RETUNABLE', 'DEAD_TIME_HANDLING', 'DeadTimeHandling', 'finite']
