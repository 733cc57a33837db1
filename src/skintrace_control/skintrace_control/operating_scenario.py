"""Operating scenarios: the flow the operator announces and the modes, from a YAML file.

A scenario file (``config/scenarios/NAME.yaml``) holds one ``scenario:``
mapping::

    plant: pipeline                 # a preset that holds at zero flow, or a model
                                    # file (relative to the scenario file's folder)
    sample_period_s: 10
    duration_s: 64800
    setpoint_c: 80                  # the maintain setpoint
    initial_temperature_c: 80       # every segment at the start
    flow_m_s: [[0, 0.5], [3600, 0.5], [4200, 0.0], ...]   # (time_s, velocity) points,
                                    # linear in between, held after the last
    operating_modes: [[0, maintain], [3600, shutdown_hold], ...]
    protection_c: 25                # and the other OperatingModeConfig fields
    margin_k: 5
    sensors: [outlet, midpoint]     # the sensed points; the controller acts on the coldest

:func:`load_scenario` reads a path, or a name in the scenario directory; the
flow part is :class:`skintrace_plant.flow_profile.FlowProfile`, which the
``pipe_plant`` node reads from the same file.
"""

from dataclasses import dataclass, field, replace
import math
import os

from skintrace_plant.flow_profile import FlowProfile, read_scenario, resolve_scenario_path

from .operating_modes import OPERATING_MODES, OperatingModeConfig

_MODE_KEYS = ('protection_c', 'margin_k', 'hold_offset_k', 'restart_c', 'preheat_rate_k_per_h',
              'ready_band_k', 'hottest_limit_k')


@dataclass(frozen=True)
class Scenario:
    """One operating scenario (see the module doc); times [s], flows [m/s], temperatures [degC]."""

    name: str = 'scenario'
    plant: str = 'pipeline'
    sample_period_s: float = 10.0
    duration_s: float = 3600.0
    setpoint_c: float = 80.0
    initial_temperature_c: float = None
    flow_m_s: tuple = ((0.0, 0.5),)
    operating_modes: tuple = ((0.0, 'maintain'),)
    modes: dict = field(default_factory=dict)   # OperatingModeConfig fields
    sensors: tuple = ('outlet',)

    def __post_init__(self):
        for name in ('sample_period_s', 'duration_s'):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f'scenario {name} must be > 0, got {v!r}')
        object.__setattr__(self, '_flow', FlowProfile(self.flow_m_s))
        for item in self.operating_modes:
            if len(item) != 2 or item[1] not in OPERATING_MODES:
                raise ValueError(f'operating_modes entries are (time_s, one of '
                                 f"{', '.join(OPERATING_MODES)}), got {item!r}")

    def velocity_m_s(self, t_s):
        """The announced flow at ``t_s`` [m/s]: linear between the points, held outside."""
        return self._flow.velocity_m_s(t_s)

    def samples(self):
        return int(round(self.duration_s / self.sample_period_s))

    def velocity_steps(self):
        """(initial velocity, ((t_k, v_k), ...) at every sample where the flow changes)."""
        return self._flow.velocity_steps(self.sample_period_s, self.samples())

    def shutdown_start_s(self):
        """Time the flow first begins to fall [s] (None: it never does)."""
        return self._flow.shutdown_start_s()

    def zero_flow_s(self):
        """First sample time at which the flow is 0 [s] (None: never)."""
        h = self.sample_period_s
        for k in range(self.samples()):
            if self.velocity_m_s(k * h) == 0.0:
                return k * h
        return None

    def mode_config(self, ambient_c, cooldown_time_constant_s):
        return OperatingModeConfig(ambient_c=float(ambient_c),
                                   cooldown_time_constant_s=float(cooldown_time_constant_s),
                                   **self.modes)

    def with_modes(self, mode):
        """The same scenario with one mode throughout (e.g. 'maintain', for the comparison)."""
        return replace(self, operating_modes=((0.0, mode),))


def _plant_path(plant, scenario_path):
    """A model-file ``plant`` relative to the scenario file's folder; a preset name as is."""
    if plant.endswith(('.yaml', '.yml')) and not os.path.isabs(plant):
        return os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(scenario_path)),
                                             plant))
    return plant


def load_scenario(name_or_path):
    """The :class:`Scenario` of a file path or a name in the scenario directory."""
    path, data = read_scenario(name_or_path)
    known = {'name', 'plant', 'sample_period_s', 'duration_s', 'setpoint_c',
             'initial_temperature_c', 'flow_m_s', 'operating_modes', 'sensors'} | set(_MODE_KEYS)
    unknown = sorted(set(data) - known)
    if unknown:
        raise ValueError(f"{path}: unknown scenario keys {', '.join(unknown)}")
    try:
        return Scenario(
            name=str(data.get('name', os.path.splitext(os.path.basename(path))[0])),
            plant=_plant_path(str(data.get('plant', 'pipeline')), path),
            sample_period_s=float(data.get('sample_period_s', 10.0)),
            duration_s=float(data['duration_s']),
            setpoint_c=float(data.get('setpoint_c', 80.0)),
            initial_temperature_c=(None if data.get('initial_temperature_c') is None
                                   else float(data['initial_temperature_c'])),
            flow_m_s=tuple((float(t), float(v)) for t, v in data.get('flow_m_s', [[0, 0.5]])),
            operating_modes=tuple((float(t), str(m))
                                  for t, m in data.get('operating_modes', [[0, 'maintain']])),
            modes={k: float(data[k]) for k in _MODE_KEYS if data.get(k) is not None},
            sensors=tuple(data.get('sensors', ['outlet'])))
    except KeyError as exc:
        raise ValueError(f'{path}: scenario lacks {exc.args[0]!r}') from None
    except (TypeError, ValueError) as exc:
        raise ValueError(f'{path}: {exc}') from None


__all__ = ['Scenario', 'load_scenario', 'resolve_scenario_path']
