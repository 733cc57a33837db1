"""The commissioning experiment: a designed excitation of an unknown pipe (pure).

:class:`Experiment` is a per-sample state machine, fed the measured
temperature y(k) [degC] and answering the supply frequency f(k) [Hz] to hold
over ``[t_k, t_k + h)``. The ``exciter`` node is its thin ROS shell (it takes
the controller's and the commander's place for the experiment).

Phases:

``step``
    A first step to ``step_fraction * f_max`` from sample 0. It ends, at
    least 13 samples after the response began, when the response has levelled
    off (the mean of the last 3 samples moved by less than 3 % of the rise
    against the 3 before), or after ``max_step_samples``. When the rise
    reaches 60 % of the room below the limit the frequency drops by 1/sqrt(2)
    (half the power of a square law), at 85 % to 0 Hz, before the dead time
    lets it climb further. No response of more
    than ``response_threshold_k`` within ``no_response_samples`` aborts ("the
    plant does not respond": a disconnected sensor or heater).
``fit``
    A first-order-plus-dead-time model in u = f^2 (the square law assumed only
    for designing the signal) is fitted to the step
    (:func:`skintrace_control.identification.identify`, least squares): gain
    K_u [K/Hz^2], time constant, delay.
``excite`` (open loop)
    A multi-level signal in u: four levels ``u_hi x (0.35, 0.6, 0.8, 1)``,
    never the same twice in a row, each held ``hold`` samples, with ``u_hi``
    the input whose steady rise, with the gain 30 % above the fitted one,
    stays ``margin_k`` below the limit. ``hold = clamp(round(2.5 tau/h) + 1,
    3, 20)`` shows both the transient and a nearly steady level.
``excite`` (closed loop)
    A conservative PI on the fitted model (SIMC with tau_c = 3 theta) holds
    ``min(setpoint, limit - margin - 3 K)``; a PRBS dither of +-15 % of the
    holding input, bit length ``hold``, is added to its output; the input
    stays below ``u_hi``.
``done`` / ``aborted``
    0 Hz. ``aborted`` when the measured temperature reached
    ``max_temperature_c`` (the converter goes to 0 Hz at once) or the plant did
    not respond; ``reason`` says which.

Everything is deterministic for a given seed.
"""

from dataclasses import dataclass
import math

import numpy as np

EXPERIMENTS = ('open_loop', 'closed_loop')
#: Samples at 0 Hz before the first step (so that the step is a step in the record).
BASELINE_SAMPLES = 2


@dataclass(frozen=True)
class ExperimentConfig:
    """What the engineer tells the experiment.

    Parameters
    ----------
    kind : {'open_loop', 'closed_loop'}
    sample_period_s : float > 0
        h [s].
    f_max_hz : float > 0
        Converter limit [Hz].
    setpoint_c : float
        Operating temperature the model is wanted for [degC].
    max_temperature_c : float
        Limit the measured temperature must not reach [degC].
    max_samples : int
        Length of the experiment [samples].
    step_fraction : float in (0, 1]
        First step as a fraction of f_max.
    margin_k : float >= 0
        Room kept below the limit by the design [K].
    seed : int
        Level order and dither.
    """

    kind: str = 'open_loop'
    sample_period_s: float = 10.0
    f_max_hz: float = 300.0
    setpoint_c: float = 80.0
    max_temperature_c: float = 90.0
    max_samples: int = 150
    step_fraction: float = 0.25
    margin_k: float = 3.0
    response_threshold_k: float = 1.5
    no_response_samples: int = 40
    max_step_samples: int = 70
    seed: int = 0

    def __post_init__(self):
        if self.kind not in EXPERIMENTS:
            raise ValueError(f'experiment must be one of {", ".join(EXPERIMENTS)}, got {self.kind!r}')
        for k in ('sample_period_s', 'f_max_hz'):
            v = getattr(self, k)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f'{k} must be > 0, got {v!r}')
        if not (0 < self.step_fraction <= 1):
            raise ValueError(f'step_fraction must be in (0, 1], got {self.step_fraction!r}')
        if not self.max_temperature_c > self.setpoint_c:
            raise ValueError(f'max_temperature_c ({self.max_temperature_c:g} C) must be above the '
                             f'setpoint ({self.setpoint_c:g} C)')
        if int(self.max_samples) < 30:
            raise ValueError(f'max_samples must be >= 30, got {self.max_samples!r}')


class Experiment:
    """See the module doc. ``update(y)`` once per sample returns f(k) [Hz]."""

    def __init__(self, config):
        self.cfg = config
        self.k = 0
        self.phase = 'step'
        self.reason = ''
        self.y = []
        self.f = []
        self.y0 = None
        self.k_response = None
        self.step_model = None
        self.design = {}
        self._rng = np.random.default_rng([int(config.seed), 11])
        self._schedule = None
        self._pi = None
        self._scale = 1.0
        self.f_step = config.step_fraction * config.f_max_hz
        self.f_now = self.f_step

    @property
    def finished(self):
        return self.phase in ('done', 'aborted')

    def _abort(self, reason):
        self.phase = 'aborted'
        self.reason = reason
        return 0.0

    def update(self, y):
        """Measured temperature y(k) [degC] -> frequency f(k) [Hz]."""
        c = self.cfg
        y = float(y)
        if not math.isfinite(y):
            self.y.append(y)
            f = self._abort(f'the temperature measurement is not a number at sample {self.k}')
            self.f.append(f)
            self.k += 1
            return f
        self.y.append(y)
        if self.y0 is None:
            self.y0 = y
        if self.finished:
            f = 0.0
        elif y >= c.max_temperature_c:
            f = self._abort(f'the temperature reached the limit max_temperature_c '
                            f'{c.max_temperature_c:g} C ({y:.2f} C at sample {self.k}); '
                            f'converter set to 0 Hz')
        elif self.k >= c.max_samples - 1:
            self.phase = 'done'
            f = 0.0
        elif self.phase == 'step':
            f = self._step_phase(y)
        else:
            f = self._excite(y)
        f = min(max(float(f), 0.0), c.f_max_hz)
        self.f.append(f)
        self.k += 1
        return f

    # --- the first step --------------------------------------------------------
    def _room_k(self):
        return self.cfg.max_temperature_c - self.cfg.margin_k - self.y0

    def _step_phase(self, y):
        c = self.cfg
        k = self.k
        rise = y - self.y0
        ys = self.y
        if k < BASELINE_SAMPLES:
            return 0.0
        if self.k_response is None:
            if (len(ys) >= BASELINE_SAMPLES + 2 and rise > c.response_threshold_k
                    and ys[-2] - self.y0 > c.response_threshold_k):
                self.k_response = k - 1
            elif k >= c.no_response_samples:
                return self._abort(
                    f'the plant does not respond: the temperature rose by {rise:.2f} K in {k} '
                    f'samples at {self.f_step:.0f} Hz (disconnected sensor or heater?)')
            return self.f_step
        if rise >= 0.6 * self._room_k() and self.f_now == self.f_step:
            # close to the limit: halve the power (square law) while the fit gets its data
            self.f_now = self.f_step / math.sqrt(2.0)
            self.design['step_cut'] = f'at sample {k}: rise {rise:.1f} K'
        if rise >= 0.85 * self._room_k():
            self.f_now = 0.0
        end = False
        long_enough = k >= self.k_response + 13
        if self.f_now != self.f_step and long_enough:
            end = True
            self.design['step_end'] = 'limit room'
        elif k - self.k_response >= 5 and long_enough:
            a = np.mean(ys[-3:])
            b = np.mean(ys[-6:-3])
            if abs(a - b) < 0.03 * max(rise, c.response_threshold_k):
                end = True
                self.design['step_end'] = 'levelled off'
        if k >= c.max_step_samples:
            end = True
            self.design['step_end'] = 'max step samples'
        if not end:
            return self.f_now
        self._fit_step()
        if self.finished:
            return 0.0
        return self._excite(y)

    def _fit_step(self):
        from .identification import identify
        c = self.cfg
        y = np.asarray(self.y, dtype=float)
        f = np.asarray(self.f + [self.f_step], dtype=float)[:y.size - 1]
        n = y.size
        try:
            res = identify(f, y, scale='normalised', method='lsq', window=n - 1,
                           d_range=(0, max(1, min(20, self.k_response + 1))),
                           ambient_c=self.y0, sample_period_s=c.sample_period_s, warmup=0)
        except ValueError as exc:
            self._abort(f'the first step could not be fitted: {exc}')
            return
        k_u = res.product_k0_b1 / (1.0 + res.a1)
        if not (k_u > 0 and math.isfinite(k_u)):
            self._abort('the first step shows no positive gain: the plant does not respond')
            return
        tau_s = res.time_constant_s
        self.step_model = {'gain_k_per_hz2': k_u, 'a1': res.a1, 'd': int(res.d),
                           'time_constant_s': tau_s, 'rmse_k': res.rmse}
        room = self._room_k()
        u_max = c.f_max_hz ** 2
        u_hi = min(room / (1.3 * k_u), 0.95 * u_max)
        if u_hi <= 0:
            self._abort('no room below max_temperature_c for an experiment')
            return
        hold = int(min(20, max(3, round(2.5 * tau_s / c.sample_period_s) + 1)))
        self.design.update(u_hi_hz2=u_hi, f_hi_hz=math.sqrt(u_hi), hold_samples=hold,
                           step_samples=self.k + 1, f_step_hz=self.f_step)
        if c.kind == 'open_loop':
            levels = u_hi * np.array([0.35, 0.6, 0.8, 1.0])
            n_blocks = -(-(c.max_samples - self.k) // hold) + 1
            idx = [int(self._rng.integers(4))]
            for _ in range(n_blocks - 1):
                idx.append((idx[-1] + int(self._rng.integers(1, 4))) % 4)
            self._schedule = np.repeat(np.sqrt(levels[idx]), hold)
            self._u_top = float(np.sqrt(levels[-1])) ** 2
            self._top_seen = None
            self._pos = 0
            self.design['levels_hz'] = [float(v) for v in np.sqrt(levels)]
        else:
            theta = res.d * c.sample_period_s + 0.5 * c.sample_period_s
            tc = 3.0 * theta
            kc = tau_s / (k_u * (tc + theta))
            ti = max(min(tau_s, 4.0 * (tc + theta)), c.sample_period_s)
            r = min(c.setpoint_c, c.max_temperature_c - c.margin_k - 3.0)
            u_hold = (r - self.y0) / k_u
            self._pi = {'kc': kc, 'ti': ti, 'r': r, 'i': min(max(u_hold, 0.0), u_hi),
                        'dither': 0.15 * max(u_hold, 0.0), 'hold': hold, 'bit': 1.0,
                        'u_hi': u_hi}
            self.design.update(pi_kc=kc, pi_ti_s=ti, hold_setpoint_c=r,
                               dither_hz2=self._pi['dither'])
        self.phase = 'excite'

    # --- the designed signal ------------------------------------------------------
    def _excite(self, y):
        if self._pi is None:
            hold = self.design['hold_samples']
            cur = float(self._schedule[min(self._pos, self._schedule.size - 1)]) ** 2
            if self._pos % hold == 0 and cur == self._u_top and self._top_seen is None:
                # the top level starts: its full effect is seen d + hold + 3 tau samples later
                sm = self.step_model
                self._top_seen = self.k + hold + sm['d'] + int(math.ceil(
                    3.0 * sm['time_constant_s'] / self.cfg.sample_period_s))
            if (self._pos % hold == 0 and self._top_seen is not None
                    and self.k >= self._top_seen):
                # the hottest sample since then leaves more than 30 % of the room unused:
                # the square law overrated the gain; raise every level by 30 % (once per look)
                peak = max(self.y) - self.y0
                u_max = 0.95 * self.cfg.f_max_hz ** 2
                if peak < 0.7 * self._room_k() and self._scale * self._u_top < u_max:
                    self._scale = min(self._scale * 1.3, u_max / self._u_top)
                    self.design['level_scale'] = self._scale
                self._top_seen = None
            u = float(self._schedule[min(self._pos, self._schedule.size - 1)]) ** 2 * self._scale
            self._pos += 1
            return math.sqrt(min(u, 0.95 * self.cfg.f_max_hz ** 2))
        p = self._pi
        h = self.cfg.sample_period_s
        e = p['r'] - y
        u = p['kc'] * e + p['i']
        if (self.k - self.design['step_samples']) % p['hold'] == 0:
            p['bit'] = 1.0 if self._rng.random() < 0.5 else -1.0
        un = min(max(u, 0.0), p['u_hi'])
        if un == u:   # integrate only when not limited (anti-windup by clamping)
            p['i'] += p['kc'] * h / p['ti'] * e
        ud = min(max(un + p['bit'] * p['dither'], 0.0), p['u_hi'])
        return math.sqrt(ud)

    def status(self):
        """Plain dict: phase, reason, design, step model, samples."""
        return {'phase': self.phase, 'reason': self.reason, 'samples': self.k,
                'kind': self.cfg.kind, 'design': dict(self.design),
                'step_model': self.step_model,
                'max_temperature_c': float(np.nanmax(self.y)) if self.y else None,
                'response_sample': self.k_response}


__all__ = ['EXPERIMENTS', 'ExperimentConfig', 'Experiment']
