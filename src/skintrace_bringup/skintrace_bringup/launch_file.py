"""Reader of ROS 2 YAML launch descriptions (the subset skintrace uses), with no
dependency on the ``launch`` package (not among the PyPI wheels), that reads a file
the way ``ros2 launch`` (launch, launch_yaml, launch_ros; Jazzy) does, or rejects it
with one line naming what it does not support. Never a silent difference.

Supported: the top-level ``launch:`` list of

- ``arg`` (name, default, description, choices), ``let`` (name, value);
- ``group`` (``if``/``unless``, ``scoped``, ``children``: nested actions; a scoped
  group's ``let`` does not leak out, as in launch);
- ``push-ros-namespace`` / ``push_ros_namespace`` (namespace) inside a group;
- ``node``: pkg, exec, name (or node-name), namespace, exec_name, param (list of
  ``{from: FILE}`` or ``{name, value[, type]}``), remap (list of ``{from, to}``),
  ros_args, args, if, unless, and the process attributes of launch's ExecuteProcess:
  output (screen, log, both), on_exit (shutdown), respawn, respawn_delay,
  respawn_max_retries, launch-prefix, env (list of ``{name, value}``), cwd,
  sigterm_timeout, sigkill_timeout.

Substitutions: ``$(var x)``, ``$(find-pkg-share pkg)``, ``$(find-pkg-prefix pkg)``,
``$(env X [default])``, ``$(optenv X [default])``, ``$(dirname)``.

Parameter values are typed as launch_ros types them: a literal keeps the type YAML gave
it (``"0.5"`` in quotes stays the *string* ``'0.5'``; a list of numbers is a list of
doubles unless every item is an integer); a value with a substitution is substituted
and then read as YAML (``$(var duration_s)`` with ``duration_s:=0`` is the integer 0);
``type:`` (str, bool, int, float, list_of_*, yaml) coerces it as launch does.

The result is a list of :class:`NodeSpec`, each turned into one process command line
with ``--ros-args`` by :meth:`NodeSpec.command`.
"""

from dataclasses import dataclass, field
import os
import re
import shlex

import yaml

_SUBST = re.compile(r'\$\(([a-z-]+)(?:\s+([^)]*))?\)')

#: keys a YAML ``node`` accepts in launch_ros (Jazzy); anything else is an error there too
NODE_KEYS = {'pkg', 'exec', 'name', 'node-name', 'namespace', 'exec_name', 'param', 'remap',
             'ros_args', 'args', 'if', 'unless', 'output', 'on_exit', 'respawn',
             'respawn_delay', 'respawn_max_retries', 'launch-prefix', 'env', 'cwd',
             'sigterm_timeout', 'sigkill_timeout'}
#: launch_ros attributes this runner does not implement: rejected with their name
NODE_KEYS_REFUSED = {'shell', 'emulate_tty', 'cmd'}
OUTPUTS = ('screen', 'log', 'both')
_TYPES = ('str', 'bool', 'int', 'float', 'list_of_str', 'list_of_bool', 'list_of_int',
          'list_of_float', 'yaml')


class LaunchError(ValueError):
    """A launch file this runner cannot read, or a bad argument."""


def yaml_text(value):
    """``value`` as the YAML text of a ``-p name:=TEXT`` argument (typed: ``'0.5'``
    stays a string, ``0.5`` a double, a list a list)."""
    text = yaml.safe_dump(value, default_flow_style=True, width=1 << 20).strip()
    if text.endswith('\n...'):
        text = text[:-4].rstrip()
    elif text.endswith('...') and '\n' in text:
        text = text.rsplit('\n', 1)[0].rstrip()
    return text


@dataclass
class NodeSpec:
    package: str
    executable: str
    name: str = None
    namespace: str = ''
    param_files: list = field(default_factory=list)
    #: {name: typed value (bool, int, float, str or a list of one of them)}
    params: dict = field(default_factory=dict)
    remaps: list = field(default_factory=list)
    args: list = field(default_factory=list)
    extra_ros_args: list = field(default_factory=list)
    #: where the process's output goes: 'log' (its log file), 'screen' or 'both'
    output: str = 'log'
    #: 'shutdown': the run ends when this process ends (its exit code counts)
    on_exit: str = None
    respawn: bool = False
    respawn_delay_s: float = 0.0
    #: -1: without limit (launch's default)
    respawn_max_retries: int = -1
    prefix: list = field(default_factory=list)
    env: dict = field(default_factory=dict)
    cwd: str = None
    #: seconds after SIGINT before SIGTERM, then before SIGKILL (None: the runner's own)
    sigterm_timeout_s: float = None
    sigkill_timeout_s: float = None
    exec_name: str = None

    @property
    def label(self):
        ns = self.namespace.strip('/')
        base = self.exec_name or self.name or self.executable
        return f'{ns}/{base}' if ns else base

    def command(self, executable_path):
        cmd = list(self.prefix) + [executable_path] + list(self.args) + ['--ros-args']
        if self.name:
            cmd += ['-r', f'__node:={self.name}']
        if self.namespace:
            cmd += ['-r', f'__ns:={self.namespace}']
        for f in self.param_files:
            cmd += ['--params-file', f]
        for k, v in self.params.items():
            cmd += ['-p', f'{k}:={yaml_text(v)}']
        for a, b in self.remaps:
            cmd += ['-r', f'{a}:={b}']
        return cmd + list(self.extra_ros_args)


def _share(pkg):
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
    try:
        return get_package_share_directory(pkg)
    except PackageNotFoundError:
        raise LaunchError(f'package {pkg!r} not found (is the workspace built and sourced?)') from None


def _prefix(pkg):
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix
    try:
        return get_package_prefix(pkg)
    except PackageNotFoundError:
        raise LaunchError(f'package {pkg!r} not found (is the workspace built and sourced?)') from None


class _Context:
    def __init__(self, path, overrides):
        self.path = path
        self.vars = {}
        self.overrides = dict(overrides)
        self.declared = {}

    def error(self, text):
        return LaunchError(f'{self.path}: {text}')

    def has_subst(self, value):
        return isinstance(value, str) and _SUBST.search(value) is not None

    def subst(self, value):
        if not isinstance(value, str):
            return value

        def one(m):
            kind, arg = m.group(1), (m.group(2) or '').strip()
            if kind == 'var':
                if arg not in self.vars:
                    raise self.error(f'$(var {arg}) used before the arg is declared')
                return str(self.vars[arg])
            if kind == 'find-pkg-share':
                return _share(arg)
            if kind == 'find-pkg-prefix':
                return _prefix(arg)
            if kind in ('env', 'optenv'):
                parts = arg.split(None, 1)
                if parts and parts[0] in os.environ:
                    return os.environ[parts[0]]
                if len(parts) > 1:
                    return parts[1]
                if kind == 'optenv':
                    return ''
                raise self.error(f'environment variable {parts[0]!r} is not set')
            if kind == 'dirname':
                return os.path.dirname(os.path.abspath(self.path))
            raise self.error(f'substitution $({kind}) is not supported by this runner')

        prev = None
        while prev != value:  # nested substitutions resolve inside out
            prev = value
            value = _SUBST.sub(one, value)
        return value

    def text(self, value, what):
        """A string attribute (substituted); launch_yaml wants text here."""
        if isinstance(value, bool) or not isinstance(value, (str, int, float)):
            raise self.error(f'{what} must be text, got {value!r}')
        return self.subst(str(value))

    def truthy(self, text, what='condition'):
        if isinstance(text, bool):
            return text
        v = str(self.subst(str(text))).strip().lower()
        if v in ('true', '1'):
            return True
        if v in ('false', '0'):
            return False
        raise self.error(f'{what} {text!r} is neither true nor false ({v!r})')

    def number(self, value, what, kind=float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            # launch_yaml checks the type of these attributes before any substitution
            raise self.error(f'{what} must be a literal number (launch reads no '
                             f'substitution there), got {value!r}')
        if kind is int and not isinstance(value, int):
            raise self.error(f'{what} must be an integer, got {value!r}')
        if value < 0 and not (kind is int and value == -1):
            raise self.error(f'{what} must not be negative, got {value!r}')
        return kind(value)


def _check_keys(ctx, kind, body, allowed):
    unknown = sorted(set(body) - set(allowed))
    if unknown:
        raise ctx.error(f'{kind}: unsupported key(s) {", ".join(unknown)} '
                        f'(supported: {", ".join(sorted(allowed))})')


def _condition(ctx, body):
    if 'if' in body and not ctx.truthy(body['if']):
        return False
    if 'unless' in body and ctx.truthy(body['unless']):
        return False
    return True


def _actions(ctx, actions, namespace, out):
    if not isinstance(actions, list):
        raise ctx.error(f'expected a list of actions, got {type(actions).__name__}')
    for item in actions:
        if not isinstance(item, dict) or len(item) != 1:
            raise ctx.error(f'each action is a one-key mapping, got {item!r}')
        (kind, body), = item.items()
        body = body or {}
        if kind == 'arg':
            _check_keys(ctx, 'arg', body, {'name', 'default', 'description', 'choices'})
            name = body.get('name')
            if not name:
                raise ctx.error('arg without a name')
            if name in ctx.overrides:
                value = ctx.overrides[name]
            elif 'default' in body:
                value = ctx.subst(str(body['default']))
            else:
                raise ctx.error(f'argument {name!r} is required (give {name}:=VALUE)')
            choices = body.get('choices')
            if choices is not None:
                allowed = [str(c['value'] if isinstance(c, dict) else c) for c in choices]
                if value not in allowed:
                    raise ctx.error(f'argument {name}:={value} is not one of '
                                    f'{", ".join(allowed)}')
            ctx.vars[name] = value
            ctx.declared[name] = body.get('description', '')
        elif kind == 'let':
            _check_keys(ctx, 'let', body, {'name', 'value', 'if', 'unless'})
            if _condition(ctx, body):
                ctx.vars[body['name']] = ctx.subst(str(body['value']))
        elif kind == 'group':
            _check_keys(ctx, 'group', body, {'if', 'unless', 'scoped', 'children'})
            if 'actions' in body:
                raise ctx.error('group: its actions go under "children:" (launch_yaml)')
            if not _condition(ctx, body):
                continue
            scoped = ctx.truthy(body.get('scoped', True), 'group scoped')
            saved = dict(ctx.vars)
            inner = [namespace]
            _group(ctx, body.get('children', []), inner, out)
            if scoped:
                ctx.vars = saved
        elif kind in ('push-ros-namespace', 'push_ros_namespace'):
            raise ctx.error(f'{kind} is only supported inside a group')
        elif kind == 'node':
            _check_node(ctx, body)
            if not _condition(ctx, body):
                continue
            out.append(_node(ctx, body, namespace))
        else:
            raise ctx.error(f'action {kind!r} is not supported by this runner')


def _group(ctx, children, ns_cell, out):
    """The actions of a group; ``push-ros-namespace`` applies to the actions after it."""
    if not isinstance(children, list):
        raise ctx.error('group: children must be a list of actions')
    rest = []
    for item in children:
        if isinstance(item, dict) and len(item) == 1:
            (kind, body), = item.items()
            if kind in ('push-ros-namespace', 'push_ros_namespace'):
                _check_keys(ctx, kind, body or {}, {'namespace'})
                if rest:
                    _actions(ctx, rest, ns_cell[0], out)
                    rest = []
                ns_cell[0] = _join_ns(ns_cell[0], ctx.text((body or {}).get('namespace', ''),
                                                           f'{kind} namespace'))
                continue
        rest.append(item)
    if rest:
        _actions(ctx, rest, ns_cell[0], out)


def _cmdline(ctx, value, what):
    """A command line attribute as launch splits it: the literal text into words (as a
    shell does), each substitution's result kept whole, with the text it touches, as
    one argument (``--x=$(var v)`` is one argument, and an empty ``$(var v)`` alone an
    empty one, however many words ``v`` holds)."""
    raw = str(value) if isinstance(value, (int, float)) and not isinstance(value, bool) \
        else value
    if not isinstance(raw, str):
        raise ctx.error(f'{what} must be text, got {value!r}')
    out, arg = [], None          # arg: the argument being built (None: none open)

    def close():
        nonlocal arg
        if arg is not None:
            out.append(arg)
        arg = None
    pos = 0
    for m in _substitutions(raw) + [None]:
        text = raw[pos:m[0] if m else len(raw)]
        if text:
            words = shlex.split(text)
            if not words:
                close()
            else:
                if text[0].isspace():
                    close()
                arg = (arg or '') + words[0]
                if len(words) > 1:
                    close()
                    out.extend(words[1:-1])
                    arg = words[-1]
                if text[-1].isspace():
                    close()
        if m is None:
            break
        arg = (arg or '') + ctx.subst(raw[m[0]:m[1]])
        pos = m[1]
    close()
    return out


def _substitutions(raw):
    """[(start, end)] of the outermost ``$(...)`` in ``raw`` (nested ones inside)."""
    spans, i = [], raw.find('$(')
    while i >= 0:
        depth, j = 0, i + 1
        while j < len(raw):
            depth += {'(': 1, ')': -1}.get(raw[j], 0)
            if depth == 0:
                break
            j += 1
        if depth:
            break        # unbalanced: the rest is text (substitution reports it)
        spans.append((i, j + 1))
        i = raw.find('$(', j + 1)
    return spans


def _join_ns(a, b):
    if b.startswith('/'):
        return '/' + b.strip('/')
    parts = [x.strip('/') for x in (a, b) if x and x.strip('/')]
    return '/' + '/'.join(parts) if parts else ''


def _check_node(ctx, body):
    refused = sorted(set(body) & NODE_KEYS_REFUSED)
    if refused:
        raise ctx.error(f'node {body.get("name", body.get("exec"))}: attribute(s) '
                        f'{", ".join(refused)} not supported by this runner')
    _check_keys(ctx, f'node {body.get("name", body.get("exec"))}', body, NODE_KEYS)
    for key in ('pkg', 'exec'):
        if key not in body:
            raise ctx.error(f'node without {key!r}: {body!r}')


def _coerce(ctx, name, value, type_id):
    """``value`` (text after substitution, or a literal) as ``type:`` asks (launch's
    coerce_to_type)."""
    if type_id == 'str':
        return str(value)
    if type_id in ('int', 'float'):
        kind = int if type_id == 'int' else float
        if isinstance(value, bool):
            raise ctx.error(f'parameter {name}: cannot make {type_id} of {value!r}')
        if isinstance(value, (int, float)):
            return kind(value)
        try:
            return kind(value)
        except ValueError:
            raise ctx.error(f'parameter {name}: {value!r} is not an {type_id}') from None
    loaded = yaml.safe_load(value) if isinstance(value, str) else value
    if type_id == 'bool':
        if isinstance(value, str) and value in ('0', '1'):
            loaded = value == '1'
        if not isinstance(loaded, bool):
            raise ctx.error(f'parameter {name}: {value!r} is not a bool')
        return loaded
    if type_id == 'yaml':
        return loaded
    item = {'list_of_str': str, 'list_of_bool': bool, 'list_of_int': int,
            'list_of_float': float}[type_id]
    if not isinstance(loaded, list) or not all(
            isinstance(x, item) and not (item is int and isinstance(x, bool)) for x in loaded):
        raise ctx.error(f'parameter {name}: {value!r} is not a {type_id}')
    return loaded


def _param_value(ctx, name, raw, type_id):
    if type_id is not None and type_id not in _TYPES:
        raise ctx.error(f'parameter {name}: type {type_id!r} is not one of {", ".join(_TYPES)}')
    if isinstance(raw, list):
        items = [ctx.subst(x) if isinstance(x, str) else x for x in raw]
        if any(ctx.has_subst(x) for x in raw):
            items = [yaml.safe_load(x) if isinstance(x, str) else x for x in items]
        if type_id is not None:
            return _coerce(ctx, name, items, type_id if type_id != 'yaml' else 'yaml')
        kinds = {type(x) for x in items}
        if not items:
            raise ctx.error(f'parameter {name}: an empty list has no type')
        if kinds == {int}:
            return items
        if kinds <= {int, float}:
            return [float(x) for x in items]
        if kinds in ({str}, {bool}):
            return items
        return [yaml_text(x) if not isinstance(x, str) else x for x in items]
    if isinstance(raw, dict):
        raise ctx.error(f'parameter {name}: nested parameters are not supported by this runner')
    if ctx.has_subst(raw):
        text = ctx.subst(raw)
        if type_id is not None and type_id != 'yaml':
            return _coerce(ctx, name, text, type_id)
        value = yaml.safe_load(text) if text != '' else ''
        if isinstance(value, (dict,)) or value is None:
            raise ctx.error(f'parameter {name}: {text!r} is not a parameter value')
        if isinstance(value, list):
            return _param_value(ctx, name, value, None)
        return value
    # a literal: the type YAML gave it (a quoted number stays a string, as in launch_ros)
    if type_id is not None:
        return _coerce(ctx, name, raw, type_id)
    if raw is None:
        raise ctx.error(f'parameter {name}: no value')
    return raw


def _node(ctx, body, namespace):
    ns = namespace
    if body.get('namespace'):
        ns = _join_ns(ns, ctx.text(body['namespace'], 'namespace'))
    name = body.get('name', body.get('node-name'))
    spec = NodeSpec(package=ctx.text(body['pkg'], 'pkg'), executable=ctx.text(body['exec'], 'exec'),
                    name=ctx.text(name, 'name') if name else None, namespace=ns)
    label = spec.name or spec.executable
    for p in body.get('param', []) or []:
        if not isinstance(p, dict):
            raise ctx.error(f'node {label}: param entries are mappings, got {p!r}')
        if 'from' in p:
            _check_keys(ctx, f'node {label} param', p, {'from'})
            path = ctx.text(p['from'], 'param from')
            if not os.path.exists(path):
                raise ctx.error(f'parameter file {path!r} does not exist')
            spec.param_files.append(path)
        elif 'name' in p and 'value' in p:
            _check_keys(ctx, f'node {label} param', p, {'name', 'value', 'type'})
            pname = ctx.text(p['name'], 'param name')
            spec.params[pname] = _param_value(ctx, pname, p['value'], p.get('type'))
        else:
            raise ctx.error(f'param entries are {{from: FILE}} or {{name, value}}, got {p!r}')
    for r in body.get('remap', []) or []:
        _check_keys(ctx, f'node {label} remap', r, {'from', 'to'})
        spec.remaps.append((ctx.text(r['from'], 'remap from'), ctx.text(r['to'], 'remap to')))
    if body.get('args'):
        spec.args = _cmdline(ctx, body['args'], 'args')
    if body.get('ros_args'):
        spec.extra_ros_args = _cmdline(ctx, body['ros_args'], 'ros_args')
    if 'exec_name' in body:
        spec.exec_name = ctx.text(body['exec_name'], 'exec_name')
    if 'output' in body:
        out = ctx.text(body['output'], 'output')
        if out not in OUTPUTS:
            raise ctx.error(f'node {label}: output {out!r} is not one of {", ".join(OUTPUTS)}')
        spec.output = out
    if 'on_exit' in body:
        if body['on_exit'] != 'shutdown':
            raise ctx.error(f'node {label}: on_exit {body["on_exit"]!r}: only shutdown is '
                            'supported (as in launch_yaml)')
        spec.on_exit = 'shutdown'
    if 'respawn' in body:
        if not isinstance(body['respawn'], str):
            # launch_yaml reads respawn as text (a substitution), never a YAML bool
            raise ctx.error(f'node {label}: respawn must be text ("true"), got '
                            f'{body["respawn"]!r}')
        spec.respawn = ctx.truthy(body['respawn'], f'node {label} respawn')
    if 'respawn_delay' in body:
        spec.respawn_delay_s = ctx.number(body['respawn_delay'], f'node {label} respawn_delay')
    if 'respawn_max_retries' in body:
        spec.respawn_max_retries = ctx.number(body['respawn_max_retries'],
                                              f'node {label} respawn_max_retries', int)
    if 'launch-prefix' in body:
        spec.prefix = shlex.split(ctx.text(body['launch-prefix'], 'launch-prefix'))
    for e in body.get('env', []) or []:
        if not isinstance(e, dict):
            raise ctx.error(f'node {label}: env entries are {{name, value}}, got {e!r}')
        _check_keys(ctx, f'node {label} env', e, {'name', 'value'})
        spec.env[ctx.text(e['name'], 'env name')] = ctx.text(e['value'], 'env value')
    if 'cwd' in body:
        spec.cwd = ctx.text(body['cwd'], 'cwd')
    if 'sigterm_timeout' in body:
        spec.sigterm_timeout_s = ctx.number(body['sigterm_timeout'], f'node {label} sigterm_timeout')
    if 'sigkill_timeout' in body:
        spec.sigkill_timeout_s = ctx.number(body['sigkill_timeout'], f'node {label} sigkill_timeout')
    return spec


def resolve_launch_path(name):
    """A launch file by path, or by name inside skintrace_bringup's share/launch."""
    if os.path.exists(name):
        return os.path.abspath(name)
    candidate = os.path.join(_share('skintrace_bringup'), 'launch', name)
    if os.path.exists(candidate):
        return candidate
    raise LaunchError(f'launch file {name!r} not found (neither a path nor in '
                      f'skintrace_bringup/launch)')


def load(path, arguments=None):
    """Parse ``path`` with ``arguments`` ({name: value}) -> (node specs, resolved args)."""
    try:
        with open(path, encoding='utf-8') as fh:
            data = yaml.safe_load(fh)
    except yaml.YAMLError as exc:
        raise LaunchError(f'{path}: not valid YAML ({exc})') from None
    if not isinstance(data, dict) or 'launch' not in data:
        raise LaunchError(f'{path}: a YAML launch file has a top-level "launch:" list')
    ctx = _Context(path, {k: str(v) for k, v in (arguments or {}).items()})
    nodes = []
    _actions(ctx, data['launch'], '', nodes)
    unknown = sorted(set(ctx.overrides) - set(ctx.declared))
    if unknown:
        raise LaunchError(f'{path}: unknown launch argument(s) {", ".join(unknown)}; declared: '
                          f'{", ".join(sorted(ctx.declared))}')
    return nodes, dict(ctx.vars)
