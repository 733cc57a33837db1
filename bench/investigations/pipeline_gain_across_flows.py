"""The `pipeline` line's model and one LADRC's closed loop across flows (docs/models.md,
"Gain across flows").

For each flow: the outlet with the heating off (``PipelineLine.zero_power_outlet_c``),
the gain and tau of ``discrete_model`` and the dead time of ``PipelineLine.fopdt_s``
(before its rounding to samples); then one supervised closed-loop run
(``closed_loop.simulate``, ``supervision='node'``, h = 10 s, no noise) of the
`robust` LADRC designed on the 0.5 m/s model: the line starts uniform at 76 C, the
setpoint is 76 C until ``STEP_AT_S`` and 80 C for ``AFTER_S`` after it.

Columns of the run (true outlet temperature):

- overshoot of the 76 -> 80 C step: the largest excess over 80 C after the step [K];
- 2 % settling: the time after the step from which the outlet stays within 0.08 K
  of 80 C to the end of the run [s] ("not within 0.08 K" when the last sample is out);
- largest deviation holding 76 C: max |T - 76| over the HOLD_WINDOW_S before the step [K];
- ripple: peak to peak of T over the last RIPPLE_WINDOW_S of the run [K].

The scheduling comparison reruns SCHEDULED_FLOWS with the LADRC designed on the model
of the flow it runs at. Pure in-process; prints markdown. No arguments:
``python bench/investigations/pipeline_gain_across_flows.py``.
"""

import numpy as np

from skintrace_control.closed_loop import build, simulate
from skintrace_control.metrics import settling_time_s
from skintrace_plant.presets import get_preset
from skintrace_plant.simulator import PlantConfig

H_S = 10.0
HOLD_C, STEP_C = 76.0, 80.0
STEP_AT_S = 30000.0
AFTER_S = 40000.0
HOLD_WINDOW_S = 10000.0
RIPPLE_WINDOW_S = 10000.0
FLOWS_M_S = (0.0, 0.1, 0.25, 0.5, 0.75, 1.0)
SCHEDULED_FLOWS_M_S = (0.0, 0.25, 1.0)


def closed_loop_row(velocity_m_s, design_velocity_m_s=None):
    """(overshoot_k, settling_s or None, hold_deviation_k, ripple_k) of one run."""
    pre = get_preset('pipeline')
    pc = PlantConfig(preset='pipeline', sample_period_s=H_S, flow_velocity_m_s=velocity_m_s,
                     initial_rise_k=HOLD_C - pre.ambient_c)
    model = None if design_velocity_m_s is None else pre.discrete_model(design_velocity_m_s, H_S)
    ctl, cmd = build('ladrc', 'robust', pc, model=model, preset=pre)
    tr = simulate(pc, ctl, cmd, HOLD_C, STEP_AT_S + AFTER_S,
                  setpoint_schedule=[(STEP_AT_S, STEP_C)], preset=pre, supervision='node')
    t, y = tr.time_s, tr.true_c
    after = t >= STEP_AT_S
    hold = (t >= STEP_AT_S - HOLD_WINDOW_S) & ~after
    overshoot = max(0.0, float(np.max(y[after])) - STEP_C)
    settle = settling_time_s(t[after] - STEP_AT_S, y[after], STEP_C, band=0.02, initial=HOLD_C)
    hold_dev = float(np.max(np.abs(y[hold] - HOLD_C)))
    tail = y[t >= STEP_AT_S + AFTER_S - RIPPLE_WINDOW_S]
    ripple = float(np.max(tail) - np.min(tail))
    return overshoot, settle, hold_dev, ripple, tr.trips


def main():
    pre = get_preset('pipeline')
    line = pre.line
    rows, ripples = [], {}
    print('| flow [m/s] | outlet with heating off [C] | gain [1e-3 K/W] | tau [s] '
          '| dead time [s] | overshoot of a 76 -> 80 C step [K] | 2 % settling [s] '
          '| largest deviation holding 76 C [K] | ripple [K] |')
    print('| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |')
    for v in FLOWS_M_S:
        m = pre.discrete_model(v, H_S)
        _, _, dead_s = line.fopdt_s(v)
        ov, st, hd, rp, trips = closed_loop_row(v)
        ripples[v] = (ov, rp)
        st_txt = 'not within 0.08 K' if st is None else f'{st:.0f}'
        trip_txt = f' ({trips} trips)' if trips else ''
        print(f'| {v:g} | {line.zero_power_outlet_c(v, pre.ambient_c):.1f} '
              f'| {m.gain_k_per_w * 1e3:.3f} | {m.time_constant_s:.0f} | {dead_s:.0f} '
              f'| {ov:.2f} | {st_txt} | {hd:.2f}{trip_txt} | {rp:.2f} |')
        rows.append((v, ov, rp))
    print()
    print('| flow [m/s] | overshoot, 0.5 m/s design / scheduled [K] '
          '| ripple, 0.5 m/s design / scheduled [K] |')
    print('| ---: | ---: | ---: |')
    for v in SCHEDULED_FLOWS_M_S:
        ov_s, _, _, rp_s, _ = closed_loop_row(v, design_velocity_m_s=v)
        ov, rp = ripples[v]
        print(f'| {v:g} | {ov:.2f} / {ov_s:.2f} | {rp:.2f} / {rp_s:.2f} |')


if __name__ == '__main__':
    main()
