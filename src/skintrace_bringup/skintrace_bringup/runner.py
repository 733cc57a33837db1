"""Process supervisor for a launch description: every node its own process.

Starts the processes of a list of :class:`~skintrace_bringup.launch_file.NodeSpec`,
forwards SIGINT/SIGTERM to all of them, notices when one exits, stops the rest
(SIGINT, then SIGTERM, then SIGKILL after deadlines) and reports every exit code.
No rclpy here: the graph-side supervision lives in :mod:`skintrace_bringup.cli.up`.
"""

from dataclasses import dataclass
import os
import signal
import sys
import subprocess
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


@dataclass
class Proc:
    spec: object
    popen: subprocess.Popen
    log_path: str
    returncode: int = None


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

    def start(self):
        os.makedirs(self.log_dir, exist_ok=True)
        for spec in self.specs:
            cmd = spec.command(node_executable(spec.package, spec.executable))
            log_path = os.path.join(self.log_dir, spec.label.replace('/', '__') + '.log')
            log = open(log_path, 'wb')
            popen = subprocess.Popen(cmd, env=self.env, stdout=log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, start_new_session=True)
            log.close()
            self.procs.append(Proc(spec, popen, log_path))
        return self

    def poll(self):
        """Processes that exited since the last call: list of Proc."""
        out = []
        for p in self.procs:
            if p.returncode is None:
                rc = p.popen.poll()
                if rc is not None:
                    p.returncode = rc
                    out.append(p)
        return out

    def running(self):
        return [p for p in self.procs if p.returncode is None and p.popen.poll() is None]

    def signal_all(self, sig):
        for p in self.running():
            try:
                p.popen.send_signal(sig)
            except ProcessLookupError:
                pass

    def stop(self, timeout_s=10.0, last=('bag_recorder',)):
        """SIGINT everything still running; escalate after ``timeout_s``. Returns codes.

        The executables in ``last`` (the recorder) are stopped after all others
        have exited, so they see every message the others sent.
        """
        early = [p for p in self.procs if p.spec.executable not in last]
        late = [p for p in self.procs if p.spec.executable in last]
        for group in (early, late):
            self._stop(group, timeout_s)
        self.poll()
        return self.exit_codes()

    def _stop(self, procs, timeout_s):
        for sig, wait_s in ((signal.SIGINT, timeout_s), (signal.SIGUSR1, 0.5),
                            (signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
            alive = [p for p in procs if p.returncode is None and p.popen.poll() is None]
            if not alive:
                return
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
