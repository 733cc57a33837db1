"""What ``skintrace commission`` adds around its graph runs: the in-process check of the
written parameter file on a clean measurement, and the stage lines a user reads.

- :func:`verify_clean`: the parameter file, built back as ``simulate --controller-params``
  builds it (the controller node's rules), run in-process on the plant of the
  graph's verification (the same flow step, the same D(z)) with the measurement
  noise set to 0, supervised as the node is. The command's plant is simulated, so the
  true plant is known; where there is none (a real pipe behind the field bridges) the
  identified model stands in for it and the report says so (``on``).
- :class:`StageLog`: one line on standard error as each stage starts and one as it
  ends, with its elapsed wall time.

Temperatures in degC, power in W, time in s.
"""

import argparse
import sys
import time

import numpy as np

#: ``verification_clean['on']``: what the in-process run was simulated on
ON_TRUE_PLANT = 'true plant (in-process)'
ON_IDENTIFIED_MODEL = 'identified model (no true plant; in-process)'


def verify_clean(params_path, plant_params, model_ref, n_setpoint, n_load, setpoint_c,
                 step_report, load_report, noise_c=0.0):
    """The in-process verification at ``noise_c`` [K] (0: clean; the noise seed is the
    graph verification's); the keys of the graph's ``verification`` (``step_report``'s,
    ``load``, ``samples``) and ``on``, ``noise_c``, ``modes``.

    Parameters
    ----------
    params_path : str
        The written parameter file.
    plant_params : dict or None
        The ``pipe_plant`` parameters of the graph's verification (its flow step
        included); None: no true plant, the identified model stands in.
    model_ref : str
        The identified model (a model file path or inline), used with None above.
    n_setpoint, n_load : int
        Samples of the setpoint step and of the flow step after it.
    setpoint_c : float
    step_report, load_report : callables
        The command's own report functions (the same keys as the graph's verification).
    """
    from skintrace_control.closed_loop import simulate
    from skintrace_control.supervision import SupervisionConfig
    from skintrace_plant.presets import get_preset
    from skintrace_plant.simulator import PlantConfig
    from .cli.simulate import controller_from_params
    if plant_params is not None:
        pc = PlantConfig.from_node_parameters(dict(plant_params, noise_std_c=float(noise_c)))
        on = ON_TRUE_PLANT
        preset = get_preset(plant_params.get('preset', 'paper'))
    else:
        pc = PlantConfig(preset=model_ref, noise_std_c=float(noise_c))
        on = ON_IDENTIFIED_MODEL
        preset = get_preset(model_ref)
    ctl, cmd = controller_from_params(params_path, pc, argparse.Namespace(
        inverse='model', slew_hz_per_s=None))
    tr = simulate(pc, ctl, cmd, setpoint_c, (n_setpoint + n_load) * pc.sample_period_s,
                  preset=preset, supervision=SupervisionConfig(sample_period_s=pc.sample_period_s))
    t, y = np.asarray(tr.time_s, dtype=float), np.asarray(tr.true_c, dtype=float)
    y0 = float(y[0])
    out = step_report(t[:n_setpoint], y[:n_setpoint], setpoint_c, y0)
    # (n_load 0: a setpoint step alone, the field's verification)
    out['load'] = (load_report(t, y, setpoint_c, n_setpoint, setpoint_c - y0) if n_load
                   else None)
    if plant_params is not None and n_load:
        out['load']['flow_step_m_s'] = [float(pc.flow_velocity_m_s)] + [
            float(v) for _, v in pc.velocity_steps]
    out['samples'] = int(y.size)
    out['on'] = on
    out['noise_c'] = float(noise_c)
    out['modes'] = [c['mode'] for c in tr.mode_changes]
    return out


class StageLog:
    """``skintrace commission: <stage> ...`` as a stage starts, ``... done in X s`` as it
    ends, on ``stream`` (standard error); silent when ``enabled`` is false (``--json``)."""

    def __init__(self, enabled=True, stream=None, clock=time.monotonic):
        self.enabled = bool(enabled)
        self._stream = stream
        self._clock = clock
        self._open = None

    def _write(self, text):
        if self.enabled:
            out = self._stream or sys.stderr
            out.write(f'skintrace commission: {text}\n')
            out.flush()

    def start(self, stage, detail=''):
        """Ends the stage still open, then starts ``stage``."""
        self.end()
        self._open = (stage, self._clock())
        self._write(f'{stage} ...' + (f' ({detail})' if detail else ''))

    def end(self, detail=''):
        """Ends the open stage (nothing when none is open)."""
        if self._open is None:
            return
        stage, t0 = self._open
        self._open = None
        self._write(f'{stage} done in {self._clock() - t0:.1f} s'
                    + (f': {detail}' if detail else ''))


__all__ = ['verify_clean', 'StageLog', 'ON_TRUE_PLANT', 'ON_IDENTIFIED_MODEL']
