"""The flow an operating scenario announces, and where scenario files are found (pure).

A scenario file (``config/scenarios/NAME.yaml``) holds one ``scenario:``
mapping; the plant reads its ``flow_m_s`` points (``[time_s, velocity_m_s]``,
linear in between, held after the last), ``sample_period_s``, ``duration_s``
and ``initial_temperature_c``; the operating modes in it are the
controller's (:mod:`skintrace_control.operating_scenario`).

:meth:`FlowProfile.velocity_steps` samples the profile at every sample time
into the plant's step list (a ramp becomes one step per sample), so the flow
applied over sample k is the profile at t_k, in ``simulate`` and in the
``pipe_plant`` node alike.
"""

import math
import os


class FlowProfile:
    """Piecewise-linear flow ``[(time_s, velocity_m_s), ...]`` [s, m/s]."""

    def __init__(self, points):
        pts = [tuple(p) for p in points]
        if not pts:
            raise ValueError('flow_m_s needs at least one (time_s, velocity_m_s) point')
        last = -math.inf
        for item in pts:
            if len(item) != 2:
                raise ValueError(f'flow_m_s entries are (time_s, velocity_m_s), got {item!r}')
            t, v = float(item[0]), float(item[1])
            if not (math.isfinite(t) and math.isfinite(v)) or v < 0 or t < last:
                raise ValueError(f'flow_m_s: times must not decrease and velocities must be '
                                 f'>= 0, got {item!r}')
            last = t
        self.points = tuple((float(t), float(v)) for t, v in pts)

    def velocity_m_s(self, t_s):
        """The flow at ``t_s`` [m/s]."""
        pts = self.points
        if t_s <= pts[0][0]:
            return pts[0][1]
        for (t0, v0), (t1, v1) in zip(pts[:-1], pts[1:]):
            if t_s < t1:
                return v0 if t1 == t0 else v0 + (v1 - v0) * (t_s - t0) / (t1 - t0)
        return pts[-1][1]

    def velocity_steps(self, sample_period_s, n_samples):
        """(initial velocity, ((t_k, v_k), ...) at every sample k < n where the flow changes)."""
        h = float(sample_period_s)
        v0 = self.velocity_m_s(0.0)
        steps, last = [], v0
        for k in range(1, int(n_samples)):
            v = self.velocity_m_s(k * h)
            if v != last:
                steps.append((k * h, v))
                last = v
        return v0, tuple(steps)

    def shutdown_start_s(self):
        """Time the flow first begins to fall [s] (None: never)."""
        for (t0, a), (_, b) in zip(self.points[:-1], self.points[1:]):
            if b < a:
                return t0
        return None


def scenario_dir():
    """``config/scenarios`` of the source tree ($SKINTRACE_SCENARIO_DIR overrides)."""
    env = os.environ.get('SKINTRACE_SCENARIO_DIR')
    if env:
        return env
    here = os.path.dirname(os.path.realpath(__file__))
    for _ in range(6):
        cand = os.path.join(here, 'config', 'scenarios')
        if os.path.isdir(cand):
            return cand
        here = os.path.dirname(here)
    return os.path.join(os.getcwd(), 'config', 'scenarios')


def resolve_scenario_path(name_or_path):
    """A path as given if it exists, else ``NAME`` or ``NAME.yaml`` in :func:`scenario_dir`."""
    if os.path.exists(name_or_path):
        return name_or_path
    base = scenario_dir()
    for cand in (name_or_path, name_or_path + '.yaml'):
        p = os.path.join(base, cand)
        if os.path.exists(p):
            return p
    names = sorted(f[:-5] for f in os.listdir(base) if f.endswith('.yaml')) \
        if os.path.isdir(base) else []
    raise ValueError(f'no scenario {name_or_path!r}: not a file, and not one of '
                     f"{', '.join(names) or '(none)'} in {base}")


def read_scenario(name_or_path):
    """(path, the ``scenario:`` mapping) of a scenario file."""
    import yaml
    path = resolve_scenario_path(name_or_path)
    with open(path, encoding='utf-8') as fh:
        doc = yaml.safe_load(fh)
    data = doc.get('scenario') if isinstance(doc, dict) else None
    if not isinstance(data, dict):
        raise ValueError(f'{path}: needs a scenario: mapping')
    return path, data


def plant_settings(name_or_path):
    """What the plant takes from a scenario: ``flow_velocity_m_s``, ``velocity_steps``,
    ``initial_temperature_c`` (None: ambient), ``sample_period_s``, ``duration_s``."""
    path, data = read_scenario(name_or_path)
    try:
        h = float(data.get('sample_period_s', 10.0))
        duration = float(data['duration_s'])
        profile = FlowProfile(data.get('flow_m_s', [[0.0, 0.5]]))
    except KeyError as exc:
        raise ValueError(f'{path}: scenario lacks {exc.args[0]!r}') from None
    except (TypeError, ValueError) as exc:
        raise ValueError(f'{path}: {exc}') from None
    v0, steps = profile.velocity_steps(h, int(round(duration / h)))
    t0 = data.get('initial_temperature_c')
    return {'flow_velocity_m_s': v0, 'velocity_steps': steps, 'sample_period_s': h,
            'duration_s': duration, 'initial_temperature_c': None if t0 is None else float(t0)}


__all__ = ['FlowProfile', 'scenario_dir', 'resolve_scenario_path', 'read_scenario',
           'plant_settings']
