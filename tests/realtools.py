"""The real ROS 2 tools (ros2 launch, launch_test, ros2 param/topic/node) for the tests
that run them: where they are (an apt Jazzy, or `make test UPSTREAM_ROS=DIR`, which puts
them on PATH), and a scratch environment for them."""

import importlib.util
import os
import shutil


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
