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
    from skintrace_field.field_params import CONVERTER_BRIDGE, TEMPERATURE_BRIDGE
    from skintrace_plant.plant_params import PIPE_PLANT
    from skintrace_protection.limiter_params import TEMPERATURE_LIMITER

    from .bag_params import BAG_PLAYER, BAG_RECORDER
    from .foxglove_params import FOXGLOVE_BRIDGE
    from .opcua_params import OPCUA_GATEWAY
    return {s.executable: s for s in (PIPE_PLANT, LADRC_CONTROLLER, FREQUENCY_COMMANDER,
                                      TEMPERATURE_LIMITER, EXCITER, BAG_RECORDER, BAG_PLAYER,
                                      FOXGLOVE_BRIDGE, OPCUA_GATEWAY, CONVERTER_BRIDGE,
                                      TEMPERATURE_BRIDGE)}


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
        if len(schema.envelope):
            out += ['Safety envelope: rules across parameters, judged at start-up, on every '
                    'set (a set that breaks one is refused, names the rule and keeps the old '
                    'value), by `./skintrace param check` and `./skintrace up` on parameter '
                    'files, and on the flags of `simulate` and `commission`:', '',
                    schema.envelope.markdown(), '']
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
    schema = schemas().get(spec.executable)
    for k, v in spec.params.items():
        kind = None
        if schema is not None:
            try:
                kind = schema.spec(k).kind
            except KeyError:
                pass
        # a string parameter's override is its text ('' stays '', 'true' stays 'true')
        out[k] = v if kind == 'str' and isinstance(v, str) else _parse_override(v)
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
        bad = schema.check(values, variant)
        for name, reason in bad:
            lines.append(f'{schema.node} {name}: {reason}')
        if not bad:
            for rule, reason in schema.envelope_violations(values, variant):
                lines.append(f'{schema.node}: rule {rule}: {reason}')
    order = protection_order(params_by_node)
    return lines + loop_disagreements(params_by_node, known) + ([order] if order else [])


def _default(exe, name):
    return next(sp.default for sp in schemas()[exe].specs if sp.name == name)


def protection_order(params_by_node):
    """A line when the temperature limiter's ``limit_c`` does not lie above the
    controller's ``trip_c`` (the controller must trip first; the limiter is the
    independent back-up), else None. ``params_by_node``: executable -> {name: value}."""
    lim, ctl = params_by_node.get('temperature_limiter'), params_by_node.get('ladrc_controller')
    if lim is None or ctl is None:
        return None
    try:
        limit = float(lim.get('limit_c', _default('temperature_limiter', 'limit_c')))
        trip = float(ctl.get('trip_c', _default('ladrc_controller', 'trip_c')))
    except (TypeError, ValueError):
        return None          # a bad value: its own check says so
    if limit > trip:
        return None
    return (f'temperature_limiter limit_c ({limit:g} degC) must lie above ladrc_controller '
            f'trip_c ({trip:g} degC): the controller trips first, the limiter is the back-up')


#: Parameters rclpy itself declares or reads on every node.
RCLPY_PARAMETERS = ('use_sim_time', 'start_type_description_service')


def _suggest(word, known):
    import difflib
    close = difflib.get_close_matches(word, list(known), n=1)
    return f"; did you mean '{close[0]}'?" if close else ''


def unknown_entries(doc):
    """Lines for the node names and parameter keys of a parameter-file document that no
    skintrace node has (a misspelt name would be ignored at run time); empty: none."""
    known = schemas()
    common = set(RCLPY_PARAMETERS) | set(NODE_MAIN.names())
    by_node = {s.node: set(s.names()) | common for s in known.values()}
    every = set().union(*by_node.values())
    lines = []
    for key, block in doc.items():
        if not isinstance(key, str) or not isinstance(block, dict) \
                or not isinstance(block.get('ros__parameters', {}), dict) \
                or set(block) - {'ros__parameters'}:
            lines.append(f'{key!r}: not a node_name: ros__parameters: block')
            continue
        name = key.rstrip('/').split('/')[-1]
        params = block.get('ros__parameters') or {}
        if name in ('**', '*'):
            names, owner = every, 'any node'
        elif name in by_node:
            names, owner = by_node[name], name
        else:
            lines.append(f"{key}: unknown node '{name}' (skintrace nodes: "
                         f"{', '.join(sorted(by_node))}){_suggest(name, by_node)}")
            continue
        for param in params:
            if str(param) in names or str(param).startswith('qos_overrides.'):
                continue
            lines.append(f"{key}: unknown parameter '{param}' of {owner}"
                         f"{_suggest(str(param), names)}")
    return lines


def check_param_file(path):
    """Problems of one parameter file for one circuit of its nodes (empty: fine):
    unknown node names and parameter keys, values their specs or the envelope reject,
    loop-wide disagreements."""
    doc = load_param_file(path)
    per_node = {exe: node_parameters(doc, s.node) for exe, s in schemas().items()}
    return unknown_entries(doc) + problems(per_node)


def check_specs(specs):
    """Raise ValueError (one line) when the nodes of one circuit disagree on a loop-wide
    value. ``specs``: launch NodeSpecs of one circuit (one namespace)."""
    documents = {}
    per_node = {}
    for spec in specs:
        if spec.executable in per_node:
            continue   # one circuit has one node of each kind
        per_node[spec.executable] = effective_parameters(spec, documents)
    found = [f'{path}: {line}' for path, doc in documents.items()
             for line in unknown_entries(doc)]
    if found:
        raise ValueError('parameter files: ' + '; '.join(found))
    check_loop(per_node, schemas(), where='parameter files')
    found = problems(per_node)
    if found:
        raise ValueError('parameter files: ' + '; '.join(found))


def check_flags(executable, values, flags, variant=None):
    """Raise ValueError (one line) when the values a verb's flags give a node break its
    safety envelope; the line names the rule and the flags.

    Parameters
    ----------
    executable : str
        The node the values are for (``'ladrc_controller'``, ``'exciter'``).
    values : dict
        parameter name -> value (the rest take the node's defaults).
    flags : dict
        parameter name -> the flag that set it (``{'setpoint_c': '--setpoint-c'}``).
    """
    schema = schemas()[executable]
    found = schema.envelope_violations(values, variant)
    if found:
        rule, reason = found[0]
        given = ', '.join(f'{flag} {_flag_value(values.get(name))}'
                          for name, flag in flags.items() if name in values)
        raise ValueError(f'{given}: rule {rule} of {schema.node}: {reason}')


def _flag_value(v):
    return f'{v:g}' if isinstance(v, float) else str(v)
