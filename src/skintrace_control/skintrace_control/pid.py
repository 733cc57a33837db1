"""Discrete PID baseline: derivative on the measurement, back-calculation anti-windup.

Per sample k (h the sample period, e = r - y)::

    P(k) = kp e(k)
    D(k) = a D(k-1) - kp td N / (td + N h) (y(k) - y(k-1)),  a = td / (td + N h)
           (backward-difference derivative of -y with a first-order filter td/N;
           on the measurement, so a setpoint step gives no derivative kick)
    v(k) = P(k) + I(k) + D(k)                 unlimited
    u(k) = clip(v(k), power_min, power_max)   and the ramp limit, if any
    I(k+1) = I(k) + ki h e(k) + kb h (ua(k) - v(k))

where ``ua(k)`` is the power actually applied (``set_applied_power``; the
controller's own u(k) if not called). The back-calculation term drives the
integrator towards the value at which the law gives the applied power, so it
does not grow while the output is saturated. ``kb h`` is capped at 1 (a larger
step over-corrects and makes the tracking loop oscillate).

The integrator holds W (not K s), so changing ki at run time gives no jump;
a change of kp or kd is made bumpless by moving I by the change of the P and D
terms at the last sample.
"""

from dataclasses import dataclass, fields
import math

from .control_output import DEFAULT_POWER_MAX_W, make_output

RETUNABLE = ('kp', 'ki', 'kd', 'power_min_w', 'power_max_w', 'ramp_limit_w_per_s',
             'back_calculation_gain', 'derivative_filter_n')


def _num(name, value, lo=None, strict=False):
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a number, got {value!r}') from None
    if not math.isfinite(x):
        raise ValueError(f'{name} must be finite, got {value!r}')
    if lo is not None and (x < lo or (strict and x == lo)):
        raise ValueError(f'{name} must be {">" if strict else ">="} {lo:g}, got {value!r}')
    return x


@dataclass(frozen=True, kw_only=True)
class PidConfig:
    """PID parameters (keyword-only).

    Parameters
    ----------
    kp : float >= 0
        Proportional gain [W/K].
    ki : float >= 0, optional
        Integral gain [W/(K s)]; or give ``ti_s`` (ki = kp / ti_s).
    kd : float >= 0, optional
        Derivative gain [W s/K]; or give ``td_s`` (kd = kp td_s).
    ti_s, td_s : float, optional
        Integral and derivative times [s] (alternative to ki, kd). After
        construction both pairs are filled in.
    sample_period_s : float > 0
        h [s].
    power_min_w, power_max_w : float
        Output limits [W].
    ramp_limit_w_per_s : float > 0 or None
        Largest output change [W/s].
    back_calculation_gain : float >= 0 or None
        kb [1/s] of the anti-windup; None takes Astrom-Hagglund's 1/Tt with
        Tt = sqrt(ti td) (PID) or ti (PI); 0 switches anti-windup off.
    derivative_filter_n : float > 0
        N of the derivative filter (time constant td / N).
    name : str
        Label.
    """

    kp: float
    ki: float = None
    kd: float = None
    ti_s: float = None
    td_s: float = None
    sample_period_s: float = 10.0
    power_min_w: float = 0.0
    power_max_w: float = DEFAULT_POWER_MAX_W
    ramp_limit_w_per_s: float = None
    back_calculation_gain: float = None
    derivative_filter_n: float = 10.0
    name: str = 'pid'

    def __post_init__(self):
        kp = _num('kp', self.kp, 0.0)
        _num('sample_period_s', self.sample_period_s, 0.0, strict=True)
        if self.ki is not None and self.ti_s is not None:
            if kp == 0 or abs(self.ki - kp / self.ti_s) > 1e-12 * max(abs(self.ki), 1.0):
                raise ValueError('give ki or ti_s, not two different ones')
        if self.ki is None:
            if self.ti_s is None:
                ki = 0.0
            else:
                ti = _num('ti_s', self.ti_s, 0.0, strict=True)
                ki = kp / ti
            object.__setattr__(self, 'ki', ki)
        ki = _num('ki', self.ki, 0.0)
        object.__setattr__(self, 'ti_s', (kp / ki) if ki > 0 else math.inf)
        if self.kd is not None and self.td_s is not None:
            if abs(self.kd - kp * self.td_s) > 1e-12 * max(abs(self.kd), 1.0):
                raise ValueError('give kd or td_s, not two different ones')
        if self.kd is None:
            td = 0.0 if self.td_s is None else _num('td_s', self.td_s, 0.0)
            object.__setattr__(self, 'kd', kp * td)
        kd = _num('kd', self.kd, 0.0)
        object.__setattr__(self, 'td_s', kd / kp if kp > 0 else 0.0)
        lo = _num('power_min_w', self.power_min_w, 0.0)
        hi = _num('power_max_w', self.power_max_w)
        if hi <= lo:
            raise ValueError(f'power_max_w ({hi:g}) must be > power_min_w ({lo:g})')
        if self.ramp_limit_w_per_s is not None:
            _num('ramp_limit_w_per_s', self.ramp_limit_w_per_s, 0.0, strict=True)
        if self.back_calculation_gain is not None:
            _num('back_calculation_gain', self.back_calculation_gain, 0.0)
        _num('derivative_filter_n', self.derivative_filter_n, 0.0, strict=True)

    @property
    def tracking_gain_per_sample(self):
        """kb h actually used, capped at 1 (module doc)."""
        if self.back_calculation_gain is not None:
            kb = self.back_calculation_gain
        elif self.ki == 0:
            kb = 0.0
        else:
            tt = math.sqrt(self.ti_s * self.td_s) if self.td_s > 0 else self.ti_s
            kb = 1.0 / tt
        return min(kb * self.sample_period_s, 1.0)

    def describe(self):
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out['tracking_gain_per_sample'] = self.tracking_gain_per_sample
        return out


class Pid:
    """The baseline PID; same interface as :class:`~skintrace_control.ladrc.Ladrc`."""

    def __init__(self, config):
        if not isinstance(config, PidConfig):
            raise ValueError(f'config must be a PidConfig, got {type(config).__name__}')
        self._config = config
        self._kb_h = config.tracking_gain_per_sample   # kb h of this configuration
        self._initialised = False
        self._i = 0.0
        self._d = 0.0
        self._y_prev = 0.0
        self._pending = None   # (e, v) of the last update, for the integrator step
        self._u_applied = 0.0
        self._last_p = 0.0

    @property
    def config(self):
        return self._config

    @property
    def integrator_w(self):
        """Integrator state I [W]."""
        return self._i

    def reset(self, measurement_c, applied_power_w=0.0, setpoint_c=None, earlier_power_w=()):
        """Start bumplessly: I = applied power, D = 0, y(k-1) = measurement.

        ``earlier_power_w`` (the powers before the last interval) is accepted for
        the controllers' common interface; a PID has no model to fill with it.

        With ``setpoint_c`` given, I = applied - kp (r - y), so that the next
        output at the same error equals the applied power (no proportional kick).
        """
        self._y_prev = _num('measurement_c', measurement_c)
        self._i = _num('applied_power_w', applied_power_w)
        if setpoint_c is not None:
            self._i -= self._config.kp * (_num('setpoint_c', setpoint_c) - self._y_prev)
        self._u_applied = self._i
        self._d = 0.0
        self._pending = None
        self._last_p = 0.0
        self._initialised = True

    def set_applied_power(self, applied_power_w):
        p = float(applied_power_w)
        if p - p != 0.0:   # NaN or inf
            raise ValueError(f'applied_power_w must be finite, got {applied_power_w!r}')
        self._u_applied = p

    def update(self, measurement_c, setpoint_c):
        y = float(measurement_c)
        r = float(setpoint_c)
        if y - y != 0.0 or r - r != 0.0:   # NaN or inf
            raise ValueError(f'measurement_c and setpoint_c must be finite, got {measurement_c!r}, '
                             f'{setpoint_c!r}')
        if not self._initialised:
            self.reset(y, 0.0)
        c = self._config
        h = c.sample_period_s
        if self._pending is not None:
            e_prev, v_prev = self._pending
            self._i += c.ki * h * e_prev + self._kb_h * (self._u_applied - v_prev)
        e = r - y
        p_term = c.kp * e
        if c.kd > 0:
            td, n = c.td_s, c.derivative_filter_n
            a = td / (td + n * h)
            self._d = a * self._d - c.kp * td * n / (td + n * h) * (y - self._y_prev)
        else:
            self._d = 0.0
        self._y_prev = y
        v = p_term + self._i + self._d
        lo, hi = c.power_min_w, c.power_max_w
        u = lo if v < lo else (hi if v > hi else v)
        if c.ramp_limit_w_per_s is not None:
            step = c.ramp_limit_w_per_s * h
            u = min(max(u, self._u_applied - step), self._u_applied + step)
        self._pending = (e, v)
        self._last_p = p_term
        i_term = self._i
        self._u_applied = u
        return make_output(u, v, u != v, p_term, i_term, self._d, 0.0, (), math.nan, math.nan)

    def retune(self, **changes):
        """Change gains or limits at run time, bumplessly (module doc)."""
        bad = sorted(set(changes) - set(RETUNABLE))
        if bad:
            raise ValueError(f'cannot retune {", ".join(bad)} at run time (only '
                             f'{", ".join(RETUNABLE)})')
        old = self._config
        ch = dict(changes)
        # ki and kd are kept as gains (a new kp does not change them unless given)
        args = {f.name: getattr(old, f.name) for f in fields(old)}
        args.update(ti_s=None, td_s=None)
        args.update(ch)
        new = PidConfig(**args)
        if self._initialised and self._pending is not None:
            e_prev, v_prev = self._pending
            new_p = new.kp * e_prev
            scale = (new.kd / old.kd) if old.kd > 0 else 0.0
            new_d = self._d * scale
            self._i += (self._last_p - new_p) + (self._d - new_d)
            self._d = new_d
            self._last_p = new_p
            self._pending = (e_prev, new_p + self._i + new_d)
        self._config = new
        self._kb_h = new.tracking_gain_per_sample


__all__ = ['Pid', 'PidConfig']
