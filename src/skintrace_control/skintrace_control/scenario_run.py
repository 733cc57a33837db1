"""One operating scenario through the in-process closed loop, and what it is judged by.

:func:`run_scenario` builds the plant (flow profile as per-sample steps, the
line at the scenario's initial temperature), the operating modes and the
sensed points, runs :func:`skintrace_control.closed_loop.simulate` and
returns the trajectory with :func:`scenario_summary`: the coldest sensed
point's lowest value after the shutdown begins, the protection temperature
and margin, the energy-balance error of the line model, the no-touch time
predicted when the flow reaches 0 and the same time measured on the model
with the heating really off (:func:`heating_off_time_s`).
"""

import numpy as np

from skintrace_infra.numbers import finite_float

from .closed_loop import simulate
from .operating_modes import OperatingModes


def plant_config_for(scenario, base):
    """``base`` (a PlantConfig) with the scenario's plant, period, flow and initial state."""
    v0, steps = scenario.velocity_steps()
    from skintrace_plant.presets import get_preset
    preset = get_preset(scenario.plant)
    ambient = preset.ambient_c if base.ambient_c is None else base.ambient_c
    rise = (0.0 if scenario.initial_temperature_c is None
            else scenario.initial_temperature_c - ambient)
    return base.with_(preset=scenario.plant, sample_period_s=scenario.sample_period_s,
                      flow_velocity_m_s=v0, velocity_steps=steps, initial_rise_k=rise)


def mode_config_for(scenario, preset, ambient_c):
    """The OperatingModeConfig: the scenario's values, the line's cooling time constant."""
    line = getattr(preset, 'line', None)
    if line is None:
        raise ValueError(f'plant {scenario.plant!r} has no line model: operating scenarios '
                         "need a plant that holds at zero flow (e.g. 'pipeline')")
    # the no-touch time is the fastest-cooling part's (a section with more loss cools first)
    return scenario.mode_config(ambient_c, line.fastest_cooling_time_constant_s)


def run_scenario(scenario, controller, commander, plant_config, preset, supervision=None,
                 mode_override=None):
    """Run ``scenario`` (modes replaced by ``mode_override`` if given); (trajectory, summary)."""
    sc = scenario.with_modes(mode_override) if mode_override else scenario
    ambient = preset.ambient_c if plant_config.ambient_c is None else plant_config.ambient_c
    cfg = mode_config_for(sc, preset, ambient)
    high_k = getattr(supervision, 'high_alarm_above_setpoint_k', None) or 15.0
    ops = OperatingModes(cfg, sc.operating_modes[0][1] if sc.operating_modes else 'maintain',
                         high_alarm_above_setpoint_k=high_k)
    tr = simulate(plant_config, controller, commander, sc.setpoint_c, sc.duration_s,
                  preset=preset, supervision=supervision, operating=ops,
                  mode_schedule=sc.operating_modes, sensors=sc.sensors)
    return tr, scenario_summary(tr, sc, cfg, preset, ambient)


def heating_off_time_s(preset, temperatures_c, ambient_c, protection_c, sample_period_s,
                       sensors=('coldest',), max_time_s=7 * 86400.0):
    """Time the line, from ``temperatures_c``, takes at zero flow and no heating until the
    coldest of ``sensors`` reaches ``protection_c`` [s] (None: not within ``max_time_s``)."""
    st = preset.distributed_state(ambient_c, np.asarray(temperatures_c, dtype=float))
    h = float(sample_period_s)
    prev_t, prev = 0.0, min(st.sensor_c(s) for s in sensors)
    if prev <= protection_c:
        return 0.0
    t = 0.0
    while t < max_time_s:
        st.step(0.0, 0.0, h)
        t += h
        now = min(st.sensor_c(s) for s in sensors)
        if now <= protection_c:     # linear between the two samples
            return prev_t + h * (prev - protection_c) / (prev - now)
        prev_t, prev = t, now
    return None


def scenario_summary(tr, scenario, mode_config, preset, ambient_c):
    """The scenario's keys for the JSON summary (see the module doc)."""
    op = tr.operating
    t = tr.time_s
    h = scenario.sample_period_s
    start = scenario.shutdown_start_s()
    after = t >= start if start is not None else np.zeros(t.size, dtype=bool)
    coldest = op['coldest_c']
    zero_t = scenario.zero_flow_s()
    k0 = None if zero_t is None else int(round(zero_t / h))
    ntt = finite_float(op['no_touch_time_s'][k0]) if k0 is not None and k0 < t.size else None
    model_ntt = None
    if k0 is not None and k0 < t.size and tr.line_temperatures_c is not None:
        model_ntt = heating_off_time_s(preset, tr.line_temperatures_c[k0], ambient_c,
                                       mode_config.protection_c, h,
                                       sensors=tuple(scenario.sensors))
    ready = np.flatnonzero(op['ready'])
    switches = []
    last = None
    for k, m in enumerate(op['operating_mode']):
        if m != last:
            switches.append({'t_s': float(t[k]), 'operating_mode': m})
            last = m
    line = tr.meta.get('line', {})
    return {
        'scenario': scenario.name,
        'operating_modes': switches,
        'coldest_min_c': finite_float(coldest[after].min()) if after.any() else None,
        'protection_c': float(mode_config.protection_c),
        'margin_k': float(mode_config.margin_k),
        'energy_balance_error_pct': finite_float(line.get('energy_balance_error_pct')),
        'no_touch_time_s': ntt,
        'no_touch_time_model_s': finite_float(model_ntt),
        'zero_flow_at_s': zero_t,
        'preheat_ready_s': float(t[ready[0]]) if ready.size else None,
        'sensors': list(scenario.sensors),
    }


__all__ = ['run_scenario', 'scenario_summary', 'heating_off_time_s', 'plant_config_for',
           'mode_config_for']
