"""Parameters declared once: a schema per node, and the runtime that applies it.

The generate_parameter_library idea in plain Python: every parameter of a node
is one :class:`ParamSpec` (name, type, default, unit, description, range,
choices, read-only) in a :class:`NodeSchema`, and everything else is derived
from it, so no range or choice list is written twice:

- the ``rcl_interfaces/ParameterDescriptor`` (typed, with the floating-point or
  integer range, ``read_only``, ``additional_constraints`` naming the choices):
  :func:`descriptor`;
- the validation with a reason (type, finiteness, range, choices):
  :meth:`ParamSpec.check`, run at declaration (:func:`declare`: a bad start-up
  value is a ``ValueError``, which :func:`skintrace_infra.node_main.run_node`
  turns into one line and exit code 2) and on every set
  (:class:`ParameterValidator`: a rejected set keeps the old value and says why);
- the user documentation (``docs/parameters.md``): :func:`markdown_table`;
- the check that loop-wide values agree across the nodes of a circuit
  (:func:`loop_disagreements`);
- the node's safety envelope (:class:`Envelope`): named rules that join several
  parameters (a setpoint with its alarm band below the trip, the alarms ordered,
  the power limits ordered...), declared beside the schema and judged on every
  path a value takes: at start-up and on every set (:class:`ParameterValidator`),
  and by the offline checks of parameter files and CLI flags
  (:meth:`NodeSchema.envelope_violations`).

The schema half of this module is pure (no rclpy at module level): schema
modules beside each node (``skintrace_control/controller_params.py`` ...) and the
documentation generator import it without ROS. :func:`descriptor`,
:func:`declare` and :class:`ParameterValidator` import rclpy when called.
"""

from dataclasses import dataclass, field, replace
import math
import os

#: Parameter kinds: the Python types of the values, and their ROS names.
KINDS = {
    'bool': 'PARAMETER_BOOL',
    'int': 'PARAMETER_INTEGER',
    'float': 'PARAMETER_DOUBLE',
    'str': 'PARAMETER_STRING',
    'float[]': 'PARAMETER_DOUBLE_ARRAY',
    'str[]': 'PARAMETER_STRING_ARRAY',
}

#: rclpy's relative tolerance at the ends of a floating-point range (Node.PARAM_REL_TOL):
#: a value that rclpy takes at an end is taken here too.
REL_TOL = 1e-6


@dataclass(frozen=True)
class ParamSpec:
    """One parameter of one node.

    Parameters
    ----------
    name : str
    kind : {'bool', 'int', 'float', 'str', 'float[]', 'str[]'}
        Type of the value (the descriptor's type; no dynamic typing).
    default : object or None
        The default. None: the node derives it from other parameters when it
        declares it (``default_doc`` says how); for ``'str[]'`` None declares the
        parameter by type only (not set).
    description : str
        What the parameter does, for ``ros2 param describe`` and the docs.
    unit : str
        Physical unit of the value (``'s'``, ``'degC'``, ``'K'``, ``'W'``...);
        ``''`` when it has none.
    lo, hi : float or int, optional
        Inclusive range; both or neither.
    choices : tuple of str
        The only values a string parameter accepts.
    read_only : bool
        Fixed once the node is up (structural).
    default_doc : str
        How a derived default (``default is None``) comes about.
    loop_key : str, optional
        A loop-wide quantity this parameter carries: every node of one circuit
        that has a parameter with the same ``loop_key`` must hold the same value
        (:func:`loop_disagreements`).
    reference : str
        For thresholds: ``'absolute'`` or what the value is relative to
        (e.g. ``'relative to setpoint_c'``); ``''`` when not a threshold.
    variant : str
        Declared only in that variant of the node (e.g. ``'ladrc'`` or ``'pid'``
        for the controller); ``''``: always.
    """

    name: str
    kind: str
    default: object
    description: str
    unit: str = ''
    lo: object = None
    hi: object = None
    choices: tuple = ()
    read_only: bool = False
    default_doc: str = ''
    loop_key: str = None
    reference: str = ''
    variant: str = ''

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f'{self.name}: kind must be one of {", ".join(KINDS)}, '
                             f'got {self.kind!r}')
        if (self.lo is None) != (self.hi is None):
            raise ValueError(f'{self.name}: give both lo and hi or neither')
        if self.lo is not None and self.kind not in ('int', 'float'):
            raise ValueError(f'{self.name}: a range needs an int or float parameter')
        if self.lo is not None and not self.lo <= self.hi:
            raise ValueError(f'{self.name}: lo {self.lo!r} > hi {self.hi!r}')
        if self.choices and self.kind != 'str':
            raise ValueError(f'{self.name}: choices need a str parameter')
        if self.default is not None and self.check(self.default):
            raise ValueError(f'{self.name}: default {self.default!r}: '
                             f'{self.check(self.default)}')

    def but(self, **changes):
        """This spec with some fields changed (a node's own default or description)."""
        return replace(self, **changes)

    @property
    def ros_type(self):
        """Name of the ``rcl_interfaces/ParameterType`` constant."""
        return KINDS[self.kind]

    def full_description(self):
        """Description with the unit, the reference and the choices, as the descriptor says it."""
        text = self.description
        if self.unit:
            text += f' [{self.unit}]'
        if self.reference:
            text += f' ({self.reference})'
        if self.choices:
            text += ' (one of: ' + ', '.join(self.choices) + ')'
        return text

    def constraints(self):
        """The ``additional_constraints`` text (choices), or ''."""
        return ('one of: ' + ', '.join(self.choices)) if self.choices else ''

    def check(self, value):
        """Why ``value`` is not acceptable for this parameter, or None.

        Type (bool is not a number; an int is accepted for a float, as a YAML
        ``10`` for ``10.0``), finiteness, the range (inclusive, with rclpy's
        tolerance at the ends) and the choices.
        """
        k = self.kind
        if k == 'bool':
            return None if isinstance(value, bool) else f'must be true or false, got {value!r}'
        if k == 'str':
            if not isinstance(value, str):
                return f'must be a string, got {value!r}'
            if self.choices and value not in self.choices:
                return f'must be one of {", ".join(self.choices)}, got {value!r}'
            return None
        if k in ('float[]', 'str[]'):
            if value is None and self.default is None:
                return None
            if isinstance(value, (str, bytes)) or not hasattr(value, '__iter__'):
                return f'must be a list, got {value!r}'
            for v in value:
                reason = (_number_reason(v, False) if k == 'float[]'
                          else (None if isinstance(v, str) else f'not a string: {v!r}'))
                if reason:
                    return f'element {reason}'
            return None
        reason = _number_reason(value, k == 'int')
        if reason:
            return reason
        if self.lo is not None and not _within(value, self.lo, self.hi, exact=k == 'int'):
            return f'must lie in [{self.lo:g}, {self.hi:g}], got {value:g}'
        return None

    def range_text(self):
        """``'[lo, hi]'``, ``'one of: ...'`` or ''."""
        if self.lo is not None:
            return f'[{_fmt(self.lo)}, {_fmt(self.hi)}]'
        if self.choices:
            return ', '.join(f'`{c}`' for c in self.choices)
        return ''


def as_kind(kind, value):
    """``value`` as the plain Python type of a parameter ``kind`` (numpy scalars and
    enums become what a YAML parameter file and ROS hold)."""
    if kind == 'int':
        return int(value)
    if kind == 'float':
        return float(value)
    if kind == 'bool':
        return bool(value)
    if kind == 'str':
        return str(getattr(value, 'value', value))
    if kind == 'float[]':
        return [float(v) for v in value]
    if kind == 'str[]':
        return [str(v) for v in value]
    raise ValueError(f'unknown parameter kind {kind!r}')


def _number_reason(value, integer):
    if isinstance(value, bool):
        return f'must be a number, got {value!r}'
    if integer:
        if not isinstance(value, int):
            return f'must be an integer, got {value!r}'
        return None
    if not isinstance(value, (int, float)):
        try:
            value = float(value)   # numpy scalars
        except (TypeError, ValueError):
            return f'must be a number, got {value!r}'
    if not math.isfinite(value):
        return f'must be finite, got {value!r}'
    return None


def _within(x, lo, hi, exact=False):
    """``x`` in [lo, hi]; a float range allows rclpy's relative tolerance at its ends, an
    integer range (rclpy's IntegerRange) none."""
    if lo <= x <= hi:
        return True
    if exact:
        return False
    return math.isclose(x, lo, rel_tol=REL_TOL) or math.isclose(x, hi, rel_tol=REL_TOL)


def _fmt(x):
    if isinstance(x, bool) or x is None:
        return str(x).lower() if isinstance(x, bool) else ''
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        text = f'{x:g}'
        return text if any(c in text for c in '.en') else text + '.0'   # 10.0: a double
    return str(x)


@dataclass(frozen=True)
class Rule:
    """One cross-parameter rule of a node's safety envelope.

    Parameters
    ----------
    name : str
        The rule's name, quoted in every refusal (``'alarm_band_below_trip'``).
    statement : str
        The rule in words, for the docs.
    check : callable
        ``check(values) -> str | None``: why ``values`` (name -> value, every
        parameter the rule ``needs`` present and not None) break the rule, or None.
    needs : tuple of str
        The parameters the rule reads; a rule is not judged while one of them has
        no value yet (a derived default not computed offline).
    """

    name: str
    statement: str
    check: object
    needs: tuple = ()

    def judge(self, values):
        """The reason ``values`` break this rule, or None (also when a needed value is
        unknown)."""
        if any(values.get(n) is None for n in self.needs):
            return None
        return self.check(values)


class Envelope:
    """The named cross-parameter rules of one node, in the order they are judged.

    Extensible by name: :meth:`add` a rule (another module may add one, e.g. a
    limiter's limit above ``trip_c``), :meth:`remove` one by name; a name is
    unique.
    """

    def __init__(self, rules=()):
        self._rules = {}
        for rule in rules:
            self.add(rule)

    def add(self, rule):
        """Add ``rule`` (a :class:`Rule`); ValueError when its name is taken."""
        if not isinstance(rule, Rule):
            raise ValueError(f'an envelope rule must be a Rule, got {type(rule).__name__}')
        if rule.name in self._rules:
            raise ValueError(f'envelope rule {rule.name!r} exists already')
        self._rules[rule.name] = rule
        return rule

    def remove(self, name):
        """Remove the rule called ``name`` (KeyError when there is none)."""
        del self._rules[name]

    def __contains__(self, name):
        return name in self._rules

    def __iter__(self):
        return iter(tuple(self._rules.values()))

    def __len__(self):
        return len(self._rules)

    def names(self):
        return list(self._rules)

    def violations(self, values):
        """``[(rule name, reason)]`` of every rule ``values`` (name -> value) break."""
        out = []
        for rule in self:
            reason = rule.judge(values)
            if reason:
                out.append((rule.name, reason))
        return out

    def first(self, values):
        """``'rule NAME: reason'`` of the first rule ``values`` break, or None."""
        found = self.violations(values)
        return f'rule {found[0][0]}: {found[0][1]}' if found else None

    def markdown(self):
        """The rules as a Markdown list (``- `name`: statement``), or ''."""
        return '\n'.join(f'- `{r.name}`: {r.statement}' for r in self)


@dataclass(frozen=True)
class NodeSchema:
    """Every parameter of one node.

    Parameters
    ----------
    node : str
        The node's default name (``pipe_plant``...).
    executable : str
        Its executable (``pipe_plant``, ``ladrc_controller``...).
    specs : tuple of ParamSpec
        Names are unique per variant.
    summary : str
        One sentence for the docs.
    variants : dict, optional
        variant name -> the docs' title for it (e.g. ``{'ladrc': 'LADRC
        (controller_type ladrc or ladrc-paper)'}``).
    inactive : callable, optional
        ``inactive(values) -> iterable of names`` whose values have no effect
        given the others (``values``: name -> value); they are left out of the
        loop-wide agreement check.
    notes : tuple of str
        Further sentences for the docs.
    envelope : Envelope
        The node's cross-parameter rules (:class:`Envelope`; empty by default).
    """

    node: str
    executable: str
    specs: tuple
    summary: str = ''
    variants: dict = field(default_factory=dict)
    inactive: object = None
    notes: tuple = ()
    envelope: Envelope = field(default_factory=Envelope)

    def __post_init__(self):
        seen = set()
        for s in self.specs:
            key = (s.name, s.variant)
            if key in seen:
                raise ValueError(f'{self.node}: parameter {s.name!r} twice')
            seen.add(key)
            if s.variant and s.variant not in self.variants:
                raise ValueError(f'{self.node}: {s.name} in unknown variant {s.variant!r}')

    def __getitem__(self, name):
        return self.spec(name)

    def spec(self, name, variant=None):
        """The spec of ``name`` (in ``variant`` when it has one there)."""
        found = [s for s in self.specs if s.name == name]
        if not found:
            raise KeyError(f'{self.node} has no parameter {name!r}')
        for s in found:
            if variant is not None and s.variant == variant:
                return s
        return found[0]

    def names(self, variant=None):
        """Names of the parameters declared in ``variant`` (None: every variant)."""
        return [s.name for s in self.specs
                if variant is None or not s.variant or s.variant == variant]

    def defaults(self):
        """name -> static default (derived defaults left out)."""
        return {s.name: s.default for s in self.specs if s.default is not None}

    def values_of(self, obj, variant=None):
        """``{name: value}`` of every parameter (of ``variant``) that ``obj`` has as an
        attribute of the same name and not None, each as its parameter's kind (an int
        for ``'int'``, a float for ``'float'``, an enum's value for ``'str'``): what a
        parameter file holds for a configuration object, mapped by the schema."""
        out = {}
        for name in self.names(variant):
            value = getattr(obj, name, None)
            if value is not None:
                out[name] = as_kind(self.spec(name, variant).kind, value)
        return out

    def section(self, values, variant=None):
        """``{'ros__parameters': values}`` for a parameter file, after the schema's
        check (ValueError naming every rejected value: a file the node would refuse
        is never written)."""
        bad = self.check(values, variant)
        if bad:
            raise ValueError(f'{self.node}: ' + '; '.join(f'{n} {r}' for n, r in bad))
        return {'ros__parameters': dict(values)}

    def check(self, values, variant=None):
        """``[(name, reason)]`` of the given values that their specs reject (unknown names
        are not judged: ROS passes them through)."""
        out = []
        for name, value in values.items():
            try:
                spec = self.spec(name, variant)
            except KeyError:
                continue
            reason = spec.check(value)
            if reason:
                out.append((name, reason))
        return out

    def with_defaults(self, values, variant=None):
        """``values`` over the static defaults of ``variant``'s parameters (derived
        defaults stay unknown: None)."""
        out = {s.name: s.default for s in self.specs
               if not s.variant or variant is None or s.variant == variant}
        out.update(values)
        return out

    def envelope_violations(self, values, variant=None):
        """``[(rule name, reason)]`` of the envelope rules that ``values`` (the values
        given; the rest take their defaults) break."""
        return self.envelope.violations(self.with_defaults(values, variant))


#: The file a node keeps its run-time parameter changes in (declared by every node that has
#: a :class:`ParameterValidator`; listed with the parameters of every node).
PARAMETER_STORE = ParamSpec(
    'parameter_store', 'str', '',
    'File (YAML) the node writes every parameter set at run time to, and restores them '
    'from when it starts again (a respawn); every restored value is judged like a set and '
    "logged. '' = not kept. One file per node; ./skintrace up gives each node one in its log "
    'directory', read_only=True)


def load_store(path):
    """name -> value of a parameter store file ({} when it does not exist; ValueError
    when it is not a mapping)."""
    import yaml
    try:
        with open(path, encoding='utf-8') as fh:
            doc = yaml.safe_load(fh)
    except FileNotFoundError:
        return {}
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f'parameter_store {path}: cannot read it ({exc})') from None
    if doc is None:
        return {}
    if not isinstance(doc, dict):
        raise ValueError(f'parameter_store {path}: not a mapping of parameter names')
    return doc


def save_store(path, values):
    """Write ``values`` (name -> value) to ``path`` atomically (a temporary file
    renamed over it: a kill never leaves half a file)."""
    import yaml
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    tmp = f'{path}.tmp{os.getpid()}'
    with open(tmp, 'w', encoding='utf-8') as fh:
        yaml.safe_dump({k: _storable(v) for k, v in sorted(values.items())}, fh)
    os.replace(tmp, path)


def _storable(v):
    if hasattr(v, 'tolist'):
        return v.tolist()
    if isinstance(v, tuple):
        return list(v)
    return v


# --- the loop-wide agreement check ------------------------------------------------

def _same(a, b):
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) \
            and not isinstance(a, bool) and not isinstance(b, bool):
        return math.isclose(float(a), float(b), rel_tol=1e-12, abs_tol=0.0)
    if isinstance(a, str) and isinstance(b, str) and a != b and os.sep in a + b:
        return os.path.realpath(a) == os.path.realpath(b)   # one model file, two spellings
    return a == b


def loop_values(params_by_node, schemas):
    """loop_key -> [(node, parameter name, value)] over the nodes of one circuit.

    Parameters
    ----------
    params_by_node : dict
        node name -> {parameter name: value} as one parameter file (and the
        launch overrides) gives them; a loop-wide parameter a node does not set
        takes that node's default.
    schemas : dict
        node name -> :class:`NodeSchema`; nodes without a schema are skipped.
    """
    out = {}
    for node, values in params_by_node.items():
        schema = schemas.get(node)
        if schema is None:
            continue
        values = dict(values or {})
        skip = set(schema.inactive(values)) if schema.inactive is not None else set()
        for spec in schema.specs:
            if spec.loop_key is None or spec.name in skip:
                continue
            value = values.get(spec.name, spec.default)
            if value is None:
                continue
            out.setdefault(spec.loop_key, []).append((node, spec.name, value))
    return out


def loop_disagreements(params_by_node, schemas):
    """One line per loop-wide value on which the nodes of a circuit disagree.

    The sample period, the converter's frequency limit and the plant model are
    stated once per node in a parameter file (``config/paper.yaml`` repeats them
    for the plant, the controller and the commander); a circuit whose nodes
    hold different values runs, but not as the loop it claims to be.

    Returns
    -------
    list of str
        Empty when they agree; otherwise e.g. ``"sample_period_s disagrees:
        pipe_plant sample_period_s=10, ladrc_controller sample_period_s=5"``.
    """
    lines = []
    for key, entries in loop_values(params_by_node, schemas).items():
        first = entries[0][2]
        if all(_same(first, v) for _, _, v in entries[1:]):
            continue
        said = ', '.join(f'{node} {name}={_show(v)}' for node, name, v in entries)
        lines.append(f'{key} disagrees: {said}')
    return lines


def check_envelope(node, schema):
    """Raise ValueError (one line naming the rule) when the parameters ``node`` has
    declared break ``schema``'s envelope; for a node without a
    :class:`ParameterValidator` (which calls this at its construction)."""
    values = {n: p.value for n, p in node._parameters.items()}  # noqa: SLF001
    reason = schema.envelope.first(values)
    if reason:
        raise ValueError(f'{schema.node}: the parameters break the safety envelope: {reason}')


def check_loop(params_by_node, schemas, where=''):
    """Raise ValueError (one line) when :func:`loop_disagreements` finds any."""
    lines = loop_disagreements(params_by_node, schemas)
    if lines:
        prefix = f'{where}: ' if where else ''
        raise ValueError(prefix + 'the nodes of one circuit must agree on loop-wide values: '
                         + '; '.join(lines))


def _show(v):
    return f'{v:g}' if isinstance(v, float) else repr(v) if isinstance(v, str) else str(v)


# --- documentation ----------------------------------------------------------------

def _cell(text):
    return str(text).replace('|', '\\|').replace('\n', ' ')


def markdown_table(schema, variant=None, derived=None):
    """The Markdown table of ``schema``'s parameters in ``variant`` ('' : the common ones).

    ``derived``: name -> value of derived defaults for the shipped configuration,
    shown beside ``default_doc``.
    """
    derived = derived or {}
    rows = ['| name | type | default | unit | range / choices | read-only | description |',
            '| --- | --- | --- | --- | --- | --- | --- |']
    for s in schema.specs:
        if variant is not None and s.variant != variant:
            continue
        if s.default is None:
            default = s.default_doc or 'not set'
            if s.name in derived:
                default += f' ({_fmt(derived[s.name])})'
        elif s.kind.endswith('[]'):
            default = '[' + ', '.join(_fmt(v) if not isinstance(v, str) else v
                                      for v in s.default) + ']'
        elif s.kind == 'str':
            default = f'`{s.default}`' if s.default else "`''`"
        else:
            default = _fmt(s.default)
        desc = [s.description.rstrip('.') + '.']
        if s.reference:
            desc.append(f'Threshold: {s.reference}.')
        if s.loop_key:
            desc.append(f'Loop-wide: must agree across the circuit ({s.loop_key}).')
        desc = ' '.join(desc)
        rows.append('| ' + ' | '.join(_cell(c) for c in (
            f'`{s.name}`', s.kind, default, s.unit or '-', s.range_text() or '-',
            'yes' if s.read_only else 'no', desc)) + ' |')
    return '\n'.join(rows)


# --- runtime (rclpy imported when called) -------------------------------------------

def descriptor(spec):
    """The ``rcl_interfaces/ParameterDescriptor`` of ``spec``."""
    from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                    ParameterType)
    d = ParameterDescriptor(name=spec.name, description=spec.full_description(),
                            read_only=spec.read_only, type=getattr(ParameterType, spec.ros_type))
    if spec.lo is not None:
        if spec.kind == 'float':
            d.floating_point_range = [FloatingPointRange(
                from_value=float(spec.lo), to_value=float(spec.hi), step=0.0)]
        else:
            d.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi),
                                            step=0)]
    d.additional_constraints = spec.constraints()
    return d


_UNSET = object()


def declare(node, schema, name, default=_UNSET, variant=None):
    """Declare ``name`` of ``schema`` on ``node``; returns the value in effect.

    ``default`` overrides the spec's default (a derived default the node
    computed). rclpy enforces the type, the range and read-only; the spec's
    :meth:`~ParamSpec.check` then judges the value (choices, finiteness): a
    value it rejects raises ValueError (one line: node, parameter, reason).
    A ``'str[]'`` parameter comes back as a list of str (``[]`` when not set).
    """
    from rclpy.parameter import Parameter
    spec = schema.spec(name, variant)
    value = spec.default if default is _UNSET else default
    if value is None:
        if spec.kind != 'str[]':
            raise ValueError(f'{schema.node}: parameter {name} has no default (derived '
                             'defaults are given by the node)')
        value = Parameter.Type.STRING_ARRAY
    elif spec.kind == 'float':
        value = float(value)
    elif spec.kind == 'int':
        value = int(value)
    elif spec.kind.endswith('[]'):
        value = list(value)
        if not value and spec.kind == 'float[]' and name in getattr(
                node, '_parameter_overrides', {}):
            # rclpy takes an empty default for a byte array and then refuses an override
            # of doubles: with an override, declare by type (the override is the value);
            # without one, keep the empty default (a parameter declared by type only has
            # no value, and listing the node's parameters failed on it)
            value = Parameter.Type.DOUBLE_ARRAY
    got = node.declare_parameter(name, value, descriptor(spec)).value
    if spec.kind == 'str[]':
        return [str(v) for v in (got or [])]
    if spec.kind == 'float[]':
        got = [float(v) for v in (got or [])]
    reason = spec.check(got)
    if reason:
        raise ValueError(f'parameter {name}: {reason}')
    return got


def declare_all(node, schema, names=None, defaults=None, variant=None):
    """Declare several parameters (``names``: default every one of ``variant``);
    returns name -> value."""
    defaults = defaults or {}
    names = schema.names(variant) if names is None else names
    return {n: declare(node, schema, n, defaults.get(n, _UNSET), variant) for n in names}


class ParameterValidator:
    """The on-set-parameters callback of a node, driven by its schema.

    Each parameter in a request is judged by its spec (type, finiteness, range,
    choices; rclpy has already enforced read-only and the descriptor); then the
    schema's :class:`Envelope` and ``cross_check(candidate) -> str | None`` see
    the full candidate set (current values updated with the request);
    ``apply(changes)`` runs only after everything passed and may itself raise
    ValueError with a reason (e.g. a controller that refuses a retune). A
    rejected set changes nothing and carries the reason (``'<name>: <reason>'``,
    or ``'rule <rule name>: <reason>'`` for an envelope rule).

    Constructed once the node has declared its parameters: the values it
    started with are judged by the envelope then, and a start outside it is a
    ValueError (one line naming the rule; :func:`skintrace_infra.node_main.run_node`
    makes it exit code 2).
    """

    def __init__(self, node, schema, cross_check=None, apply=None, variant=None):
        self._node = node
        self.schema = schema
        self.variant = variant
        self.cross_check = cross_check
        self.apply = apply
        check_envelope(node, schema)
        if node.has_parameter(PARAMETER_STORE.name):
            self.store_path = node.get_parameter(PARAMETER_STORE.name).value or ''
        else:
            self.store_path = declare(node, _STORE_SCHEMA, PARAMETER_STORE.name)
        self._stored = load_store(self.store_path) if self.store_path else {}
        self._restoring = False
        if hasattr(node, 'add_pre_set_parameters_callback'):
            node.add_pre_set_parameters_callback(self._widen)
        node.add_on_set_parameters_callback(self._on_set)
        node._skintrace_parameter_validator = self  # noqa: SLF001 - restore_parameters

    def current(self):
        return {n: p.value for n, p in self._node._parameters.items()}  # noqa: SLF001

    def judge(self, changes):
        """``(ok, reason)`` of setting ``changes`` (name -> value), without side effects
        other than ``apply`` when everything passed."""
        candidate = self.current()
        for name, value in changes.items():
            try:
                spec = self.schema.spec(name, self.variant)
            except KeyError:
                spec = None   # use_sim_time and other parameters of rclpy's own
            if spec is not None:
                reason = spec.check(value)
                if reason:
                    return False, f'{name}: {reason}'
            candidate[name] = value
        reason = self.schema.envelope.first(candidate)
        if reason:
            return False, reason
        if self.cross_check is not None:
            reason = self.cross_check(candidate)
            if reason:
                return False, reason
        if self.apply is not None and changes:
            try:
                self.apply(dict(changes))
            except ValueError as exc:
                return False, str(exc)
        return True, ''

    def widened(self, name, value):
        """``value`` for parameter ``name`` with an integer given to a ``'float'``
        (``'float[]'``) parameter made a float (floats): ``ros2 param set NODE setpoint_c
        60`` sends an INTEGER, and rclpy refuses a type change of a double parameter.
        Other values come back unchanged (a wrong type is still refused, by rclpy)."""
        try:
            kind = self.schema.spec(name, self.variant).kind
        except KeyError:
            return value
        if kind == 'float' and isinstance(value, int) and not isinstance(value, bool):
            return float(value)
        if kind == 'float[]' and isinstance(value, (list, tuple)) and value and all(
                isinstance(v, int) and not isinstance(v, bool) for v in value):
            return [float(v) for v in value]
        return value

    def _widen(self, params):
        """The pre-set callback: :meth:`widened` applied to each parameter of a set."""
        from rclpy.parameter import Parameter
        out = []
        for p in params:
            value = self.widened(p.name, p.value)
            out.append(p if value is p.value else Parameter(p.name, value=value))
        return out

    def _on_set(self, params):
        from rcl_interfaces.msg import SetParametersResult
        changes = {p.name: p.value for p in params}
        ok, reason = self.judge(changes)
        if ok and self.store_path and not self._restoring:
            self._keep(changes)
        return SetParametersResult(successful=ok, reason=reason)

    def _keep(self, changes):
        """Add the accepted run-time changes of the node's own parameters to the store."""
        known = {s.name for s in self.schema.specs if not s.read_only}
        kept = {k: v for k, v in changes.items() if k in known}
        if not kept:
            return
        self._stored.update(kept)
        try:
            save_store(self.store_path, self._stored)
        except OSError as exc:
            self._node.get_logger().warning(f'parameter_store {self.store_path}: not written '
                                            f'({exc}); the change holds until a restart')

    def restore(self):
        """Set the stored run-time values again (each judged like a set); log what was
        restored and what was refused. Returns ``{name: value}`` restored."""
        from rclpy.parameter import Parameter
        if not self._stored:
            return {}
        log = self._node.get_logger()
        done, refused = {}, []
        self._restoring = True
        try:
            for name, value in self._stored.items():
                if not self._node.has_parameter(name):
                    refused.append(f'{name} (not a parameter of this node)')
                    continue
                try:
                    res = self._node.set_parameters([Parameter(name, value=value)])[0]
                except Exception as exc:  # noqa: BLE001 - a stored value of a wrong type
                    refused.append(f'{name}={value!r} ({exc})')
                    continue
                if res.successful:
                    done[name] = value
                else:
                    refused.append(f'{name}={value!r} ({res.reason})')
        finally:
            self._restoring = False
        if done:
            log.info(f'restored from {self.store_path} the run-time parameters '
                     + ', '.join(f'{k}={_show(v)}' for k, v in done.items()))
        if refused:
            log.warning(f'{self.store_path}: not restored: ' + '; '.join(refused))
        return done


_STORE_SCHEMA = NodeSchema('every node with run-time parameters', '', (PARAMETER_STORE,))


def restore_parameters(node):
    """Restore the stored run-time parameters of ``node`` (after it is fully built;
    run_node and the node container call it); {} for a node without a store."""
    validator = getattr(node, '_skintrace_parameter_validator', None)
    return validator.restore() if validator is not None else {}
