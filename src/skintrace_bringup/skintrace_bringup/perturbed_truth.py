"""The perturbed truth of a commissioning: the commissioned tuning in-process on the true
plant with its input gain b1 x0.8 / x1.25 and its dead time d -1 / +1, the cases the
tuning never saw (``bench/bench_commission.py`` scores them: overshoot <= 10 % and
settling <= 6 delay floors).

Units: temperatures degC, time s, power W.
"""

from skintrace_plant.preset_base import PlantPreset


class Perturbed(PlantPreset):
    """A preset whose discrete model has b1 x gain and d + shift (the perturbed truth).

    A lumped :class:`~skintrace_plant.preset_base.PlantPreset`: the simulator's other hooks
    (``distributed_state`` and the rest) are the base class's, a discrete FOPDT."""

    def __init__(self, base, gain, shift):
        self.base, self.gain, self.shift = base, gain, shift
        self.name = f'{base.name}-x{gain:g}-d{shift:+d}'
        self.ambient_c = base.ambient_c
        self.nominal_velocity_m_s = base.nominal_velocity_m_s
        self.nominal_sample_period_s = base.nominal_sample_period_s

    def nonlinearity(self, f_max_hz=300.0):
        return self.base.nonlinearity(f_max_hz)

    def discrete_model(self, velocity_m_s=None, sample_period_s=None):
        from skintrace_plant.thermal import DiscreteFOPDT
        m = self.base.discrete_model(velocity_m_s, sample_period_s)
        return DiscreteFOPDT(m.a1, m.b1 * self.gain, max(0, m.d + self.shift), m.sample_period_s)


def perturbed_runs(params_file, base, disturbance, v, setpoint, floor):
    """The commissioned tuning in-process on the perturbed truth."""
    import argparse as ap
    from skintrace_bringup.cli.simulate import controller_from_params
    from skintrace_control.closed_loop import simulate
    from skintrace_control.commission_tuning import undershoot_pct
    from skintrace_control import metrics as M
    from skintrace_plant.simulator import PlantConfig
    out = {}
    for g in (0.8, 1.25):
        for s in (-1, 1):
            pre = Perturbed(base, g, s)
            pc = PlantConfig(preset='paper', flow_velocity_m_s=v, disturbance=disturbance)
            ctl, cmd = controller_from_params(params_file, pc,
                                              ap.Namespace(inverse='model', slew_hz_per_s=None))
            reach = pre.discrete_model(v).gain_k_per_w * (1.5 if disturbance == 'input' else 1.0)
            tr = simulate(pc, ctl, cmd, setpoint, max(1500.0, 30 * floor), preset=pre)
            y0 = float(tr.true_c[0])
            ts = M.settling_time_s(tr.time_s, tr.true_c, setpoint, initial=y0)
            out[f'x{g:g} d{s:+d}'] = {
                'settling_floors': None if ts is None else ts / floor,
                'overshoot_pct': M.overshoot_pct(tr.true_c, setpoint, initial=y0),
                'undershoot_pct': undershoot_pct(tr.true_c, setpoint, y0),
                'reachable': bool(reach * cmd.nonlinearity.max_power_w > setpoint - y0)}
    return out


__all__ = ['Perturbed', 'perturbed_runs']
