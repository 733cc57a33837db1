"""BENCHMARKS.md is generated: it is exactly what the stored results files render, and
every benchmark script records its results and belongs to a benchmark set.

The renderer runs as its own process (``bench/benchmarks_md.py --check``); no test
imports a bench script.
"""

import os
import re
import subprocess
import sys

TOP = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BENCH = os.path.join(TOP, 'bench')


def test_benchmarks_md_is_what_the_results_files_render():
    res = subprocess.run([sys.executable, os.path.join(BENCH, 'benchmarks_md.py'), '--check'],
                         cwd=TOP, capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr + res.stdout


def test_every_bench_script_writes_its_results_file():
    scripts = sorted(f for f in os.listdir(BENCH) if f.startswith('bench_') and f.endswith('.py'))
    assert scripts
    missing = []
    for f in scripts:
        with open(os.path.join(BENCH, f), encoding='utf-8') as fh:
            text = fh.read()
        if not re.search(r"^if __name__ == '__main__':\n(    .*\n)*    (sys\.exit|raise SystemExit)"
                         r"\(benchlib\.run\(main", text, re.M):
            missing.append(f)
    assert missing == [], 'bench scripts that do not end in benchlib.run(main): ' + \
        ', '.join(missing)


def test_no_test_imports_a_bench_script():
    hits = []
    for base in ('tests', 'src'):
        for root, _, files in os.walk(os.path.join(TOP, base)):
            for f in files:
                if not f.endswith('.py'):
                    continue
                path = os.path.join(root, f)
                with open(path, encoding='utf-8') as fh:
                    for n, line in enumerate(fh, 1):
                        if 'bench' in line and re.search(
                                r"sys\.path\.\w+\(|spec_from_file_location\(|"
                                r"^\s*(from|import)\s+(bench_|benchlib|benchmarks_md)", line):
                            hits.append(f'{os.path.relpath(path, TOP)}:{n}')
    assert hits == []


def test_check_fails_on_a_hand_edit_a_changed_result_and_a_stray_script(tmp_path):
    """The check itself can fail: on a copy of bench/ and BENCHMARKS.md, a figure edited
    by hand, a results file changed without a render and a script in no set each give
    exit 1 with the reason; the untouched copy gives 0."""
    import json
    import shutil
    bench = tmp_path / 'bench'
    shutil.copytree(BENCH, bench, ignore=shutil.ignore_patterns('__pycache__'))
    md = tmp_path / 'BENCHMARKS.md'
    shutil.copyfile(os.path.join(TOP, 'BENCHMARKS.md'), md)

    def check():
        return subprocess.run([sys.executable, str(bench / 'benchmarks_md.py'), '--check'],
                              cwd=tmp_path, capture_output=True, text=True, timeout=60)

    assert check().returncode == 0
    original = md.read_text(encoding='utf-8')
    md.write_text(original + 'a figure added by hand\n', encoding='utf-8')
    res = check()
    assert res.returncode == 1 and 'differs from the results files' in res.stderr
    md.write_text(original, encoding='utf-8')
    path = sorted((bench / 'results').glob('*.json'))[0]
    rec = json.loads(path.read_text(encoding='utf-8'))
    rec['markdown'] = (rec.get('markdown') or '') + '\nchanged without a render\n'
    path.write_text(json.dumps(rec), encoding='utf-8')
    res = check()
    assert res.returncode == 1 and 'differs from the results files' in res.stderr
    (bench / 'bench_stray.py').write_text('', encoding='utf-8')
    res = check()
    assert res.returncode == 1 and 'bench_stray.py' in res.stderr
