"""The ``pipeline`` plant preset: the distributed line of :mod:`skintrace_plant.pipeline`.

Registered under the name ``pipeline`` by :mod:`skintrace_plant.presets`.
The power law is the paper's identified ``P = 0.67 f^2`` (Eq. 28), so that
0 Hz is really "heating off"; the thermal part is the line in segments with
advection, loss to the 4 degC seawater and the oil and wall heat capacities.
The simulator steps :meth:`PipelinePreset.distributed_state`; the
:meth:`discrete_model` is the FOPDT the controller is designed on (the
two-point fit of the exact outlet step response at that flow).
"""

from .nonlinearity import QuadraticPower
from .pipeline import PipelineLine, PipelineState
from .preset_base import PlantPreset
from .thermal import discretize_fopdt
from .validation import require_nonnegative, require_positive

#: The paper's identified nonlinearity gain (Eq. 28) [W/Hz^2].
PAPER_K0_W_PER_HZ2 = 0.67


class PipelinePreset(PlantPreset):
    """The line in finite volumes (see :mod:`skintrace_plant.pipeline`).

    Parameters
    ----------
    line : PipelineLine, optional
        Default the paper's line in 100 segments of 10 m.
    ambient_c : float
        Seawater temperature [degC]; paper 4.
    k0_w_per_hz2 : float > 0
        ``P = k0 f^2`` [W/Hz^2]; paper 0.67.
    """

    name = 'pipeline'
    ambient_c = 4.0
    nominal_velocity_m_s = 0.5
    nominal_sample_period_s = 10.0
    supports_zero_flow = True

    def __init__(self, line=None, ambient_c=4.0, k0_w_per_hz2=PAPER_K0_W_PER_HZ2):
        self.line = PipelineLine() if line is None else line
        self.ambient_c = float(ambient_c)
        self.k0_w_per_hz2 = require_positive('k0_w_per_hz2', k0_w_per_hz2)

    def nonlinearity(self, f_max_hz=300.0):
        return QuadraticPower(self.k0_w_per_hz2, f_max_hz)

    def discrete_model(self, velocity_m_s=None, sample_period_s=None):
        v = self.nominal_velocity_m_s if velocity_m_s is None else require_nonnegative(
            'velocity_m_s', velocity_m_s)
        h = self.nominal_sample_period_s if sample_period_s is None else require_positive(
            'sample_period_s', sample_period_s)
        k, tau, dead = self.line.fopdt_s(v)
        d = int(round(dead / h))
        return discretize_fopdt(k, tau, d * h, h)

    def distributed_state(self, ambient_c, initial_c):
        return PipelineState(self.line, ambient_c, initial_c)

    #: line fields a model file may set (``model: {type: pipeline, ...}``)
    LINE_FIELDS = ('length_m', 'segments', 'heat_transfer_w_per_m2_k', 'outer_diameter_m',
                   'inner_radius_m', 'oil_density_kg_per_m3', 'oil_heat_capacity_j_per_kg_k',
                   'wall_density_kg_per_m3', 'wall_heat_capacity_j_per_kg_k',
                   'inlet_temperature_c', 'loss_sections')

    @classmethod
    def from_dict(cls, data, name=None):
        """A ``model:`` mapping of ``type: pipeline``: the line's fields, ``ambient_c`` and
        ``k0_w_per_hz2`` (each optional; unknown keys are refused)."""
        known = set(cls.LINE_FIELDS) | {'type', 'name', 'ambient_c', 'k0_w_per_hz2', 'source'}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"pipeline model: unknown keys {', '.join(unknown)}")
        kw = {k: data[k] for k in cls.LINE_FIELDS if k in data}
        if 'segments' in kw:
            kw['segments'] = int(kw['segments'])
        if 'loss_sections' in kw:
            kw['loss_sections'] = tuple(tuple(x) for x in kw['loss_sections'])
        pre = cls(PipelineLine(**kw), float(data.get('ambient_c', 4.0)),
                  float(data.get('k0_w_per_hz2', PAPER_K0_W_PER_HZ2)))
        pre.name = name or data.get('name', 'pipeline')
        return pre

    def describe(self):
        d = super().describe()
        ln = self.line
        d.update({'k0_w_per_hz2': self.k0_w_per_hz2, 'length_m': ln.length_m,
                  'loss_sections': [list(x) for x in ln.loss_sections],
                  'segments': ln.segments, 'inlet_temperature_c': ln.inlet_temperature_c,
                  'lumped_time_constant_s': ln.lumped_time_constant_s,
                  'transit_time_s': ln.transit_time_s(self.nominal_velocity_m_s)})
        return d


__all__ = ['PipelinePreset', 'PAPER_K0_W_PER_HZ2']
