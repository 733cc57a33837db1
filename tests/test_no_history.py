"""The repository speaks of the product, not of how it was built: no work-log history in
the tracked files (docs, comments, test names, BENCHMARKS.md). Git keeps the history.

What counts as history (each a regular expression below, with the reason):

- a work-log session label: the word session followed by a number (a graph session or
  an OPC UA session is product vocabulary and has no number);
- an issue number: the word issue followed by a number;
- a numbered run label: ``Run`` and a number, or ``bench run`` and a number;
- a commit reference: ``at``/``main``/``campaign at`` followed by a short hash, and any
  hash-like token that names a commit of this repository (a hex id that is no commit, a
  key or a checksum, is not history); BENCHMARKS.md's generated footers, which record
  the commit of each stored result, are metadata and exempt;
- a dated run: a calendar date or a wall-clock time in UTC, outside data files (results
  files, recorded bags, fixtures), where dates are data.

Pure: ``git grep`` and ``git cat-file`` only; a checkout without git skips, saying so.
"""

import os
import re
import shutil
import subprocess

import pytest

TOP = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
THIS = os.path.relpath(os.path.abspath(__file__), TOP)

#: (name, git grep -E pattern, case-insensitive)
PATTERNS = [
    ('session label', r'\bsession[- ][0-9]+', True),
    ('work-log session', r'\b(previous|last|earlier) session\b', True),
    ('issue number', r'\bissues? #?[0-9]+', True),
    ('run label', r'\bRun [0-9]+\b|\bbench run [0-9]+\b', False),
    ('commit reference', r'\b(at|main|campaign at) `?[0-9a-f]{7,40}\b', False),
    ('dated run', r'\b20[0-9]{2}-[01][0-9]-[0-3][0-9]\b', False),
    ('dated run', r'\b[0-2]?[0-9]:[0-5][0-9]( ?- ?[0-2]?[0-9]:[0-5][0-9])? UTC\b', False),
]

#: files whose contents are data (stored results, recordings, fixtures): dates and hex ids
#: there are values, not history
DATA_GLOBS = (':!*.json', ':!*.csv', ':!*.mcap', ':!*.db3', ':!*.bag', ':!*.pem', ':!*.der',
              ':!requirements/*.txt')

#: Files exempt from the check while other work rewrites them (none now: every tracked
#: file is checked).
PENDING_SCRUB = frozenset()

HEX_TOKEN = re.compile(r'(?<![0-9A-Za-z_/.-])([0-9a-f]{7,40})(?![0-9A-Za-z_-])')
#: BENCHMARKS.md's generated footer: the commit of a stored result (metadata)
FOOTER_COMMIT = re.compile(r'commit `[0-9a-f]{7,40}(\+changes)?`')


def _git(*args, stdin=None):
    return subprocess.run(['git', '-C', TOP, *args], capture_output=True, text=True,
                          input=stdin)


def _in_git_checkout():
    return shutil.which('git') is not None and _git('rev-parse', '--git-dir').returncode == 0


pytestmark = pytest.mark.skipif(not _in_git_checkout(),
                                reason='not a git checkout (or no git): the history patterns '
                                       'are checked with git grep on tracked files')


def _grep(pattern, ignore_case):
    args = ['grep', '-n', '-I', '-E'] + (['-i'] if ignore_case else []) + [
        '-e', pattern, '--', '.', f':!{THIS}', *DATA_GLOBS]
    res = _git(*args)
    assert res.returncode in (0, 1), res.stderr
    for line in res.stdout.splitlines():
        path, lineno, text = line.split(':', 2)
        yield path, int(lineno), text


def _commit_tokens():
    """(path, line, token) for every hash-like token (letters and digits) that names a
    commit of this repository."""
    res = _git('grep', '-n', '-I', '-E', '-e', r'\b[0-9a-f]{7,40}\b', '--', '.', f':!{THIS}',
               *DATA_GLOBS)
    assert res.returncode in (0, 1), res.stderr
    cands = []
    for line in res.stdout.splitlines():
        path, lineno, text = line.split(':', 2)
        if path == 'BENCHMARKS.md':
            text = FOOTER_COMMIT.sub('', text)
        for tok in HEX_TOKEN.findall(text):
            if re.search('[a-f]', tok) and re.search('[0-9]', tok):
                cands.append((path, int(lineno), tok))
    if not cands:
        return []
    commits = _commits_among({t for _, _, t in cands})
    return [c for c in cands if c[2] in commits]


def _commits_among(tokens):
    """The hex tokens that name a commit of this repository."""
    names = sorted(tokens)
    out = _git('cat-file', '--batch-check=%(objecttype)',
               stdin=''.join(n + '\n' for n in names)).stdout.splitlines()
    return {n for n, kind in zip(names, out) if kind.strip() == 'commit'}


def _hits():
    hits = []
    for name, pattern, ignore_case in PATTERNS:
        for path, lineno, text in _grep(pattern, ignore_case):
            if name == 'commit reference' and path == 'BENCHMARKS.md' and not re.search(
                    pattern, FOOTER_COMMIT.sub('', text)):
                continue
            hits.append((path, lineno, name, text.strip()))
    for path, lineno, tok in _commit_tokens():
        hits.append((path, lineno, 'commit reference', tok))
    return sorted(set(hits))


def test_no_work_log_history_in_tracked_files():
    hits = [h for h in _hits() if h[0] not in PENDING_SCRUB]
    assert not hits, 'history in tracked files (git keeps it; say what the product does):\n' + \
        '\n'.join(f'{p}:{n}: {what}: {text[:120]}' for p, n, what, text in hits)


def test_patterns_catch_history_and_spare_product_vocabulary():
    """The patterns against sentences of both kinds (an outside check of the regexes)."""
    def caught(text):
        for _, pattern, ignore_case in PATTERNS:
            if re.search(pattern, text, re.I if ignore_case else 0):
                return True
        return False
    history = ['### ' + 'Session' + ' 6 (the wall time)', 'as in ' + 'issue' + ' 14',
               'the rt20 campaign ' + 'at' + ' 6c81711', 'measured ' + '2026' + '-12-16',
               '16:29-16:36 ' + 'UTC', '### ' + 'Run' + ' 5: every mode',
               'the tuning of the ' + 'previous' + ' session']
    product = ['one graph session per run', 'the OPC UA session of the client',
               'a session timeout of 30 s', 'run 3 times', 'at 80 C', 'sha256 0123abc',
               'at 10 s a sample']
    assert [t for t in history if not caught(t)] == []
    assert [t for t in product if caught(t)] == []


def test_the_scan_reads_the_tracked_files_and_knows_a_commit():
    """The check is not vacuous: git grep sees the tracked docs, a hash-like token in a
    sentence is found, and a commit's short id is told from a hex id that is no commit."""
    assert any(p == 'README.md' for p, _, _ in _grep(r'\bskintrace\b', False))
    head = _git('rev-parse', '--short=7', 'HEAD').stdout.strip()
    assert HEX_TOKEN.findall(f'the campaign at {head}, measured') == [head]
    assert _commits_among({head, '0123abc'}) == {head}
    assert FOOTER_COMMIT.sub('', f'commit `{head}`; machine') == '; machine'
