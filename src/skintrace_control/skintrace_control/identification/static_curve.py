"""The static power curve P = F(f) from measured (f, P) pairs (commissioning; pure).

The square law ``k0 f^2`` (least squares) when its rms residual is within 1 %
of the largest measured power; otherwise the parametric family ``P = p0 + c
f^alpha`` (:class:`skintrace_plant.nonlinearity.OffsetPowerLaw`), fitted by
``scipy.optimize.curve_fit``. The returned note says which and gives the
residuals.
"""

import numpy as np

from .identify import estimate_k0


def fit_static_curve(f, p, f_max_hz):
    """Static power curve from measured (f, P): the square law when it fits to 1 % of
    the largest power, else ``p0 + c f^alpha``. Returns (k0, curve dict or None, note)."""
    from scipy.optimize import curve_fit
    ok = np.isfinite(f) & np.isfinite(p)
    f, p = f[ok], p[ok]
    if np.unique(np.round(f, 6)).size < 2:
        raise ValueError('the experiment holds fewer than 2 distinct frequencies: constant data')
    k0, rms = estimate_k0(f, p)
    pmax = float(np.max(p))
    if rms <= 0.01 * pmax:
        return k0, None, (f'square law P = k0 f^2 from the measured power (rms residual '
                          f'{rms:.4g} W, {100 * rms / pmax:.2f} % of the largest)')

    def law(x, p0, c, alpha):
        return p0 + c * np.power(np.maximum(x, 0.0), alpha)

    p0_guess = float(np.mean(p[f == f.min()]))
    try:
        (p0, c, alpha), _ = curve_fit(law, f, p, p0=[max(p0_guess, 0.0), k0, 2.0],
                                      bounds=([0.0, 1e-12, 0.1], [np.inf, np.inf, 4.0]),
                                      maxfev=20000)
    except (RuntimeError, ValueError) as exc:
        raise ValueError(f'the static power curve could not be fitted: {exc}') from None
    rms2 = float(np.sqrt(np.mean((law(f, p0, c, alpha) - p) ** 2)))
    curve = {'type': 'offset_power_law', 'p0_w': float(p0), 'c_w': float(c),
             'alpha': float(alpha)}
    return k0, curve, (f'parametric family P = p0 + c f^alpha from the measured power: p0 = '
                       f'{p0:.4g} W, c = {c:.4g} W/Hz^alpha, alpha = {alpha:.4g} (rms residual '
                       f'{rms2:.4g} W; the square law left {rms:.4g} W)')


__all__ = ['fit_static_curve']
