"""Plant presets: one model object per name, used by the node, the simulator,
identification and the design tools alike.

A preset answers two questions: which power nonlinearity (for a given f_max),
and which discrete thermal model (for a flow velocity and sample period).

- ``paper``: the identified Hammerstein model of Eqs. 28-29 exactly
  (k0 = 0.67 W/Hz^2, a1 = -0.2308, b1 = 0.0023, d = 6 at h = 10 s,
  v = 0.5 m/s), ambient 0 C so that "200 Hz holds 80 C" (docs/paper.md).
  Other flows scale tau in proportion to the velocity at the same DC gain (the
  flow reading of :mod:`skintrace_plant.thermal`).
- a YAML model file (from identification) with the same fields.
- ``physical`` (:mod:`skintrace_plant.physical_preset`): heat balance from the
  pipe data and ``P = I^2 R_ac(f)``.
- ``pipeline`` (:mod:`skintrace_plant.pipeline_preset`): the line in finite
  volumes along its length, advection at the flow (zero included), ``P = 0.67 f^2``.

The registry imports the concrete presets; they import only
:mod:`skintrace_plant.preset_base`, so no module imports this one back.
"""

import os

from .nonlinearity import QuadraticPower
from .preset_base import PlantPreset
from .thermal import DiscreteFOPDT, discretize_fopdt
from .validation import require_finite, require_positive


class HammersteinPreset(PlantPreset):
    """``P = k0 f^2`` followed by ``G(z) = b1 z^-d / (z + a1)`` at a nominal flow.

    Parameters
    ----------
    name : str
        Preset name.
    k0_w_per_hz2 : float > 0
        Nonlinearity gain [W/Hz^2].
    a1, b1 : float
        Discrete model at the nominal flow and period (a1 in (-1, 0), b1 [K/W]).
    d : int >= 0
        Dead time [samples].
    sample_period_s : float > 0
        Period the coefficients belong to [s].
    nominal_velocity_m_s : float > 0
        Flow the coefficients belong to [m/s].
    ambient_c : float
        Ambient temperature the rise is added to [degC].
    """

    def __init__(self, name, k0_w_per_hz2, a1, b1, d, sample_period_s=10.0,
                 nominal_velocity_m_s=0.5, ambient_c=0.0, source='', power_curve=None):
        self.name = name
        # optional identified static curve other than k0 f^2 (commissioning):
        # {'type': 'offset_power_law', 'p0_w': ..., 'c_w': ..., 'alpha': ...}
        self.power_curve = None
        if power_curve:
            if power_curve.get('type') != 'offset_power_law':
                raise ValueError(f"power_curve type must be 'offset_power_law', got "
                                 f"{power_curve.get('type')!r}")
            self.power_curve = {'type': 'offset_power_law', 'p0_w': float(power_curve['p0_w']),
                                'c_w': float(power_curve['c_w']),
                                'alpha': float(power_curve['alpha'])}
            self.nonlinearity(300.0)   # validates
        self.k0_w_per_hz2 = require_positive('k0_w_per_hz2', k0_w_per_hz2)
        self.model = DiscreteFOPDT(float(a1), float(b1), int(d), float(sample_period_s))
        if self.model.a1 == 0.0:
            raise ValueError('a1 must be < 0 for a flow-scalable model')
        self.nominal_sample_period_s = self.model.sample_period_s
        self.nominal_velocity_m_s = require_positive('nominal_velocity_m_s', nominal_velocity_m_s)
        self.ambient_c = require_finite('ambient_c', ambient_c)
        self.source = source

    def nonlinearity(self, f_max_hz=300.0):
        if self.power_curve:
            from .nonlinearity import OffsetPowerLaw
            pc = self.power_curve
            return OffsetPowerLaw(pc['p0_w'], pc['c_w'], pc['alpha'], f_max_hz)
        return QuadraticPower(self.k0_w_per_hz2, f_max_hz)

    def discrete_model(self, velocity_m_s=None, sample_period_s=None):
        v = self.nominal_velocity_m_s if velocity_m_s is None else require_positive(
            'velocity_m_s', velocity_m_s)
        h = self.nominal_sample_period_s if sample_period_s is None else require_positive(
            'sample_period_s', sample_period_s)
        if v == self.nominal_velocity_m_s and h == self.nominal_sample_period_s:
            return self.model  # the printed coefficients, bit for bit
        tau = self.model.time_constant_s * v / self.nominal_velocity_m_s
        return discretize_fopdt(self.model.gain_k_per_w, tau, self.model.dead_time_s, h)

    def describe(self):
        d = super().describe()
        d.update({'k0_w_per_hz2': self.k0_w_per_hz2, 'a1': self.model.a1, 'b1': self.model.b1,
                  'd': self.model.d, 'sample_period_s': self.model.sample_period_s,
                  'source': self.source})
        return d

    # --- model files -------------------------------------------------------
    def to_dict(self):
        """The ``model:`` mapping of a model file."""
        return {
            'type': 'hammerstein',
            'name': self.name,
            'k0_w_per_hz2': self.k0_w_per_hz2,
            'a1': self.model.a1,
            'b1': self.model.b1,
            'd': int(self.model.d),
            'sample_period_s': self.model.sample_period_s,
            'nominal_velocity_m_s': self.nominal_velocity_m_s,
            'ambient_c': self.ambient_c,
            'source': self.source,
            **({'power_curve': dict(self.power_curve)} if self.power_curve else {}),
        }

    @classmethod
    def from_dict(cls, data, name=None):
        try:
            if data.get('type', 'hammerstein') != 'hammerstein':
                raise ValueError(f"model type must be 'hammerstein', got {data.get('type')!r}")
            return cls(name or data.get('name', 'identified'), data['k0_w_per_hz2'], data['a1'],
                       data['b1'], data['d'], data.get('sample_period_s', 10.0),
                       data.get('nominal_velocity_m_s', 0.5), data.get('ambient_c', 0.0),
                       data.get('source', ''), data.get('power_curve'))
        except KeyError as exc:
            raise ValueError(f'model file lacks the field {exc.args[0]!r}') from None


#: The paper's identified plant, Eqs. 28-29.
PAPER = HammersteinPreset(
    'paper', k0_w_per_hz2=0.67, a1=-0.2308, b1=0.0023, d=6, sample_period_s=10.0,
    nominal_velocity_m_s=0.5, ambient_c=0.0, source='paper Eqs. 28-29 / Tab. 2')



def _physical(*args, **kwargs):
    # The physical preset, imported when first asked for: it pulls in the
    # electromagnetics (scipy.special), which the paper preset and simulate do not need.
    from .physical_preset import PhysicalPreset
    return PhysicalPreset(*args, **kwargs)


def _pipeline(*args, **kwargs):
    from .pipeline_preset import PipelinePreset
    return PipelinePreset(*args, **kwargs)


_REGISTRY = {'paper': lambda: PAPER, 'physical': _physical, 'pipeline': _pipeline}


def register_preset(name, factory):
    """Register ``factory()`` -> PlantPreset under ``name``."""
    _REGISTRY[name] = factory


def preset_names():
    return sorted(_REGISTRY)


def load_model_file(path):
    """Read a model YAML file (``model:`` mapping, or the node-parameter layout)."""
    import yaml   # here, not at the top: the built-in presets need no YAML (start-up time)
    with open(path, encoding='utf-8') as fh:
        data = yaml.safe_load(fh)
    if not isinstance(data, dict):
        raise ValueError(f'{path}: not a YAML mapping')
    if 'model' in data and isinstance(data['model'], dict):
        data = data['model']
    if data.get('type') == 'pipeline':     # the line in finite volumes
        from .pipeline_preset import PipelinePreset
        return PipelinePreset.from_dict(data, name=data.get('name', os.path.basename(path)))
    return HammersteinPreset.from_dict(data, name=data.get('name', os.path.basename(path)))


def model_inline(preset):
    """A Hammerstein preset as one flow-style YAML mapping (JSON) that :func:`get_preset`
    takes back: a parameter file that embeds its model instead of naming a file, and so
    loads wherever it is copied."""
    import json
    return json.dumps(preset.to_dict(), separators=(', ', ': '))


def get_preset(name_or_path):
    """The preset called ``name_or_path``, the model file at that path, or a model given
    inline as one YAML flow mapping (``{type: hammerstein, k0_w_per_hz2: ..., ...}``,
    what :func:`model_inline` writes)."""
    if name_or_path in _REGISTRY:
        return _REGISTRY[name_or_path]()
    if isinstance(name_or_path, str) and name_or_path.lstrip().startswith('{'):
        import yaml
        try:
            data = yaml.safe_load(name_or_path)
        except yaml.YAMLError as exc:
            raise ValueError(f'inline model is not a YAML mapping: {exc}') from None
        if not isinstance(data, dict):
            raise ValueError('inline model is not a YAML mapping')
        return HammersteinPreset.from_dict(data, name=data.get('name', 'inline'))
    if isinstance(name_or_path, str) and (name_or_path.endswith(('.yaml', '.yml'))
                                          or os.path.sep in name_or_path):
        if not os.path.exists(name_or_path):
            raise ValueError(f'model file {name_or_path!r} does not exist')
        return load_model_file(name_or_path)
    raise ValueError(f'unknown plant preset {name_or_path!r}; choose one of '
                     f'{", ".join(sorted(_REGISTRY))} or give a model .yaml file')


def steady_state_power_w(preset, rise_k, velocity_m_s=None, sample_period_s=None):
    """Power that holds a rise ``rise_k`` above ambient in steady state [W]."""
    m = preset.discrete_model(velocity_m_s, sample_period_s)
    return float(rise_k) / m.gain_k_per_w


__all__ = ['PlantPreset', 'HammersteinPreset', 'PAPER', 'get_preset', 'register_preset',
           'preset_names', 'load_model_file', 'model_inline', 'steady_state_power_w']
