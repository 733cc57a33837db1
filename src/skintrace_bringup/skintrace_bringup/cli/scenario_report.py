"""The operating-scenario part of ``skintrace report``: one scenario run in process and its
figure, the temperatures along the line over time (a heat map) with the coldest sensed
point against protection + margin, and the power with the operating modes.
"""

import numpy as np

from skintrace_control.closed_loop import build
from skintrace_control.operating_scenario import load_scenario
from skintrace_control.scenario_run import plant_config_for, run_scenario
from skintrace_control.supervision import SupervisionConfig
from skintrace_plant.presets import get_preset
from skintrace_plant.simulator import PlantConfig


def run_named(name, mode_override=None):
    """(scenario, trajectory, summary) of ``name`` (a path or a name in config/scenarios/)."""
    sc = load_scenario(name)
    pre = get_preset(sc.plant)
    pc = plant_config_for(sc, PlantConfig())
    ctl, cmd = build('ladrc', 'robust', pc, preset=pre)
    tr, summary = run_scenario(sc, ctl, cmd, pc, pre,
                               supervision=SupervisionConfig(sample_period_s=pc.sample_period_s),
                               mode_override=mode_override)
    summary['energy_kwh'] = tr.metrics()['energy_kwh']
    return sc, tr, summary


def write_figure(tr, summary, path):
    """The scenario figure at ``path`` (PNG)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    t_h = tr.time_s / 3600.0
    x = np.asarray(tr.meta['line']['positions_m'])
    fig, (a0, a1, a2) = plt.subplots(3, 1, figsize=(9, 9), sharex=True, layout='constrained',
                                     gridspec_kw={'height_ratios': [2, 1.4, 1]})
    im = a0.pcolormesh(t_h, x, tr.line_temperatures_c.T, shading='nearest', cmap='inferno')
    # one colour bar beside all three panels, so that their time axes line up
    fig.colorbar(im, ax=[a0, a1, a2], label='T [degC] (top panel)', pad=0.01, shrink=0.45,
                 anchor=(0.0, 1.0))
    a0.set_ylabel('position from the inlet [m]')
    a0.set_title(f"scenario {summary['scenario']}: temperatures along the line")
    margin = summary['protection_c'] + summary['margin_k']
    a1.plot(t_h, tr.operating['coldest_c'], label='coldest sensed point')
    a1.plot(t_h, tr.setpoint_c, 'k--', lw=0.8, label='effective setpoint')
    a1.axhline(margin, color='C3', lw=1.0,
               label=f"protection + margin ({summary['protection_c']:g} + "
                     f"{summary['margin_k']:g} C)")
    a1.axhline(summary['protection_c'], color='C3', lw=0.8, ls=':', label='protection')
    a1.set_ylabel('T [degC]')
    a1.legend(loc='upper right', fontsize=8)
    a2.plot(t_h, tr.applied_power_w / 1000.0, 'C1', label='heating [kW]')
    ax = a2.twinx()
    ax.plot(t_h, tr.flow_velocity_m_s, 'C0', lw=0.8, label='flow [m/s]')
    ax.set_ylabel('flow [m/s]')
    modes = tr.operating['operating_mode']
    for k in range(1, len(modes)):
        if modes[k] != modes[k - 1]:
            for a in (a0, a1, a2):
                a.axvline(t_h[k], color='w' if a is a0 else '0.5', lw=0.6, ls='--')
            a2.text(t_h[k], 0.0, f' {modes[k]}', fontsize=7, va='bottom')
    a2.set_ylabel('P [kW]')
    a2.set_xlabel('t [h]')
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


__all__ = ['run_named', 'write_figure']
