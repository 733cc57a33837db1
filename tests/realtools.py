"""The real ROS 2 tools (ros2 launch, launch_test, ros2 param/topic/node) for the tests
that run them: where they are (an apt Jazzy, or `make test UPSTREAM_ROS=DIR`, which puts
them on PATH), and a scratch environment for them."""

import importlib.util
import os
import re
import shutil
import signal
import subprocess
import time


def missing():
    """None when ros2, launch_test and their Python packages are there, else why not (one line)."""
    for module in ('launch', 'launch_ros', 'launch_testing', 'ros2cli', 'ros2param', 'ros2topic'):
        if importlib.util.find_spec(module) is None:
            return (f'the upstream ROS 2 tools are not installed (no Python package {module!r}; '
                    'an apt Jazzy has them, or run `make test UPSTREAM_ROS=DIR`)')
    for exe in ('ros2', 'launch_test'):
        if shutil.which(exe) is None:
            return f'{exe!r} is not on PATH (an apt Jazzy has it, or `make test UPSTREAM_ROS=DIR`)'
    return None


def tool_env(env, scratch):
    """``env`` plus a scratch ROS_HOME, ROS_LOG_DIR and TMPDIR under ``scratch``: ros2
    launch writes logs even for --show-args and launch_ros leaves launch_params_* files
    in the temp folder."""
    scratch = str(scratch)
    out = dict(env)
    for key, sub in (('ROS_HOME', 'ros_home'), ('ROS_LOG_DIR', 'ros_home/log'), ('TMPDIR', 'tmp')):
        path = os.path.join(scratch, sub)
        os.makedirs(path, exist_ok=True)
        out[key] = path
    return out


def run_tool(cmd, env, log_path, timeout_s, interrupt_when=None, cwd=None):
    """Run a real ROS tool (``ros2 launch``, ``launch_test``) as a shell runs a foreground
    job: in its own process group (the processes it starts stay in it), the output into
    ``log_path``.

    ``interrupt_when``: a predicate on the output so far; once it holds, the group gets
    SIGINT, a terminal's Ctrl-C (the tool and every process it started get it; launch
    then passes it on to each). At ``timeout_s`` the group gets SIGINT, then SIGKILL 10 s
    later (no node outlives the test), and an AssertionError with the output's tail.

    Returns
    -------
    (int, str)
        The tool's exit code and its whole output.
    """
    def output():
        with open(log_path, 'rb') as fh:
            return fh.read().decode(errors='replace')
    with open(log_path, 'wb') as fh:
        proc = subprocess.Popen(cmd, env=env, stdout=fh, stderr=subprocess.STDOUT, cwd=cwd,
                                start_new_session=True)
    deadline = time.monotonic() + timeout_s
    interrupted = interrupt_when is None
    try:
        while proc.poll() is None and time.monotonic() < deadline:
            if not interrupted and interrupt_when(output()):
                os.killpg(proc.pid, signal.SIGINT)
                interrupted = True
            time.sleep(0.05)
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                pass
            raise AssertionError(f'{" ".join(map(str, cmd))}: not ended within '
                                 f'{timeout_s:g} s\n{output()[-4000:]}')
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)   # whatever of the group is left
        except ProcessLookupError:
            pass
        proc.wait()
    return proc.returncode, output()


def died(out):
    """Exit codes of the processes ``ros2 launch`` reported as died in ``out``."""
    return [int(c) for c in re.findall(r'process has died \[pid \d+, exit code (-?\d+)', out)]


def paper_test_description(**launch_arguments):
    """A launch_testing description: paper.launch.yaml of the installed skintrace_bringup
    with ``launch_arguments`` (strings, as on the command line), then ReadyToTest."""
    from ament_index_python.packages import get_package_share_directory
    import launch
    from launch.actions import IncludeLaunchDescription
    from launch.launch_description_sources import AnyLaunchDescriptionSource
    import launch_testing.actions
    paper = os.path.join(get_package_share_directory('skintrace_bringup'), 'launch',
                         'paper.launch.yaml')
    return launch.LaunchDescription([
        IncludeLaunchDescription(AnyLaunchDescriptionSource(paper),
                                 launch_arguments=launch_arguments.items()),
        launch_testing.actions.ReadyToTest(),
    ])
