"""The package layout, checked from the source text (pure: ast only, no imports run).

- Imports between the project's Python packages run one way only:
  bringup -> control -> plant -> infra, and control -> protection -> infra
  (skintrace_msgs, interfaces only, may be imported by any of them): the
  protection (the independent limiter) never imports the controller or the
  plant; the field I/O package beside the plant: bringup -> field -> infra (it
  never imports the plant model: it talks to a real or a simulated device over
  Modbus TCP), and protection -> field (the limiter's own Modbus connection goes
  through the field package's one client, codec and profiles; field never
  imports protection). Every import counts, also one inside a function.
- No package has an import cycle among its own modules.
- Every third-party or ROS module a package imports is declared in its
  package.xml (<depend> or <exec_depend>).
- No function or method under src/ is over 100 lines (docstring included): a longer one
  is split into named steps.
"""

import ast
import os
import re
import sys

import pytest

TOP = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SRC = os.path.join(TOP, 'src')

#: What each package may import of the project (besides itself).
ALLOWED = {
    'skintrace_bringup': {'skintrace_control', 'skintrace_plant', 'skintrace_field',
                          'skintrace_protection', 'skintrace_infra', 'skintrace_msgs'},
    'skintrace_field': {'skintrace_infra', 'skintrace_msgs'},
    'skintrace_control': {'skintrace_plant', 'skintrace_protection', 'skintrace_infra',
                          'skintrace_msgs'},
    'skintrace_protection': {'skintrace_field', 'skintrace_infra', 'skintrace_msgs'},
    'skintrace_plant': {'skintrace_infra', 'skintrace_msgs'},
    'skintrace_infra': {'skintrace_msgs'},
}
PROJECT = set(ALLOWED) | {'skintrace_msgs'}

#: Python import name -> package.xml key, where the two differ (rosdep keys).
DEPENDENCY_KEYS = {
    'numpy': 'python3-numpy', 'scipy': 'python3-scipy', 'yaml': 'python3-yaml',
    'matplotlib': 'python3-matplotlib', 'mcap': 'python3-mcap', 'rosbags': 'python3-rosbags',
    'foxglove': 'python3-foxglove-sdk', 'websockets': 'python3-websockets',
    'asyncua': 'python3-asyncua', 'cryptography': 'python3-cryptography',
    'pymodbus': 'pymodbus',
}


def package_modules(pkg):
    """{dotted module name: path} of the package's own Python files."""
    root = os.path.join(SRC, pkg, pkg)
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = [d for d in dirnames if d != '__pycache__']
        for name in filenames:
            if name.endswith('.py'):
                rel = os.path.relpath(os.path.join(dirpath, name), os.path.join(SRC, pkg))
                mod = rel[:-3].replace(os.sep, '.')
                if mod.endswith('.__init__'):
                    mod = mod[:-len('.__init__')]
                out[mod] = os.path.join(dirpath, name)
    return out


def imports_of(path, module, is_package, modules=()):
    """Absolute dotted names a file imports (relative imports resolved), with line numbers."""
    with open(path, encoding='utf-8') as fh:
        tree = ast.parse(fh.read(), path)
    base = module.split('.') if is_package else module.split('.')[:-1]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parent = base[:len(base) - node.level + 1]
                target = '.'.join(parent + ([node.module] if node.module else []))
            else:
                target = node.module
            # ``from X import name`` needs X.name when that is a module, else X itself
            out += [(f'{target}.{a.name}' if f'{target}.{a.name}' in modules else target,
                     node.lineno) for a in node.names]
    return out


def _resolve(name, modules):
    """The longest prefix of ``name`` that is one of ``modules`` (None if none)."""
    parts = name.split('.')
    while parts:
        cand = '.'.join(parts)
        if cand in modules:
            return cand
        parts.pop()
    return None


def test_layers_import_one_way():
    bad = []
    for pkg, allowed in ALLOWED.items():
        for mod, path in package_modules(pkg).items():
            is_pkg = path.endswith('__init__.py')
            for name, line in imports_of(path, mod, is_pkg):
                top = name.split('.')[0]
                if top in PROJECT and top != pkg and top not in allowed:
                    bad.append(f'{os.path.relpath(path, TOP)}:{line} imports {name}')
    assert not bad, ("imports against the layering bringup -> control -> plant -> infra "
                     "(bringup -> field -> infra):\n"
                     + '\n'.join(sorted(set(bad))))


def _cycles(graph):
    """Strongly connected components with more than one node, or a self-loop (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in graph.get(v, ()):
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def module_graph(pkg):
    mods = package_modules(pkg)
    graph = {}
    for mod, path in mods.items():
        is_pkg = path.endswith('__init__.py')
        edges = set()
        for name, _ in imports_of(path, mod, is_pkg, mods):
            target = _resolve(name, mods)
            # a submodule that imports a name of its package's __init__ depends on it
            if target is not None and target != mod:
                edges.add(target)
        graph[mod] = edges
    return graph


@pytest.mark.parametrize('pkg', sorted(ALLOWED))
def test_no_import_cycle_inside_a_package(pkg):
    cycles = _cycles(module_graph(pkg))
    assert not cycles, f'{pkg}: modules import each other in a circle: {cycles}'


def test_cycle_finder_finds_a_cycle():
    """The checker itself: a two-module cycle and a three-module cycle are found, a chain is not."""
    assert _cycles({'a': {'b'}, 'b': {'a'}}) == [['a', 'b']]
    assert _cycles({'a': {'b'}, 'b': {'c'}, 'c': {'a'}, 'd': {'a'}}) == [['a', 'b', 'c']]
    assert _cycles({'a': {'b'}, 'b': {'c'}, 'c': set()}) == []


def declared_dependencies(pkg):
    with open(os.path.join(SRC, pkg, 'package.xml'), encoding='utf-8') as fh:
        text = fh.read()
    return set(re.findall(r'<(?:exec_)?depend>\s*([^<\s]+)\s*</(?:exec_)?depend>', text))


@pytest.mark.parametrize('pkg', sorted(ALLOWED))
def test_every_runtime_import_is_declared_in_package_xml(pkg):
    declared = declared_dependencies(pkg)
    missing = {}
    for mod, path in package_modules(pkg).items():
        for name, line in imports_of(path, mod, path.endswith('__init__.py')):
            top = name.split('.')[0]
            if not top or top == pkg or top in sys.stdlib_module_names or top == '__future__':
                continue
            key = DEPENDENCY_KEYS.get(top, top)
            if key not in declared:
                missing.setdefault(key, f'{os.path.relpath(path, TOP)}:{line}')
    assert not missing, (f'{pkg}/package.xml lacks ' + ', '.join(
        f'{k} (imported at {v})' for k, v in sorted(missing.items())))


#: Files allowed to name a path outside the repository: the CI entry point (it may
#: install test-only tools from there). scripts/bootstrap.sh still cites one in a
#: comment: its text is hashed into the shared venv's bootstrap stamp, so the edit
#: is left to the integrator (one re-bootstrap for every checkout at once).
OUTSIDE_PATHS_ALLOWED = {'.ci/run'}


def test_the_repository_cites_only_itself():
    """Code, tests, scripts and docs cite docs/paper.md and docs/architecture.md, never a
    file outside the checkout (a clone must be auditable on its own)."""
    pattern = re.compile(r'\.\./shared|/work/shared|paper_notes|ARCHITECTURE\.md')
    bad = []
    for sub in ('src', 'tests', 'bench', 'scripts', 'docs', 'config', 'README.md', 'Makefile',
                'skintrace', '.ci'):
        root = os.path.join(TOP, sub)
        paths = [root] if os.path.isfile(root) else [
            os.path.join(d, f) for d, dirs, files in os.walk(root)
            for f in files if '__pycache__' not in d]
        for path in paths:
            rel = os.path.relpath(path, TOP)
            if rel in OUTSIDE_PATHS_ALLOWED or rel == os.path.relpath(__file__, TOP):
                continue
            try:
                with open(path, encoding='utf-8') as fh:
                    text = fh.read()
            except (UnicodeDecodeError, OSError):
                continue
            for i, line in enumerate(text.splitlines(), 1):
                if pattern.search(line):
                    bad.append(f'{rel}:{i}: {line.strip()[:100]}')
    assert not bad, 'files citing outside the repository:\n' + '\n'.join(bad)


#: The longest function (or method) body allowed under src/, in lines from ``def`` to its
#: last line.
MAX_FUNCTION_LINES = 100

#: Folders under src/ the function-length check skips (none: every function is checked).
FUNCTION_LENGTH_PENDING = frozenset()


def long_functions(root, limit=MAX_FUNCTION_LINES, skip=()):
    """['path:line name (N lines)'] of every function under ``root`` longer than ``limit``."""
    out = []
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = [d for d in dirnames if d != '__pycache__']
        rel_dir = os.path.relpath(dirpath, TOP)
        if any(rel_dir == s or rel_dir.startswith(s + os.sep) for s in skip):
            dirnames[:] = []
            continue
        for name in sorted(filenames):
            if not name.endswith('.py'):
                continue
            path = os.path.join(dirpath, name)
            with open(path, encoding='utf-8') as fh:
                tree = ast.parse(fh.read(), path)
            for node in ast.walk(tree):
                if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    lines = node.end_lineno - node.lineno + 1
                    if lines > limit:
                        out.append(f'{os.path.relpath(path, TOP)}:{node.lineno} {node.name} '
                                   f'({lines} lines)')
    return out


def test_no_function_in_src_is_over_100_lines():
    long = long_functions(SRC, skip=FUNCTION_LENGTH_PENDING)
    assert not long, f'functions over {MAX_FUNCTION_LINES} lines (split them into named ' \
        'steps):\n' + '\n'.join(long)


def test_the_function_length_check_finds_a_long_function(tmp_path):
    body = '\n'.join(f'    x{i} = {i}' for i in range(MAX_FUNCTION_LINES))
    (tmp_path / 'm.py').write_text(f'def short():\n    pass\n\n\ndef long():\n{body}\n')
    found = long_functions(str(tmp_path))
    assert len(found) == 1 and found[0].endswith(f'long ({MAX_FUNCTION_LINES + 1} lines)')


def test_bench_scripts_do_not_import_the_test_harness():
    """The bench scripts take what they share with the tests from package code
    (``skintrace_infra.ros_domains``), never from tests/ through ``sys.path``."""
    pattern = re.compile(r"""sys\.path\.\w+\(.*['"]tests['"]|\bimport rosgraph\b|"""
                         r"""\bfrom rosgraph import""")
    bad = []
    for dirpath, dirnames, filenames in os.walk(os.path.join(TOP, 'bench')):
        dirnames[:] = [d for d in dirnames if d != '__pycache__']
        for name in sorted(filenames):
            if name.endswith('.py'):
                path = os.path.join(dirpath, name)
                with open(path, encoding='utf-8') as fh:
                    for i, line in enumerate(fh, 1):
                        if pattern.search(line):
                            bad.append(f'{os.path.relpath(path, TOP)}:{i}: {line.strip()}')
    assert not bad, 'bench scripts reaching into tests/:\n' + '\n'.join(bad)
