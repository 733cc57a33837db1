"""A ROS parameter file (``config/*.yaml``) as the in-process closed loop it describes.

``make demo`` and the lockstep equality test compare a ROS run with
:func:`skintrace_control.closed_loop.simulate` of *the same* configuration; this
module reads that configuration from the parameter file the nodes were started
with, instead of restating it in code. Pure Python (PyYAML), no rclpy.

Only what the nodes read is used: ``pipe_plant`` through
:meth:`skintrace_plant.simulator.PlantConfig.from_node_parameters`,
``ladrc_controller`` (``controller_type``, ``tuning``, ``setpoint_c``) and
``frequency_commander`` (``inverse``, ``slew_rate_hz_per_s``). Node keys may use
the ``/**/`` wildcard of ROS parameter files.
"""

from dataclasses import dataclass

import yaml

from skintrace_plant.simulator import PlantConfig


@dataclass(frozen=True)
class Scenario:
    """The closed loop of one parameter file.

    Attributes
    ----------
    plant : PlantConfig
    controller_type : str
    tuning : str
    setpoint_c : float
        [degC]
    inverse : str
    slew_rate_hz_per_s : float or None
        None: no slew limit.
    """

    plant: PlantConfig
    controller_type: str = 'ladrc'
    tuning: str = 'robust'
    setpoint_c: float = 80.0
    inverse: str = 'model'
    slew_rate_hz_per_s: float = None

    def simulate(self, duration_s):
        """:func:`skintrace_control.closed_loop.simulate` of this scenario, supervised
        as the node is."""
        from skintrace_control.closed_loop import build, simulate
        ctl, cmd = build(self.controller_type, self.tuning, self.plant, inverse=self.inverse,
                         slew_rate_hz_per_s=self.slew_rate_hz_per_s)
        # supervised as the ladrc_controller node is (its default supervision)
        return simulate(self.plant, ctl, cmd, self.setpoint_c, duration_s, supervision='node')


def node_parameters(document, node_name):
    """``ros__parameters`` of ``node_name`` in a parameter-file document (dict).

    Keys ``node_name``, ``/node_name``, ``/**/node_name`` and ``/**`` all apply;
    later, more specific keys win (as in a ROS parameter file read by rcl).
    """
    out = {}
    for key in ('/**', f'/**/{node_name}', node_name, f'/{node_name}'):
        block = (document or {}).get(key)
        if isinstance(block, dict):
            out.update(block.get('ros__parameters') or {})
    return out


def load_scenario(path):
    """The :class:`Scenario` of the parameter file at ``path``.

    Raises
    ------
    ValueError
        When the file is not a parameter-file mapping or holds invalid values.
    """
    with open(path, encoding='utf-8') as fh:
        doc = yaml.safe_load(fh)
    if not isinstance(doc, dict):
        raise ValueError(f'{path}: not a ROS parameter file (a mapping of node names)')
    plant = node_parameters(doc, 'pipe_plant')
    ctl = node_parameters(doc, 'ladrc_controller')
    cmd = node_parameters(doc, 'frequency_commander')
    slew = float(cmd.get('slew_rate_hz_per_s', 0.0))
    return Scenario(plant=PlantConfig.from_node_parameters(plant),
                    controller_type=ctl.get('controller_type', 'ladrc'),
                    tuning=ctl.get('tuning', 'robust'),
                    setpoint_c=float(ctl.get('setpoint_c', 80.0)),
                    inverse=cmd.get('inverse', 'model'),
                    slew_rate_hz_per_s=slew or None)
