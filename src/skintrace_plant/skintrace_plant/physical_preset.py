"""The ``physical`` plant preset: :class:`PhysicalPower` and :class:`PipeThermal` from first principles.

Registered under the name ``physical`` by :mod:`skintrace_plant.presets`
(which imports this module; this module imports only the preset base class).
"""

from dataclasses import asdict

from .circuit import HeatTracingCircuit
from .line_data import PHYSICAL_PRESET_CURRENT_A
from .physical_power import PhysicalPower
from .preset_base import PlantPreset
from .thermal import PipeThermal
from .validation import require_finite, require_positive


class PhysicalPreset(PlantPreset):
    """Plant from first principles: :class:`PhysicalPower` and :class:`PipeThermal`.

    Thermal link from the pipe data (tau from the mass flow, gain
    ``1/(K pi D L)``, dead time 60 s), ambient 4 degC (seawater); the
    temperature starts at ambient.

    Current: 100 A, the paper's FEM case. It reaches the paper's target:
    holding 80 degC over 4 degC seawater (rise 76 K) needs ``76 K * K pi D L =
    25.8 kW``; at 100 A the paper's line gives 24.1 kW at 200 Hz, 25.8 kW at
    237 Hz and 28.3 kW at f_max = 300 Hz (83.5 K of rise), so the set point
    is reachable with 63 Hz to spare (95.4 A would be the least current that
    still reaches it below 300 Hz). The lowest power, at f = 0, is the DC
    power 7.7 kW (a rise of 22.6 K).

    Parameters
    ----------
    thermal : PipeThermal, optional
        Heat-balance data; default the paper's pipe.
    current_a : float > 0
        Fixed supply current [A rms].
    circuit : HeatTracingCircuit, optional
        Electrical line; default the paper's (its length should match the thermal one).
    ambient_c : float
        Seawater temperature [degC].
    """

    name = 'physical'
    ambient_c = 4.0
    nominal_velocity_m_s = 0.5
    nominal_sample_period_s = 10.0

    def __init__(self, thermal=None, current_a=PHYSICAL_PRESET_CURRENT_A, circuit=None,
                 ambient_c=4.0):
        self.thermal = PipeThermal() if thermal is None else thermal
        self.current_a = require_positive('current_a', current_a)
        self.circuit = (HeatTracingCircuit(length_m=self.thermal.length_m)
                        if circuit is None else circuit)
        self.ambient_c = require_finite('ambient_c', ambient_c)
        self._nonlinearities = {}

    def nonlinearity(self, f_max_hz=300.0):
        key = float(f_max_hz)
        if key not in self._nonlinearities:
            self._nonlinearities[key] = PhysicalPower(self.current_a, key, self.circuit)
        return self._nonlinearities[key]

    def discrete_model(self, velocity_m_s=None, sample_period_s=None):
        v = self.nominal_velocity_m_s if velocity_m_s is None else velocity_m_s
        h = self.nominal_sample_period_s if sample_period_s is None else sample_period_s
        return self.thermal.discrete(v, h)

    def describe(self):
        d = super().describe()
        d.update({'current_a': self.current_a, 'thermal': asdict(self.thermal),
                  'circuit': self.circuit.describe()})
        return d



__all__ = ['PhysicalPreset']
