"""Rewrite the node executables colcon installed (install/<pkg>/lib/<pkg>/<exe>)
as direct-import launchers.

``colcon build --symlink-install`` (``setup.py develop``) writes every console
script in setuptools' EASY-INSTALL-ENTRY-SCRIPT form: it imports
``importlib.metadata`` and scans ``sys.path`` for the distribution before it
imports the node, 0.2-0.6 s of each node's start-up here (more under load). A
SIGINT in that span is an unhandled KeyboardInterrupt (exit -2), because it comes
before :mod:`skintrace_infra.entry` can take the signal over. The launcher written
here does what pip's own console scripts do: import the entry function named in
the package's ``entry_points.txt`` and call it, with the same interpreter line.

Usage: ``python scripts/direct_scripts.py INSTALL_DIR BUILD_DIR`` (scripts/build.sh runs it
after every colcon build). Only scripts of skintrace packages whose entry lives in
a ``skintrace_*.entry`` module are rewritten; anything else is left as it is.
"""

import configparser
import glob
import os
import sys

MARK = '# skintrace direct launcher (scripts/direct_scripts.py)'


def entries(install_dir, build_dir):
    """(script path, module, function) of every skintrace node entry installed
    (``entry_points.txt`` is in the build tree for a symlink install, in the
    install tree otherwise)."""
    found = glob.glob(os.path.join(build_dir, 'skintrace_*', '*.egg-info', 'entry_points.txt'))
    found += glob.glob(os.path.join(install_dir, 'skintrace_*', '**', 'entry_points.txt'),
                       recursive=True)
    seen = set()
    for ep in found:
        cp = configparser.ConfigParser()
        cp.read(ep)
        if not cp.has_section('console_scripts'):
            continue
        for exe, target in cp.items('console_scripts'):
            module, _, func = target.strip().partition(':')
            pkg = module.split('.')[0]
            if pkg.startswith('skintrace_') and module.endswith('.entry') and func:
                path = os.path.join(install_dir, pkg, 'lib', pkg, exe)
                if path not in seen:
                    seen.add(path)
                    yield path, module, func


def rewrite(path, module, func):
    """Write the launcher for ``module:func`` at ``path`` (keeping its interpreter
    line); False if there is no such script."""
    if not os.path.isfile(path):
        return False
    with open(path) as fh:
        first = fh.readline().rstrip('\n')
    if not first.startswith('#!'):
        return False
    text = (f'{first}\n{MARK}\nimport sys\n\nfrom {module} import {func}\n\n'
            f'if __name__ == "__main__":\n    sys.exit({func}())\n')
    tmp = path + '.tmp'
    with open(tmp, 'w') as fh:
        fh.write(text)
    os.chmod(tmp, 0o755)
    os.replace(tmp, path)
    return True


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2:
        print('usage: direct_scripts.py INSTALL_DIR BUILD_DIR', file=sys.stderr)
        return 2
    n = sum(rewrite(*e) for e in entries(argv[0], argv[1]))
    print(f'skintrace build: {n} node launchers written')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
