"""The interface every plant preset implements (no registry, no concrete preset).

A preset answers two questions: which power nonlinearity (for a given f_max),
and which discrete thermal model (for a flow velocity and sample period).
The concrete presets live in :mod:`skintrace_plant.presets` (``paper``, model
files) and :mod:`skintrace_plant.physical_preset` (``physical``).
"""

from abc import ABC, abstractmethod


class PlantPreset(ABC):
    """A named plant model: nonlinearity + flow-dependent discrete thermal link."""

    name = 'abstract'
    ambient_c = 0.0
    nominal_velocity_m_s = 0.5
    nominal_sample_period_s = 10.0

    @abstractmethod
    def nonlinearity(self, f_max_hz=300.0):
        """The :class:`~skintrace_plant.nonlinearity.PowerNonlinearity` for ``f_max_hz``."""

    @abstractmethod
    def discrete_model(self, velocity_m_s=None, sample_period_s=None):
        """The :class:`~skintrace_plant.thermal.DiscreteFOPDT` at that flow and period."""

    def describe(self):
        return {'preset': self.name, 'ambient_c': self.ambient_c,
                'nominal_velocity_m_s': self.nominal_velocity_m_s}


__all__ = ['PlantPreset']
