"""``skintrace up --container``: turn the node specs of a launch (all circuits) into
one ``node_container`` process plus the processes of nodes that cannot share it.
No rclpy here (the container itself is :mod:`skintrace_bringup.container`)."""

import json
import os

from .container import EXIT_FAULT, containable, spec_to_dict
from .launch_file import NodeSpec


class ContainerPlan:
    """What the runner needs to know about the container process.

    Attributes
    ----------
    spec : NodeSpec
        The container's own process spec (``skintrace_bringup/node_container``).
    members : list of NodeSpec
        The nodes inside it, in start order.
    status_path : str
        Where the container writes ``{label: exit code}`` when it ends.
    """

    def __init__(self, spec, members, status_path):
        self.spec = spec
        self.members = members
        self.status_path = status_path

    @property
    def has_plants(self):
        return any(m.executable == 'pipe_plant' for m in self.members)

    def exit_codes(self, codes):
        """The runner's ``{label: code}`` with the container's entry followed by one per
        node inside it (from the status file; a container that died without writing
        it: every node gets the container's code, 1 if it had none)."""
        out = dict(codes)
        own = codes.get(self.spec.label)
        try:
            with open(self.status_path, encoding='utf-8') as fh:
                status = json.load(fh)
        except (OSError, ValueError):
            status = {m.label: (own if own not in (None, 0) else EXIT_FAULT)
                      for m in self.members}
        for m in self.members:
            out[m.label] = status.get(m.label)
        return out


def containerize(specs, log_dir):
    """Split ``specs`` into (process specs including the container, ContainerPlan)."""
    inside = [s for s in specs if containable(s)]
    outside = [s for s in specs if not containable(s)]
    os.makedirs(log_dir, exist_ok=True)
    spec_path = os.path.abspath(os.path.join(log_dir, 'node_container.spec.json'))
    status_path = os.path.abspath(os.path.join(log_dir, 'node_container.status.json'))
    with open(spec_path, 'w', encoding='utf-8') as fh:
        json.dump([spec_to_dict(s) for s in inside], fh, indent=1)
    if os.path.exists(status_path):
        os.remove(status_path)
    spec = NodeSpec(package='skintrace_bringup', executable='node_container',
                    args=['--spec', spec_path, '--status', status_path])
    # the container first: the runner stops the recorder last, as before
    return [spec] + outside, ContainerPlan(spec, inside, status_path)
