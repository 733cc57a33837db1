"""A benchmark's results file: what it measured, the explanation it printed beside
the figures, and the command, commit and machine that produced them.

Every bench script ends with ``sys.exit(benchlib.run(main))``: ``run`` calls the
script's ``main``, keeps what it printed (the markdown section, then the JSON line
of its measurements, last), and writes ``bench/results/<script>.json``.
``bench/benchmarks_md.py`` renders BENCHMARKS.md from those files only, so the text
beside each table is the script's own and every figure there has its command.

A script's exit code is kept: non-zero when a stated target was missed (the figures
are still recorded, and BENCHMARKS.md shows the miss).
"""

import io
import json
import os
import platform
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
TOP = os.path.dirname(HERE)
RESULTS_DIR = os.path.join(HERE, 'results')

#: the benchmark sets, in BENCHMARKS.md's order: ``make bench`` runs ``default`` (the
#: scripts' wall times in their results files, summed: under 20 minutes on the 2-core
#: reference machine); an entry may carry the script's arguments; each other set has its own target (``make bench-NAME``): hours
#: (soak), tens of minutes (faults, suite, commission, container)
SETS = {
    'default': ['bench_control_quality.py', 'bench_ladrc_vs_pyadrc.py',
                'bench_pso_vs_pyswarms.py', 'bench_recorder.py', 'bench_lockstep.py',
                'bench_startup.py', 'bench_stop.py', 'bench_opcua.py', 'bench_graph.py'],
    'container': ['bench_container.py', 'bench_container_tail.py'],
    'faults': ['bench_faults.py', 'bench_bridge_sweep.py'],
    'commission': ['bench_commission.py', 'bench_commission_sweep.py'],
    'suite': ['bench_suite.py --clone'],
    'soak': ['bench_soak.py'],
    'field': ['bench_field_latency.py'],
}

#: wall time [s] of a default-set script whose results file holds none (figures carried
#: over from a run that did not record it), from the script's own structure on the 2-core
#: machine: lockstep 5 rounds of about 45 s (two Float64 rings, up, up --container, two
#: ping-pongs of 2000 samples); startup 3 rounds of about 30 s (floor 5 s, up 9.5 s twice, the small starts);
#: stop 10 cycles (its default) of start-up, 4 s of loop and the stop, about 10 s each;
#: opcua 2 cases of 15 s (its default) and their start-ups
ESTIMATED_WALL_S = {'bench_lockstep.py': 225.0, 'bench_startup.py': 90.0,
                    'bench_stop.py': 100.0, 'bench_opcua.py': 80.0}


def machine():
    """The machine a run saw: cores, 1/5/15-minute load averages, CPU and Python."""
    cpu = ''
    try:
        with open('/proc/cpuinfo', encoding='utf-8') as fh:
            for line in fh:
                if line.startswith('model name'):
                    cpu = line.split(':', 1)[1].strip()
                    break
    except OSError:
        pass
    return {'cores': os.cpu_count(), 'load_average': [round(x, 2) for x in os.getloadavg()],
            'cpu': cpu, 'system': f'{platform.system()} {platform.machine()}',
            'python': platform.python_version()}


def commit():
    """The checkout's commit (short hash), with ``+changes`` when tracked files differ."""
    def git(*args):
        return subprocess.run(['git', '-C', TOP, *args], capture_output=True,
                              text=True).stdout.strip()
    head = git('rev-parse', '--short=10', 'HEAD') or 'unknown'
    # (what the benchmarks themselves write does not count: a set's later scripts
    # run beside the results files its earlier ones rewrote)
    dirty = git('status', '--porcelain', '--untracked-files=no', '--', '.',
                ':(exclude)bench/results', ':(exclude)BENCHMARKS.md',
                ':(exclude)bench/commission_sweep.json')
    return head + ('+changes' if dirty else '')


def script_of(entry):
    """The script of a :data:`SETS` entry (``NAME.py`` and, optionally, its arguments)."""
    return entry.split()[0]


def results_path(script):
    script = script_of(script)
    return os.path.join(RESULTS_DIR, os.path.splitext(os.path.basename(script))[0] + '.json')


def split_output(text):
    """``(markdown, measured)``: the printed text from its first ``## `` heading on (all
    of it when there is none) and the JSON object of its last line (``None`` when the
    last line is not JSON)."""
    lines = text.rstrip('\n').splitlines()
    while lines and not lines[-1].strip():
        lines.pop()
    if lines:
        try:
            measured = json.loads(lines[-1])
            lines = lines[:-1]
        except json.JSONDecodeError:
            measured = None
    else:
        measured = None
    # progress lines printed before the section's heading are not part of it
    heading = next((i for i, line in enumerate(lines) if line.startswith('## ')), 0)
    return '\n'.join(lines[heading:]).strip('\n'), measured


def write(script, argv, markdown, measured, exit_code, wall_s=None, path=None):
    """Write one results file (see the module docstring for its keys)."""
    record = {
        'script': 'bench/' + os.path.relpath(os.path.abspath(script), HERE),
        'command': ' '.join(['python', 'bench/' + os.path.relpath(os.path.abspath(script), HERE),
                             *argv]),
        'commit': commit(),
        'machine': machine(),
        'exit_code': exit_code,
        'wall_s': None if wall_s is None else round(wall_s, 1),
        'markdown': markdown,
        'measured': measured,
    }
    path = path or results_path(script)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, 'w', encoding='utf-8') as fh:
        json.dump(record, fh, indent=1, sort_keys=True, default=str)
        fh.write('\n')
    return path


class _Tee(io.TextIOBase):
    def __init__(self, out):
        self.out, self.buf = out, io.StringIO()

    def write(self, s):
        self.buf.write(s)
        return self.out.write(s)

    def flush(self):
        self.out.flush()


def run(main, *args, record=True):
    """Run a bench script's ``main(*args)``, echoing and keeping its stdout; write its
    results file (unless ``record`` is false: a short variant that tests run) and
    return its exit code."""
    script = sys.modules['__main__'].__file__
    t0 = time.monotonic()
    tee = _Tee(sys.stdout)
    sys.stdout = tee
    try:
        try:
            rc = main(*args)
        except SystemExit as e:
            rc = e.code
            if isinstance(rc, str):
                print(rc, file=sys.stderr)
    finally:
        sys.stdout = tee.out
    code = rc if isinstance(rc, int) else (0 if rc is None else 1)
    # a help text or a usage error (exit 2) measured nothing: the stored result stays
    if record and not ({'-h', '--help'} & set(sys.argv[1:])) and code != 2:
        markdown, measured = split_output(tee.buf.getvalue())
        path = write(script, sys.argv[1:], markdown, measured, code,
                     wall_s=time.monotonic() - t0)
        print(f'results: {os.path.relpath(path, TOP)}', file=sys.stderr)
        if '--update' in sys.argv:
            import benchmarks_md
            benchmarks_md.main([])
    return code
