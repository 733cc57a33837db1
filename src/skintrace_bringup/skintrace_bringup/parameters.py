"""Every node's parameter schema in one registry, the generated ``docs/parameters.md``,
and the checks of parameter files and launch descriptions against the schemas.

Pure (PyYAML and the schema modules; no rclpy). ``./skintrace param docs``
writes the documentation, ``./skintrace param check FILE`` checks a parameter
file, and ``./skintrace up`` runs :func:`check_specs` before it starts a node.
"""

import os

import yaml

from skintrace_infra.node_main import NODE_MAIN
from skintrace_infra.params import check_loop, loop_disagreements, markdown_table

from .scenario import node_parameters

#: Where the generated documentation lives in the repository.
DOCS_PATH = os.path.join('docs', 'parameters.md')


def schemas():
    """executable -> NodeSchema of every skintrace node (imports the schema modules)."""
    from skintrace_control.commander_params import FREQUENCY_COMMANDER
    from skintrace_control.controller_params import LADRC_CONTROLLER
    from skintrace_control.exciter_params import EXCITER
    from skintrace_plant.plant_params import PIPE_PLANT

    from .bag_params import BAG_PLAYER, BAG_RECORDER
    from .foxglove_params import FOXGLOVE_BRIDGE
    return {s.executable: s for s in (PIPE_PLANT, LADRC_CONTROLLER, FREQUENCY_COMMANDER,
                                      EXCITER, BAG_RECORDER, BAG_PLAYER, FOXGLOVE_BRIDGE)}


def _derived(executable, variant):
    if executable == 'pipe_plant':
        from skintrace_plant.plant_params import derived_defaults
        return derived_defaults()
    if executable == 'ladrc_controller':
        from skintrace_control.controller_params import derived_defaults
        return derived_defaults(variant or 'ladrc')
    return {}


def parameter_count():
    """Parameters documented: each (node, name) once, plus ``realtime_priority`` per node."""
    return sum(len(set(s.names())) + len(NODE_MAIN.specs) for s in schemas().values())


def render_docs():
    """The text of ``docs/parameters.md`` (deterministic)."""
    out = ['# Parameters of every skintrace node', '',
           'Generated from the parameter schemas (`skintrace_*/..._params.py`) by '
           '`./skintrace param docs --out docs/parameters.md`; `src/skintrace_bringup/test/test_parameters.py` fails when this file '
           'and the schemas differ. Each node declares its parameters from its schema, so '
           'the range, the choices and read-only here are what the node enforces: a value '
           'outside them is refused at start-up (one line, exit code 2) and by '
           '`ros2 param set` / `./skintrace param set` (the old value stays, the reason is '
           'returned).', '',
           'Columns: *type* is the ROS parameter type (no dynamic typing: a double wants '
           '`10.0`, not `10`); *range / choices* is inclusive; *read-only* parameters are '
           'fixed once the node runs (set them in the parameter file or with `-p`).', '',
           'Loop-wide values (`sample_period_s`, `f_max_hz`, and the design model: the '
           'controller\'s and the commander\'s `plant_preset`) must agree across the nodes of '
           'one circuit; `./skintrace up` and `./skintrace param check FILE` refuse a parameter '
           'file whose nodes disagree (the commander\'s `plant_preset` does not count when '
           '`k0_w_per_hz2` > 0). The plant\'s `preset` is the simulated truth, the stand-in '
           'for a real pipe: it may differ from the design model on purpose (commissioning, '
           'robustness runs).', '']
    out += ['## Every node', '', NODE_MAIN.summary, '', markdown_table(NODE_MAIN), '',
            'rclpy itself declares `use_sim_time` (bool, default false) on every node; the '
            'shipped parameter files set it true for the nodes that follow the plant\'s '
            '/clock.', '']
    for exe, schema in schemas().items():
        out += [f'## `{schema.node}`', '', schema.summary, '']
        if schema.variants:
            common = [s for s in schema.specs if not s.variant]
            if common:
                out += [markdown_table(schema, '', _derived(exe, None)), '']
            for variant, title in schema.variants.items():
                out += [f'### {title}', '', markdown_table(schema, variant,
                                                           _derived(exe, variant)), '']
        else:
            out += [markdown_table(schema, None, _derived(exe, None)), '']
        for note in schema.notes:
            out += [note, '']
    derived_note = ('Derived defaults show, in parentheses, the value for the shipped '
                    'configuration (`config/paper.yaml`: paper preset, h = 10 s, '
                    'f_max = 300 Hz, LADRC tuning robust).')
    out += ['## Notes', '', derived_note, '']
    return '\n'.join(out).rstrip() + '\n'


# --- parameter files and launch descriptions ------------------------------------

def load_param_file(path):
    """The document of a ROS parameter file (a mapping of node keys)."""
    try:
        with open(path, encoding='utf-8') as fh:
            doc = yaml.safe_load(fh)
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f'{path}: cannot read the parameter file ({exc})') from None
    if not isinstance(doc, dict):
        raise ValueError(f'{path}: not a ROS parameter file (a mapping of node names)')
    return doc


def _parse_override(text):
    """A ``-p name:=value`` value as ROS reads it (YAML)."""
    try:
        return yaml.safe_load(text) if isinstance(text, str) else text
    except yaml.YAMLError:
        return text


def effective_parameters(spec, documents=None):
    """name -> value of one launch NodeSpec: its parameter files, then its ``name:=value``
    entries (later wins, as rcl applies them); ``documents``: path -> parsed file cache."""
    documents = {} if documents is None else documents
    name = spec.name or spec.executable
    out = {}
    for path in spec.param_files:
        if path not in documents:
            documents[path] = load_param_file(path)
        out.update(node_parameters(documents[path], name))
    out.update({k: _parse_override(v) for k, v in spec.params.items()})
    return out


def problems(params_by_node):
    """Lines for values their specs reject, then loop-wide disagreements.

    ``params_by_node``: executable -> {name: value}.
    """
    known = schemas()
    lines = []
    for exe, values in params_by_node.items():
        schema = known.get(exe)
        if schema is None:
            continue
        variant = None
        if exe == 'ladrc_controller':
            from skintrace_control.controller_params import variant_of
            variant = variant_of(values.get('controller_type', 'ladrc'))
        for name, reason in schema.check(values, variant):
            lines.append(f'{schema.node} {name}: {reason}')
    return lines + loop_disagreements(params_by_node, known)


def check_param_file(path):
    """Problems of one parameter file for one circuit of its nodes (empty: fine)."""
    doc = load_param_file(path)
    per_node = {exe: node_parameters(doc, s.node) for exe, s in schemas().items()}
    return problems(per_node)


def check_specs(specs):
    """Raise ValueError (one line) when the nodes of one circuit disagree on a loop-wide
    value. ``specs``: launch NodeSpecs of one circuit (one namespace)."""
    documents = {}
    per_node = {}
    for spec in specs:
        if spec.executable in per_node:
            continue   # one circuit has one node of each kind
        per_node[spec.executable] = effective_parameters(spec, documents)
    check_loop(per_node, schemas(), where='parameter files')
