"""Every verb's argument parsing and flag checks driven with random flags
(hypothesis): the outcome is always exit code 0 or 2 (argparse's usage error, or
one line from the checks), never another exception, within bounded time and
memory, and nothing is started or written (``parse_and_validate`` does not run
the verb). Then a few real runs of the verbs that start or write something, with
the flags an operator gets wrong, checked for one line, exit 2 and nothing left
behind."""

import argparse
import contextlib
import io
import os
import resource
import subprocess
import time
import pathlib

import pytest

# hypothesis is pinned in requirements/python.in: no skip, the fuzz test runs wherever the
# suite does (CI included)
from hypothesis import HealthCheck, given, settings, strategies as st  # noqa: E402

from skintrace_bringup.cli import VERBS, CliError, main, parse_and_validate  # noqa: E402

TOP = pathlib.Path(__file__).resolve().parents[3]
SKINTRACE = str(TOP / 'skintrace')

NUMBERS = st.one_of(
    st.sampled_from(['nan', 'inf', '-inf', '0', '-1', '1e308', '-0', '1e-320', '3', '10',
                     '0.5', '100000000000', 'x', '']),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(min_value=-10**12, max_value=10**12).map(str))
TEXT = st.one_of(st.sampled_from(['', '-', '--', 'paper', 'nope', '/', '/nonexistent/x',
                                  '/ladrc_controller', 'a:=b', 'duration_s:=5', 'x.yaml',
                                  '/tmp']),
                 st.text(alphabet='abc/._-:=0123456789 ', max_size=12))


def _parser(verb):
    import importlib
    module = importlib.import_module(f'skintrace_bringup.cli.{VERBS[verb][0]}')
    p = argparse.ArgumentParser(prog=verb)
    module.add_arguments(p)
    return p


def _value(draw, action, paths):
    if action.choices is not None and not isinstance(action, argparse._SubParsersAction):
        return draw(st.one_of(st.sampled_from([str(c) for c in action.choices]), TEXT))
    if action.type in (float, int):
        return draw(NUMBERS)
    return draw(st.one_of(st.sampled_from(paths), TEXT))


@st.composite
def argv_for(draw, parser, paths):
    argv = []
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        if isinstance(action, argparse._SubParsersAction):
            name = draw(st.sampled_from(sorted(action.choices)))
            return argv + [name] + draw(argv_for(action.choices[name], paths))
        if not action.option_strings:          # positional
            if action.nargs == '?' and draw(st.booleans()):
                continue
            argv.append(_value(draw, action, paths))
            continue
        if not draw(st.integers(0, 3)) == 0:   # each option given about one time in four
            continue
        flag = draw(st.sampled_from(action.option_strings))
        if action.nargs == 0:
            argv.append(flag)
        elif action.nargs == '?' and draw(st.booleans()):
            argv.append(flag)
        else:
            argv += [flag, _value(draw, action, paths)]
    return argv


@pytest.fixture(scope='module')
def paths(tmp_path_factory):
    base = tmp_path_factory.mktemp('fuzz')
    (base / 'a_file').write_text('x')
    (base / 'a_dir').mkdir()
    (base / 'full_dir').mkdir()
    (base / 'full_dir' / 'f').write_text('x')
    return [str(base / 'a_file'), str(base / 'a_dir'), str(base / 'full_dir'),
            str(base / 'new'), str(base / 'new' / 'deeper' / 'x.png'), str(base / 'x.csv')]


def _outcome(verb, argv):
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            _, args = parse_and_validate(verb, argv)
            _accepted_is_sane(verb, args)
            return 0, err.getvalue()
        except SystemExit as exc:
            return exc.code, err.getvalue()
        except (CliError, ValueError, FileNotFoundError) as exc:
            assert '\n' not in str(exc), (verb, argv, str(exc))
            return 2, str(exc)


def _accepted_is_sane(verb, args):
    """What the checks let through: finite numbers, positive durations and deadlines,
    output paths of the right kind."""
    import math
    for name, v in vars(args).items():
        if isinstance(v, float) and verb not in ('em', 'thermal', 'design'):
            assert math.isfinite(v), (verb, name, v)
        if name in ('duration_s', 'timeout_s', 'ready_timeout_s') and v is not None \
                and verb in ('simulate', 'report', 'demo', 'commission', 'param', 'reset-trip'):
            assert v > 0, (verb, name, v)
        if name in ('record', 'log_dir') and v:
            assert not os.path.isfile(v), (verb, name, v)
        if name in ('csv', 'plot') and v and verb in ('simulate', 'up'):
            assert not os.path.isdir(v), (verb, name, v)


@pytest.mark.parametrize('verb', sorted(VERBS))
def test_every_verb_parses_and_checks_any_flags(verb, paths):
    parser = _parser(verb)
    before = set(os.listdir(os.path.dirname(paths[0])))
    codes = set()

    @settings(max_examples=60, deadline=None, derandomize=True,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(argv=argv_for(parser, paths))
    def one(argv):
        t0 = time.monotonic()
        code, said = _outcome(verb, argv)
        codes.add(code)
        assert code in (0, 2), (verb, argv, code, said)
        assert 'Traceback' not in said, (verb, argv, said)
        assert time.monotonic() - t0 < 10.0, (verb, argv)

    one()
    # a parser that refused everything would pass the drawn flags alone (on doctor,
    # field-sim, opcua and simulate no drawn argv is accepted): the verb's least valid
    # argv is accepted, through the same checks, and some drawn argv is refused (doctor
    # has one flag, --json, and nothing to refuse)
    codes.add(_outcome(verb, _least_valid_argv(verb, paths))[0])
    assert codes == ({0} if verb == 'doctor' else {0, 2}), (verb, codes)
    # nothing created beside the fixture's paths, and the process stayed small
    assert set(os.listdir(os.path.dirname(paths[0]))) == before
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss < 2 * 1024 * 1024   # KiB


def _least_valid_argv(verb, paths):
    """The shortest argv the verb accepts (its required arguments only)."""
    return {'bag': ['info', paths[1]], 'em': ['--frequency-hz', '50'],
            'thermal': ['--velocity-m-s', '0.5'], 'field-sim': ['--port', '5020'],
            'identify': ['--synthetic'], 'opcua': ['user', 'list', '--users', paths[0]],
            'param': ['list'], 'report': [paths[3]]}.get(verb, [])


REAL_RUNS = [
    # the verbs that start nodes or write: each refused before it does anything
    ('simulate', '--duration-s', 'inf'),
    ('simulate', '--sample-period-s', '0.001', '--duration-s', '1e9'),
    ('report', '{tmp}/report', '--duration-s', 'inf'),
    ('up', '--timeout-s', '-1'),
    ('up', '--timeout-s', 'nan'),
    ('up', '--duration-s', '100', '--arg', 'duration_s:=50'),
    ('up', '--record', '{file}'),
    ('up', '--log-dir', '{file}'),
    ('up', '--scenario', 'no_such_scenario'),
    ('up', '--scenario', '{paper_scenario}'),
    ('demo', '--out', '{file}'),
    ('demo', '--duration-s', '-1', '--out', '{tmp}/demo'),
    ('commission', '--out', '{file}'),
    ('commission', '--velocity-m-s', '0', '--out', '{tmp}/commission'),
    ('simulate', '--csv', '{tmp}', '--duration-s', '50'),
    ('param', 'check', '{typo}'),
]


@pytest.mark.parametrize('argv', REAL_RUNS, ids=[' '.join(a[:3]) for a in REAL_RUNS])
def test_real_runs_refuse_with_one_line_and_leave_nothing(tmp_path, argv):
    afile = tmp_path / 'a_file'
    afile.write_text('x')
    typo = tmp_path / 'typo.yaml'
    typo.write_text('/**/ladrc_controler:\n  ros__parameters:\n    setpont_c: 60.0\n')
    # a scenario on a plant that cannot model zero flow
    paper_scenario = tmp_path / 'paper_scenario.yaml'
    paper_scenario.write_text('scenario:\n  plant: paper\n  duration_s: 600\n'
                              '  flow_m_s: [[0, 0.5], [300, 0.0]]\n')
    argv = [a.format(tmp=tmp_path, file=afile, typo=typo, paper_scenario=paper_scenario)
            for a in argv]
    before = set(os.listdir(tmp_path))
    env = dict(os.environ, ROS_DOMAIN_ID=os.environ.get('ROS_DOMAIN_ID', '0'))
    t0 = time.monotonic()
    res = subprocess.run([SKINTRACE] + argv, capture_output=True, text=True, timeout=120,
                         env=env, cwd=tmp_path)
    assert time.monotonic() - t0 < 60.0
    assert res.returncode in (1, 2) and 'Traceback' not in res.stderr, res.stderr
    lines = [line for line in res.stderr.splitlines() if line.strip()]
    assert len(lines) >= 1 and lines[-1].startswith(f'skintrace {argv[0]}') or \
        argv[0] == 'param', res.stderr
    if argv[0] != 'param':
        assert res.returncode == 2 and len(lines) == 1, res.stderr
    assert set(os.listdir(tmp_path)) == before      # no run folder, no file written


def test_main_returns_2_for_an_unforeseen_os_error(tmp_path, capsys):
    # a parent directory that is a file: the checks see it, one line
    out = tmp_path / 'f'
    out.write_text('x')
    assert main(['simulate', '--duration-s', '50', '--csv', str(out / 'x.csv')]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
