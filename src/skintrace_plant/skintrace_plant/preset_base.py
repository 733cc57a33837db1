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
    #: Whether the model holds at zero flow (v = 0). The lumped presets scale
    #: their time constant with the flow and cannot; a spatial model can.
    supports_zero_flow = False
    #: The lowest flow such a model is given [m/s] (the live ``flow_velocity_m_s``
    #: of ``pipe_plant`` is refused below it when ``supports_zero_flow`` is False).
    min_flow_velocity_m_s = 0.05

    @abstractmethod
    def nonlinearity(self, f_max_hz=300.0):
        """The :class:`~skintrace_plant.nonlinearity.PowerNonlinearity` for ``f_max_hz``."""

    @abstractmethod
    def discrete_model(self, velocity_m_s=None, sample_period_s=None):
        """The :class:`~skintrace_plant.thermal.DiscreteFOPDT` at that flow and period."""

    def distributed_state(self, ambient_c, initial_c):
        """The spatial thermal state the simulator steps instead of :meth:`discrete_model`.

        None (the lumped presets): the simulator steps the discrete FOPDT. A
        preset with a spatial model returns an object with ``step(power_w,
        velocity_m_s, dt_s)``, ``sensor_c(name)``, ``temperatures_c`` and the
        energy book (:class:`~skintrace_plant.pipeline.PipelineState`).
        """
        return None

    def flow_velocity_refusal(self, velocity_m_s):
        """Why this plant cannot run at ``velocity_m_s`` [m/s] (None: it can).

        A model that holds at zero flow takes any flow >= 0; the others take
        :attr:`min_flow_velocity_m_s` and more (the schema bounds the top).
        """
        v = float(velocity_m_s)
        if self.supports_zero_flow or v >= self.min_flow_velocity_m_s:
            return None
        return (f'must be >= {self.min_flow_velocity_m_s:g} m/s for the {self.name!r} plant '
                f'(got {v:g}): its model does not hold at zero flow; the \'pipeline\' '
                'plant does')

    def flow_check(self, values):
        """The cross-check of ``pipe_plant``'s parameters ``values`` (name -> value):
        ``'flow_velocity_m_s: <reason>'`` or None (:meth:`flow_velocity_refusal`)."""
        v = values.get('flow_velocity_m_s')
        reason = None if v is None else self.flow_velocity_refusal(v)
        return f'flow_velocity_m_s: {reason}' if reason else None

    def describe(self):
        return {'preset': self.name, 'ambient_c': self.ambient_c,
                'nominal_velocity_m_s': self.nominal_velocity_m_s}


__all__ = ['PlantPreset']
