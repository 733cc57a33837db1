"""scripts/env.sh's cached workspace overlay gives the environment colcon's own
install/setup.bash gives (the oracle: the same env.sh with SKINTRACE_NO_ENV_CACHE=1),
plus the library folders the ROS wheels' start-up hook would add (the oracle: that
hook's own function), so a venv Python starts once and still imports rclpy and the
project's interfaces. Pure shell and one Python start each: no ROS graph."""

import os
import subprocess

import pytest

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), '..'))
ENV_SH = os.path.join(TOP, 'scripts', 'env.sh')
BUILT = os.path.exists(os.path.join(TOP, 'install', '.skintrace-build')) and \
    os.path.exists(os.path.join(TOP, '.venv', '.skintrace-bootstrap'))
pytestmark = pytest.mark.skipif(
    not BUILT or os.path.exists('/opt/ros/jazzy/setup.bash'),
    reason='needs a built checkout with ROS from the PyPI wheels (the cache is not used '
           'with ROS from apt)')

#: Variables that differ on purpose: the cache adds the wheels' folders at once.
REEXEC = ('LD_LIBRARY_PATH', '_ROS_WHEELS_BOOTSTRAP_COMPLETE')


def sourced_env(extra=None, then=''):
    """The environment after ``source scripts/env.sh`` in an empty environment."""
    env = {'HOME': os.environ.get('HOME', '/'), 'PATH': '/usr/local/bin:/usr/bin:/bin'}
    env.update(extra or {})
    out = subprocess.run(['bash', '-c', f'set -e; source {ENV_SH}; {then} env -0'], env=env,
                         capture_output=True, text=True, timeout=60, check=True).stdout
    return dict(kv.split('=', 1) for kv in out.split('\0') if '=' in kv)


def test_cached_overlay_is_what_colcon_sets():
    cached = sourced_env()
    colcon = sourced_env({'SKINTRACE_NO_ENV_CACHE': '1'})
    assert os.path.exists(os.path.join(TOP, 'install', '.skintrace-env.bash'))
    for key in sorted(set(cached) | set(colcon)):
        if key in REEXEC or key == 'SKINTRACE_NO_ENV_CACHE':
            continue
        assert cached.get(key) == colcon.get(key), key
    # colcon's library folders first, in its order (it leaves an empty entry at the end)
    ours = [p for p in colcon.get('LD_LIBRARY_PATH', '').split(':') if p]
    assert set(ours) <= set(cached['LD_LIBRARY_PATH'].split(':'))


def test_sourcing_twice_changes_nothing_more_than_colcon_does():
    twice_cached = sourced_env(then=f'source {ENV_SH};')
    twice_colcon = sourced_env({'SKINTRACE_NO_ENV_CACHE': '1'}, then=f'source {ENV_SH};')
    for key in ('AMENT_PREFIX_PATH', 'PYTHONPATH', 'CMAKE_PREFIX_PATH', 'COLCON_PREFIX_PATH'):
        assert twice_cached.get(key) == twice_colcon.get(key), key


def test_one_interpreter_start_with_the_wheels_libraries():
    env = sourced_env()
    if env.get('_ROS_WHEELS_BOOTSTRAP_COMPLETE') != '1':
        pytest.skip('this venv has no ros_wheels_bootstrapper start-up hook')
    # -X importtime prints the import of `encodings` once per interpreter start: twice when
    # the hook re-executes the interpreter (execve keeps the pid, so the pid cannot say)
    starts = {}
    for name, extra in (('cached', ''), ('colcon', 'export SKINTRACE_NO_ENV_CACHE=1;')):
        res = subprocess.run(
            ['bash', '-c', f'{extra} source {ENV_SH}; '
                           'exec python -X importtime -c "import rclpy, skintrace_msgs.msg"'],
            env={'HOME': env['HOME'], 'PATH': '/usr/local/bin:/usr/bin:/bin'},
            capture_output=True, text=True, timeout=60, check=True)
        starts[name] = sum(1 for line in res.stderr.splitlines()
                           if line.rstrip().endswith('| encodings'))
    assert starts == {'cached': 1, 'colcon': 2}, starts
    hook = subprocess.run(
        [os.path.join(TOP, '.venv', 'bin', 'python'), '-c',
         'import ros_wheels_bootstrapper as b; print(b.get_ros_paths())'],
        env={'HOME': env['HOME'], 'PATH': '/usr/bin:/bin', 'LD_LIBRARY_PATH': '',
             '_ROS_WHEELS_BOOTSTRAP_COMPLETE': '1'},
        capture_output=True, text=True, timeout=60, check=True).stdout.strip()
    have = set(env['LD_LIBRARY_PATH'].split(':'))
    assert {p for p in hook.split(':') if p} <= have


def test_subshells_of_one_shell_write_the_cache_together_without_a_word():
    """``( source scripts/env.sh; ... ) &`` several times from one shell: the subshells
    share ``$$``; each writes the cache through its own temporary file and says nothing."""
    cache = os.path.join(TOP, 'install', '.skintrace-env.bash')
    script = (f'for i in 1 2 3 4 5 6; do ( rm -f {cache}; source {ENV_SH}; '
              '[ -n "$AMENT_PREFIX_PATH" ] || echo "no overlay" >&2 ) & done; wait')
    for _ in range(3):
        res = subprocess.run(['bash', '-c', script],
                             env={'HOME': os.environ.get('HOME', '/'),
                                  'PATH': '/usr/local/bin:/usr/bin:/bin'},
                             capture_output=True, text=True, timeout=120)
        assert res.returncode == 0 and res.stderr == '', res.stderr
    # a temporary file whose writer still runs is another ./skintrace's, in flight (the
    # suite's other workers source env.sh all the time, and this test keeps removing the
    # cache they then rewrite); one whose writer has exited is a leftover
    leftovers = [n for n in os.listdir(os.path.join(TOP, 'install'))
                 if n.startswith('.skintrace-env.bash.')
                 and not os.path.exists(f'/proc/{n.rsplit(".", 1)[1]}')]
    assert leftovers == []
    sourced_env()   # the cache is there again for what runs next
