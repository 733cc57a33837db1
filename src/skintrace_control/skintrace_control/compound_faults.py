"""Compound faults on the paper plant, in-process: the heater-gap bridge under
gaps, late restart requests and controller kills far denser than one fault at a
time (pure: numpy, the supervised loop, the plant simulator; no ROS).

The supervised loop (:class:`~skintrace_control.supervised_loop.SupervisedLoop`)
with the robust LADRC, the paper plant (D(z) at the input), the converter
reporting what it applied. From sample ``start`` on, seeded at random:

- heater gaps: each interval has a ``gap_share`` chance of 0 Hz whatever the loop
  asked (the commander's watchdog before a late answer), and the converter's report
  of it, with its watchdog flag, asks for a restart 1-3 samples later;
- controller kills: each sample has a ``kill_share`` chance that the controller dies
  for 2-6 samples (the converter's watchdog holds 0 Hz) and a new one starts from the
  converter's history (``note_applied`` + ``initialise``, as a restarted node does).

The plant's flow may differ from the one the controller was designed for (0.5 m/s).
``bench/bench_bridge_sweep.py`` sweeps seeds and flows; the tests run a few seeds.
"""

import math

import numpy as np

H_NS = 10 ** 10
SETPOINT_C = 80.0


def compound_fault_peak_c(seed, n=700, flow_velocity_m_s=0.5, start=300, gap_share=0.04,
             kill_share=0.02):
    """Peak true temperature [degC] from sample ``start`` on, for one seed."""
    from skintrace_control.closed_loop import build
    from skintrace_control.supervised_loop import SupervisedLoop
    from skintrace_control.supervision import SupervisionConfig, Supervisor
    from skintrace_plant.simulator import PlantConfig, PlantSimulator
    rng = np.random.default_rng(seed)
    sim = PlantSimulator(PlantConfig(disturbance='input', flow_velocity_m_s=flow_velocity_m_s))

    def new_loop():
        ctl, com = build('ladrc', 'robust', PlantConfig(disturbance='input'))
        return (SupervisedLoop(ctl, Supervisor(SupervisionConfig()), setpoint_c=SETPOINT_C,
                               applied_power_timeout_s=0.0, sample_period_s=10.0), ctl, com)

    loop, ctl, com = new_loop()
    ctl.reset(sim.measurement(), 0.0)
    com.reset(0.0)
    reports, restarts = [], set()
    dead_until, peak, k = -1, -math.inf, 0
    while k < n:
        if k > start and dead_until < k and rng.random() < kill_share:
            dead_until = k + int(rng.integers(2, 7))
        if k <= dead_until:                      # no controller: the converter at 0 Hz
            rec = sim.step(0.0)
            reports.append((k * H_NS, rec.power_w))
            if k == dead_until:                  # a new controller from the history
                loop, ctl, com = new_loop()
                for stamp, p in reports[-40:]:
                    loop.note_applied(stamp, p)
                loop.initialise((k + 1) * H_NS, sim.measurement(), reports[-1][1])
                com.reset(reports[-1][1])
        else:
            if k in restarts:
                loop.request_restart("the converter's own watchdog acted")
            (ans,) = loop.on_sample(k * H_NS, sim.measurement())
            c = com.command(ans.power_w)
            gap = k > start and rng.random() < gap_share
            rec = sim.step(0.0 if gap else c.frequency_hz)
            loop.on_applied(k * H_NS, rec.power_w, source='converter')
            reports.append((k * H_NS, rec.power_w))
            if gap:
                restarts.add(k + 1 + int(rng.integers(0, 3)))
        k += 1
        if k > start:
            peak = max(peak, sim.true_temperature_c())
    return peak
