"""Process supervisor for a launch description: every node its own process.

Starts the processes of a list of :class:`~skintrace_bringup.launch_file.NodeSpec`
with the process attributes launch's ExecuteProcess honours: ``launch-prefix``,
``env``, ``cwd``, ``output`` (``log``: the process's log file; ``screen``/``both``:
also this terminal, each line prefixed ``[label]``; the log file is always written,
the runner's error reports quote it), ``respawn`` with ``respawn_delay`` and
``respawn_max_retries`` (a process that dies while the group is not stopping is
started again after the delay, as launch does), ``sigterm_timeout`` and
``sigkill_timeout`` (the escalation after SIGINT). Notices when a process exits,
stops the rest (SIGINT, then SIGTERM, then SIGKILL after deadlines) and reports every
exit code. No rclpy here: the graph-side supervision lives in
:mod:`skintrace_bringup.graph_session`.

A node that cannot start says why. Whether a node has *acted* (answered a sample
since its last start) is told by the graph side (:meth:`ProcessGroup.note_acted`).
A node that exits with :data:`EXIT_CONFIG` (a node's configuration error: one line
and exit code 2, :func:`skintrace_infra.node_main.run_node`) before it has ever
acted is not respawned: it would fail the same way again (:attr:`Proc.cannot_start`,
its own error line in :meth:`ProcessGroup.error_line`). Any other exit before it
acted is a failed start: the respawn delay doubles with every failed start in a
row (up to :data:`RESPAWN_BACKOFF_MAX_S`), and from :data:`CRASH_LOOP_STARTS` on
the node is *crash-looping* (:attr:`Proc.crash_looping`). Once a node has acted,
its next respawn comes after the configured ``respawn_delay`` again, however often
it was killed before.
"""

from dataclasses import dataclass, field
import os
import signal
import sys
import subprocess
import threading
import time


def node_executable(package, executable):
    """Path of an installed node executable (``<prefix>/lib/<pkg>/<exe>``)."""
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix
    try:
        prefix = get_package_prefix(package)
    except PackageNotFoundError:
        raise FileNotFoundError(f'package {package!r} is not installed (run make build)') from None
    path = os.path.join(prefix, 'lib', package, executable)
    if not os.access(path, os.X_OK):
        raise FileNotFoundError(f'executable {executable!r} of {package!r} not found at {path}')
    return path


#: Exit code of a node that refused its configuration (run_node: one line, exit 2).
EXIT_CONFIG = 2
#: Failed starts in a row (exits before acting) from which a node is crash-looping.
CRASH_LOOP_STARTS = 3
#: Longest respawn delay of a node whose starts keep failing [s].
RESPAWN_BACKOFF_MAX_S = 30.0
#: The delay doubling starts from this when the configured delay is 0 [s].
RESPAWN_BACKOFF_MIN_S = 0.5


def respawn_delay_s(configured_s, failed_starts):
    """The delay before the next start [s]: the configured delay after a node that
    had acted (``failed_starts`` 0 or 1), doubling with every failed start in a row
    beyond the first, at most :data:`RESPAWN_BACKOFF_MAX_S` (or the configured delay
    when that is longer)."""
    base = float(configured_s or 0.0)
    if failed_starts <= 1:
        return base
    grown = (base if base > 0 else RESPAWN_BACKOFF_MIN_S) * 2.0 ** (failed_starts - 1)
    return min(grown, max(base, RESPAWN_BACKOFF_MAX_S))


@dataclass
class Proc:
    spec: object
    popen: subprocess.Popen
    log_path: str
    returncode: int = None
    #: times this process was started again (respawn)
    restarts: int = 0
    #: exit codes of its earlier runs (respawn), oldest first
    history: list = field(default_factory=list)
    #: monotonic time of the next start when a respawn is due, else None
    respawn_at: float = None
    #: monotonic time of its last start
    started_at: float = field(default_factory=time.monotonic)
    #: it has acted on a sample since its last start (told by the graph side)
    acted: bool = False
    #: it has acted on a sample in any of its runs
    ever_acted: bool = False
    #: starts in a row that ended before the node acted
    failed_starts: int = 0
    #: it exited on a configuration error before it ever acted (not respawned)
    cannot_start: bool = False
    #: the delay before the respawn that is due [s]
    respawn_delay_s: float = None

    @property
    def respawning(self):
        return self.respawn_at is not None

    @property
    def crash_looping(self):
        """Its last :data:`CRASH_LOOP_STARTS` or more starts ended before it acted."""
        return self.failed_starts >= CRASH_LOOP_STARTS


def _pump(stream, log, label):
    """Copy a process's output to its log file and to stderr, line by line."""
    with stream, log:
        for line in iter(stream.readline, b''):
            log.write(line)
            log.flush()
            try:
                sys.stderr.write(f'[{label}] ' + line.decode(errors='replace'))
                sys.stderr.flush()
            except (OSError, ValueError):
                pass


class ProcessGroup:
    """The processes of one graph.

    Parameters
    ----------
    specs : list of NodeSpec
    env : dict
        Environment of every process (must hold ROS_AUTOMATIC_DISCOVERY_RANGE).
    log_dir : str
        One ``<label>.log`` per process (stdout and stderr).
    """

    def __init__(self, specs, env, log_dir):
        if env.get('ROS_AUTOMATIC_DISCOVERY_RANGE') != 'LOCALHOST':
            raise ValueError('refusing to start nodes without ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST')
        self.specs = list(specs)
        self.env = env
        self.log_dir = log_dir
        self.procs = []
        self.stopping = False
        #: {label: seconds from SIGINT to its exit (None: it needed SIGTERM/SIGKILL or
        #: did not exit)} of every process the last :meth:`stop` stopped
        self.stop_times = {}

    def _spawn(self, spec, log_path, append=False):
        cmd = spec.command(node_executable(spec.package, spec.executable))
        env = dict(self.env)
        env.update(getattr(spec, 'env', None) or {})
        log = open(log_path, 'ab' if append else 'wb')
        if append:
            log.write(f'\n--- respawned: {" ".join(cmd)}\n'.encode())
            log.flush()
        screen = getattr(spec, 'output', 'log') in ('screen', 'both')
        popen = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE if screen else log,
                                 stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                 cwd=getattr(spec, 'cwd', None), start_new_session=True)
        if screen:
            threading.Thread(target=_pump, args=(popen.stdout, log, spec.label),
                             daemon=True).start()
        else:
            log.close()
        return popen

    def start(self):
        os.makedirs(self.log_dir, exist_ok=True)
        for spec in self.specs:
            log_path = os.path.join(self.log_dir, spec.label.replace('/', '__') + '.log')
            self.procs.append(Proc(spec, self._spawn(spec, log_path), log_path))
        return self

    def poll(self):
        """Processes that exited since the last call: list of Proc.

        A process marked ``respawn`` that exits while the group is not stopping
        comes back with ``respawning`` true (its start is due after its
        ``respawn_delay``, done by a later :meth:`poll`); its ``returncode`` is the
        exit code of the run that ended.
        """
        out = []
        now = time.monotonic()
        for p in self.procs:
            if p.respawn_at is not None:
                if self.stopping:
                    p.respawn_at = None
                elif now >= p.respawn_at:
                    p.respawn_at = None
                    p.history.append(p.returncode)
                    p.returncode = None
                    p.restarts += 1
                    p.popen = self._spawn(p.spec, p.log_path, append=True)
                    p.started_at, p.acted = time.monotonic(), False
                continue
            if p.returncode is None:
                rc = p.popen.poll()
                if rc is not None:
                    self._exited(p, rc, now)
                    out.append(p)
        return out

    def _exited(self, p, rc, now):
        """Book an exit: a failed start or not, and whether and when it respawns."""
        p.returncode = rc
        spec = p.spec
        p.failed_starts = 0 if p.acted else p.failed_starts + 1
        p.cannot_start = rc == EXIT_CONFIG and not p.ever_acted
        retries = getattr(spec, 'respawn_max_retries', -1)
        if (getattr(spec, 'respawn', False) and not self.stopping and not p.cannot_start
                and (retries < 0 or p.restarts < retries)):
            p.respawn_delay_s = respawn_delay_s(getattr(spec, 'respawn_delay_s', 0.0),
                                                p.failed_starts)
            p.respawn_at = now + p.respawn_delay_s

    def note_acted(self, proc):
        """``proc`` has acted on a sample since its last start: its failed starts
        are forgotten (its next respawn comes after the configured delay)."""
        if proc.returncode is None:
            proc.acted = proc.ever_acted = True
            proc.failed_starts = 0

    def error_line(self, proc):
        """The node's own error line from its log (run_node's ``<node>: error: ...``;
        else the last line), or ''."""
        lines = [ln.strip() for ln in self.tail(proc, 200).splitlines() if ln.strip()]
        for ln in reversed(lines):
            if ': error: ' in ln:
                return ln
        return lines[-1] if lines else ''

    def find(self, executable):
        """The process of ``executable`` (the first, with several circuits)."""
        return next(p for p in self.procs if p.spec.executable == executable)

    def kill(self, proc, sig=signal.SIGKILL, timeout_s=10.0):
        """Send ``sig`` (SIGKILL) to ``proc`` and wait for its exit; its exit code is
        taken by the next :meth:`poll` (a process marked ``respawn`` is then due again)."""
        proc.popen.send_signal(sig)
        proc.popen.wait(timeout_s)

    def restart(self, proc, params=None):
        """Start ``proc``'s node again now (after it died or was killed), with
        ``params`` over its spec's parameters for this start only; its log goes on."""
        if proc.popen.poll() is None:
            raise RuntimeError(f'{proc.spec.label} is still running')
        saved = dict(proc.spec.params)
        proc.spec.params.update(params or {})
        try:
            popen = self._spawn(proc.spec, proc.log_path, append=True)
        finally:
            proc.spec.params.clear()
            proc.spec.params.update(saved)
        proc.history.append(proc.popen.returncode)
        proc.respawn_at = None
        proc.returncode = None
        proc.restarts += 1
        proc.popen = popen
        proc.started_at, proc.acted = time.monotonic(), False
        return proc

    def restarts(self):
        """{label: times started again} of every process that was respawned."""
        return {p.spec.label: p.restarts for p in self.procs if p.restarts}

    def running(self):
        return [p for p in self.procs if p.returncode is None and p.popen.poll() is None]

    def stop(self, timeout_s=10.0, last=('bag_recorder',)):
        """SIGINT everything still running; escalate after ``timeout_s``. Returns codes.

        The executables in ``last`` (the recorder) are stopped after all others
        have exited, so they see every message the others sent.
        """
        self.stopping = True
        for p in self.procs:
            p.respawn_at = None
        early = [p for p in self.procs if p.spec.executable not in last]
        late = [p for p in self.procs if p.spec.executable in last]
        for group in (early, late):
            self._stop(group, timeout_s)
        self.poll()
        return self.exit_codes()

    def _stop(self, procs, timeout_s):
        # launch's escalation: SIGINT, sigterm_timeout, SIGTERM, sigkill_timeout, SIGKILL
        # (the node's own timeouts when its launch file sets them)
        def longest(attr, default):
            vals = [getattr(p.spec, attr, None) for p in procs]
            vals = [v for v in vals if v is not None]
            return max(vals) if vals else default
        from .stop_ledger import record
        t_int = time.monotonic()
        stopped = [p for p in procs if p.returncode is None and p.popen.poll() is None]
        exited_at = {}
        escalated = set()

        def note_exits():
            for p in stopped:
                if id(p) not in exited_at and p.popen.poll() is not None:
                    exited_at[id(p)] = time.monotonic()

        for sig, wait_s in ((signal.SIGINT, longest('sigterm_timeout_s', timeout_s)),
                            (signal.SIGUSR1, 0.5),
                            (signal.SIGTERM, longest('sigkill_timeout_s', 5.0)),
                            (signal.SIGKILL, 5.0)):
            alive = [p for p in procs if p.returncode is None and p.popen.poll() is None]
            note_exits()
            if not alive:
                break
            if sig in (signal.SIGTERM, signal.SIGKILL):
                escalated.update(id(p) for p in alive)
            if sig == signal.SIGUSR1:
                # still running after SIGINT: have each dump its threads' stacks into
                # its log (skintrace nodes register faulthandler for SIGUSR1), then escalate
                names = ', '.join(p.spec.label for p in alive)
                print(f'skintrace: {names} did not stop within {timeout_s:g} s of SIGINT; '
                      f'stacks in the log, then SIGTERM', file=sys.stderr, flush=True)
            for p in alive:
                try:
                    p.popen.send_signal(sig)
                except ProcessLookupError:
                    pass
            deadline = time.monotonic() + wait_s
            while time.monotonic() < deadline and any(p.popen.poll() is None for p in alive):
                time.sleep(0.02)
                note_exits()
        note_exits()
        for p in stopped:   # how long each took (stop_ledger: the 2 s target)
            t = exited_at.get(id(p))
            self.stop_times[p.spec.label] = (None if t is None or id(p) in escalated
                                             else t - t_int)
            record(p.spec.label, None if t is None else t - t_int, p.popen.poll(),
                   id(p) in escalated)

    def exit_codes(self):
        return {p.spec.label: (p.returncode if p.returncode is not None else p.popen.poll())
                for p in self.procs}

    def tail(self, proc, lines=15):
        try:
            with open(proc.log_path, 'rb') as fh:
                text = fh.read().decode(errors='replace')
        except OSError:
            return ''
        return '\n'.join(text.splitlines()[-lines:])
