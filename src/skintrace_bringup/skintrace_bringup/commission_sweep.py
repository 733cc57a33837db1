"""Measurement quality against a commissioned controller: the plants, the in-process
commissioning and the sweep that the control-target gate and the bench share.

A pipe is commissioned at one measurement quality (its own noise), but the controller
runs on whatever the transmitter gives: a clean reading (a noise-free simulation, a
0.1 K resolution transmitter on a quiet pipe) must not be the hard case. The sweep runs
a commissioned parameter file, built back the way ``simulate --controller-params``
builds it, on the *true* plant (its D(z) and static curve, which the tuning did not see)
at each :data:`MEASUREMENT_LEVELS` entry, supervised as the controller node is, and
scores it against :data:`OVERSHOOT_LIMIT_PCT` and :data:`SETTLING_LIMIT_FLOORS` times
the delay floor ``(d + 1) h`` of the true plant.

Commissioning here is the command's own stages without the graph
(:func:`commission_inprocess`): the experiment (:class:`~skintrace_control.experiment.Experiment`)
on the plant simulator, the identification and tuning functions of
``skintrace commission``, its parameter file. What the graph adds (discovery, the
recorder, lockstep) is `commission`'s own tests' and bench's business.

Plants: :data:`BENCH_PLANTS` (the commissioning bench's twelve) and
:func:`generated_plants` (seeded draws over the same ranges; the CI gate takes three
plants, the bench all of them). Temperatures in degC, power in W, time in s.
"""

from dataclasses import dataclass
import math
import os

import numpy as np

#: the paper plant's static gain [K/Hz^2]; a bench plant's gain is given as a multiple
PAPER_GAIN_K_PER_HZ2 = 0.67 * 0.0023 / (1 - 0.2308)
#: the measurement levels: (label, noise std [K], transmitter resolution [K])
MEASUREMENT_LEVELS = (('noise 0', 0.0, 0.0), ('noise 0.05', 0.05, 0.0),
                      ('noise 0.1', 0.1, 0.0), ('noise 0.3', 0.3, 0.0),
                      ('noise 0.5', 0.5, 0.0), ('0.1 K resolution', 0.0, 0.1))
OVERSHOOT_LIMIT_PCT = 5.0
SETTLING_LIMIT_FLOORS = 4.0


@dataclass(frozen=True)
class SweepPlant:
    """One true plant and the quality it is commissioned at.

    Parameters
    ----------
    name : str
    d : int
        Dead time [samples] (a Hammerstein plant; ignored with ``preset``).
    a1 : float
        Pole coefficient (``y(k+1) = -a1 y(k) + b1 u(k-d)``).
    gain_x : float
        Static gain as a multiple of the paper plant's [-].
    disturbance : {'none', 'input'}
        D(z) = 1 + 0.5 z^-1 at the plant input, unseen by the model structure.
    noise_c : float
        Measurement noise the plant is commissioned at [K].
    setpoint_c : float
    preset : str or None
        A registered preset ('physical') instead of a generated model file.
    velocity_m_s : float or None
        Flow [m/s] (None: the preset's nominal).
    """

    name: str
    d: int
    a1: float
    gain_x: float
    disturbance: str = 'none'
    noise_c: float = 0.2
    setpoint_c: float = 80.0
    preset: str = None
    velocity_m_s: float = None

    @property
    def b1(self):
        return self.gain_x * PAPER_GAIN_K_PER_HZ2 / 0.67 * (1 + self.a1)

    def model_doc(self):
        """The plant's ``model:`` file mapping (k0 = 0.67 W/Hz^2, h = 10 s)."""
        return {'model': {'type': 'hammerstein', 'name': self.name, 'k0_w_per_hz2': 0.67,
                          'a1': float(self.a1), 'b1': float(self.b1), 'd': int(self.d),
                          'sample_period_s': 10.0, 'nominal_velocity_m_s': 0.5,
                          'ambient_c': 0.0, 'source': 'commissioning sweep'}}

    def write(self, directory):
        """The preset name or the path of a model file written into ``directory``."""
        if self.preset:
            return self.preset
        import yaml
        path = os.path.join(directory, f'{self.name}.yaml')
        with open(path, 'w', encoding='utf-8') as fh:
            yaml.safe_dump(self.model_doc(), fh)
        return path


#: the commissioning bench's plants (bench/bench_commission.py)
BENCH_PLANTS = (
    SweepPlant('paper', 6, -0.2308, 1.0, 'none', 0.2),
    SweepPlant('d2-fast-low', 2, -0.02, 0.4, 'none', 0.1, 60.0),
    SweepPlant('d10-slow-high', 10, -0.9, 2.5, 'input', 0.5),
    SweepPlant('d4-mid', 4, -0.5, 1.5, 'input', 0.3),
    SweepPlant('d8-slow', 8, -0.7, 0.7, 'none', 0.4),
    SweepPlant('d3-fast-high', 3, -0.1, 2.0, 'input', 0.2),
    SweepPlant('d5-slow', 5, -0.8, 1.2, 'none', 0.5),
    SweepPlant('d9-input', 9, -0.3, 0.8, 'input', 0.1),
    SweepPlant('d7-high', 7, -0.6, 2.5, 'none', 0.3),
    SweepPlant('physical-0.3', 6, 0.0, 0.0, 'none', 0.3, 80.0, 'physical', 0.3),
    SweepPlant('physical-0.5', 6, 0.0, 0.0, 'none', 0.3, 80.0, 'physical', 0.5),
    SweepPlant('physical-0.8', 6, 0.0, 0.0, 'none', 0.3, 80.0, 'physical', 0.8),
)

#: a slow pipe with a dead time longer than the flatline check's 12 samples,
#: commissioned on a noisy measurement (0.4 K)
LONG_DELAY_PLANT = SweepPlant('d13-slow', 13, -0.75, 0.0011 / (PAPER_GAIN_K_PER_HZ2 / 0.67 * 0.25),
                              'none', 0.4)


def generated_plants(n=20, seed=2029):
    """``n`` plants drawn with numpy's PCG64 from ``[seed, i]``: d 2..14, a1 in
    [-0.92, -0.02], static gain x0.6..2.5 of the paper's, D(z) at the input on every
    third, commissioning noise 0.1..0.5 K, setpoint 80 C (reachable: at f_max every
    one holds at least 1.3 x the rise)."""
    out = []
    for i in range(int(n)):
        rng = np.random.default_rng([int(seed), i])
        d = int(rng.integers(2, 15))
        a1 = -float(rng.uniform(0.02, 0.92))
        gain_x = float(np.exp(rng.uniform(np.log(0.6), np.log(2.5))))
        noise = float(np.round(rng.uniform(0.1, 0.5), 2))
        dist = 'input' if i % 3 == 2 else 'none'
        out.append(SweepPlant(f'gen{i:02d}-d{d}', d, round(a1, 4), round(gain_x, 3), dist,
                              noise))
    return tuple(out)


#: the control-target gate's three plants: the long dead time, the paper's, a D(z) one
GATE_PLANTS = (LONG_DELAY_PLANT, BENCH_PLANTS[0], BENCH_PLANTS[2])


# --- in-process commissioning ---------------------------------------------------------
def _plant_config(plant, preset_ref, noise_c, seed, resolution_c=0.0, h=10.0, f_max=300.0):
    from skintrace_plant.presets import get_preset
    from skintrace_plant.simulator import PlantConfig
    pre = get_preset(preset_ref)
    v = plant.velocity_m_s or pre.nominal_velocity_m_s
    return PlantConfig(preset=preset_ref, sample_period_s=h, flow_velocity_m_s=float(v),
                       disturbance=plant.disturbance, noise_std_c=float(noise_c),
                       seed=int(seed), f_max_hz=f_max, resolution_c=float(resolution_c)), pre


def experiment_samples(plant, preset_ref, seed=0, max_samples=150, h=10.0, f_max=300.0):
    """The open-loop experiment of ``skintrace commission`` on the plant simulator at the
    plant's commissioning noise: arrays as ``identification_samples`` reads them from
    the experiment bag (``y`` at t_k, ``f`` and ``p`` over [t_k, t_k+1), NaN after the
    last)."""
    from skintrace_control.experiment import Experiment, ExperimentConfig
    from skintrace_plant.simulator import PlantSimulator
    pc, pre = _plant_config(plant, preset_ref, plant.noise_c, seed, h=h, f_max=f_max)
    sim = PlantSimulator(pc, preset=pre)
    exp = Experiment(ExperimentConfig(sample_period_s=h, f_max_hz=f_max,
                                      setpoint_c=plant.setpoint_c,
                                      max_temperature_c=plant.setpoint_c + 10.0,
                                      max_samples=int(max_samples), seed=int(seed)))
    n = int(max_samples)
    y, f, p = np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan)
    for k in range(n):
        y[k] = sim.measurement()
        f[k] = exp.update(y[k])
        if k < n - 1:
            p[k] = sim.step(f[k]).power_w
        if exp.phase == 'aborted':
            raise RuntimeError(f'{plant.name}: experiment aborted: {exp.reason}')
    return {'y': y, 'f': f, 'p': p, 'h': h, 't': np.arange(n) * h}


def commission_inprocess(plant, directory, seed=0, f_max=300.0):
    """Experiment, identification and tuning of ``skintrace commission`` in-process;
    writes ``model.yaml`` and ``params.yaml`` into ``directory`` (the parameter file
    names the model by its path) and returns their paths and the identified model."""
    from skintrace_control import commission_tuning as ct
    from skintrace_plant.thermal import DiscreteFOPDT
    from .commission_io import atomic_yaml, params_doc, write_model
    from .commissioning import identify_from_bag
    os.makedirs(directory, exist_ok=True)
    preset_ref = plant.write(directory)
    h = 10.0
    data = experiment_samples(plant, preset_ref, seed=seed, h=h, f_max=f_max)
    res, k0, curve, note = identify_from_bag(data, f_max)
    model = DiscreteFOPDT(res.a1, res.b1, res.d, h)
    model_path = os.path.join(directory, 'model.yaml')
    pre = write_model(model_path, res, k0, curve, note)
    nl = pre.nonlinearity(f_max)
    pmin, pmax = float(nl.power_w(0.0)), float(nl.max_power_w)
    rise = plant.setpoint_c - res.ambient_c
    lad = ct.commissioned_ladrc(model, rise, pmin, pmax, seed=seed)['ladrc']['config']
    params_path = os.path.join(directory, 'params.yaml')
    atomic_yaml(params_path, params_doc(lad, model_path, plant.setpoint_c, f_max, h,
                                         ambient_c=res.ambient_c))
    return {'preset': preset_ref, 'model_file': model_path, 'params_file': params_path,
            'identified': {'a1': res.a1, 'b1': res.b1, 'd': int(res.d), 'k0': k0}}


# --- the sweep --------------------------------------------------------------------------
def true_floor_s(plant, preset_ref, h=10.0):
    """The true plant's delay floor ``(d + 1) h`` [s]."""
    from skintrace_plant.presets import get_preset
    pre = get_preset(preset_ref)
    m = pre.discrete_model(plant.velocity_m_s or pre.nominal_velocity_m_s, h)
    return (int(m.d) + 1) * h


def run_level(params_file, plant, preset_ref, noise_c, resolution_c=0.0, seed=0,
              duration_s=None):
    """The parameter file on the true plant at one measurement quality, supervised as the
    node is; returns settling [s], overshoot [%], the floor [s] and the mode changes."""
    import argparse
    from skintrace_control.closed_loop import simulate
    from skintrace_control.supervision import SupervisionConfig
    from .cli.simulate import controller_from_params
    pc, pre = _plant_config(plant, preset_ref, noise_c, seed, resolution_c)
    ctl, cmd = controller_from_params(params_file, pc, argparse.Namespace(
        inverse='model', slew_hz_per_s=None))
    floor = true_floor_s(plant, preset_ref)
    dur = duration_s or max(1500.0, 30.0 * floor)
    tr = simulate(pc, ctl, cmd, plant.setpoint_c, dur, preset=pre,
                  supervision=SupervisionConfig(sample_period_s=pc.sample_period_s))
    m = tr.metrics()
    return {'settling_time_s': m['settling_time_s'], 'overshoot_pct': m['overshoot_pct'],
            'floor_s': floor, 'modes': [c['mode'] for c in tr.mode_changes]}


def sweep(params_file, plant, preset_ref, levels=MEASUREMENT_LEVELS, seed=0):
    """:func:`run_level` at every level, each scored against the limits: a list of dicts
    with ``label``, ``noise_c``, ``resolution_c``, the metrics, ``settling_floors`` and
    ``pass_``."""
    rows = []
    for label, noise, res in levels:
        r = run_level(params_file, plant, preset_ref, noise, res, seed)
        ts = r['settling_time_s']
        floors = math.inf if ts is None else ts / r['floor_s']
        rows.append(dict(r, label=label, noise_c=noise, resolution_c=res,
                         settling_floors=floors,
                         pass_=bool(r['overshoot_pct'] <= OVERSHOOT_LIMIT_PCT
                                    and floors <= SETTLING_LIMIT_FLOORS)))
    return rows


def sweep_plant(plant, directory, seed=0, levels=MEASUREMENT_LEVELS):
    """Commission ``plant`` in-process (:func:`commission_inprocess`) and sweep its
    parameter file; returns the commissioning's paths and the rows of :func:`sweep`."""
    com = commission_inprocess(plant, directory, seed=seed)
    return dict(com, plant=plant.name, rows=sweep(com['params_file'], plant, com['preset'],
                                                  levels, seed))


__all__ = ['SweepPlant', 'BENCH_PLANTS', 'LONG_DELAY_PLANT', 'GATE_PLANTS', 'generated_plants',
           'MEASUREMENT_LEVELS', 'OVERSHOOT_LIMIT_PCT', 'SETTLING_LIMIT_FLOORS',
           'commission_inprocess', 'experiment_samples', 'run_level', 'sweep', 'sweep_plant']
