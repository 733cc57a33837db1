"""skintrace_infra.entry: a stop signal during a node's imports ends it with exit
code 0 at once; after hold() it is kept and raised at release(); after release()
it is a KeyboardInterrupt. Each case in its own interpreter (signal handlers are
process-wide); the 'slow import' is a module that waits for a file to appear
(a deadline wait, no fixed sleep), created once the signal was sent."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

pytestmark = pytest.mark.skipif(os.name != 'posix', reason='POSIX signals')

HERE = os.path.dirname(os.path.abspath(__file__))
PKG = os.path.dirname(HERE)


def _run(tmp_path, body, sig=signal.SIGINT):
    """Start ``body`` in a child; once it has written 'ready', send ``sig`` and
    create the 'go' file; return (exit code, output)."""
    (tmp_path / 'slowmod.py').write_text(textwrap.dedent(f'''
        import os, sys, time
        open({str(tmp_path / 'ready')!r}, 'w').close()
        deadline = time.monotonic() + 20
        while not os.path.exists({str(tmp_path / 'go')!r}) and time.monotonic() < deadline:
            time.sleep(0.005)
        def main():
            print('main ran', flush=True)
            return 3
    '''))
    script = tmp_path / 'child.py'
    script.write_text(textwrap.dedent(body))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), PKG,
                                                       os.environ.get('PYTHONPATH', '')]))
    p = subprocess.Popen([sys.executable, str(script)], env=env, stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, text=True)
    deadline = time.monotonic() + 30
    while not (tmp_path / 'ready').exists():
        assert time.monotonic() < deadline and p.poll() is None, p.communicate()[0]
        time.sleep(0.005)
    p.send_signal(sig)
    (tmp_path / 'go').touch()
    out, _ = p.communicate(timeout=30)
    return p.returncode, out


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_a_signal_during_the_imports_exits_zero_at_once(tmp_path, sig):
    code, out = _run(tmp_path, '''
        import sys
        from skintrace_infra.entry import main
        sys.exit(main('slowmod'))
    ''', sig)
    assert code == 0, out
    assert 'main ran' not in out and 'Traceback' not in out, out


def test_without_a_signal_the_entry_returns_what_main_returns(tmp_path):
    (tmp_path / 'go').touch()   # the import does not wait
    code, out = _run(tmp_path, '''
        import signal, sys
        from skintrace_infra import entry
        sys.exit(entry.main('slowmod'))
    ''', 0)
    assert code == 3 and 'main ran' in out, out


def test_a_signal_while_held_is_raised_at_release_and_later_ones_raise(tmp_path):
    code, out = _run(tmp_path, '''
        import os, signal, sys
        from skintrace_infra import entry
        entry.defer()
        entry.hold()
        import slowmod             # the SIGINT comes while held: kept
        print('held on', flush=True)
        try:
            entry.release()
        except KeyboardInterrupt as exc:
            print('raised at release:', exc, flush=True)
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(1000):
                pass
        except KeyboardInterrupt:
            print('later SIGTERM raised', flush=True)
            sys.exit(0)
        sys.exit(5)
    ''')
    assert code == 0, out
    assert 'held on' in out and 'raised at release: signal 2' in out, out
    assert 'later SIGTERM raised' in out, out


def test_release_without_defer_changes_nothing():
    from skintrace_infra import entry
    before = signal.getsignal(signal.SIGINT)
    entry.hold()
    entry.release()
    assert signal.getsignal(signal.SIGINT) is before


def test_stop_requested_says_a_signal_came(tmp_path):
    code, out = _run(tmp_path, '''
        import sys
        from skintrace_infra import entry
        entry.defer()
        entry.hold()
        print('before', entry.stop_requested(), flush=True)
        import slowmod
        print('after', entry.stop_requested(), flush=True)
        sys.exit(0)
    ''')
    assert code == 0 and 'before False' in out and 'after True' in out, out


def test_a_node_stops_once_later_signals_are_kept(tmp_path):
    # under `ros2 launch` a Ctrl-C reaches a node twice (the terminal's SIGINT to the
    # whole process group, then launch's own): the second must not raise KeyboardInterrupt
    # in the teardown (it did, in destroy_node: exit -2 and a traceback for every node)
    code, out = _run(tmp_path, '''
        import os, signal, sys
        from skintrace_infra import entry
        entry.defer()
        entry.hold()
        entry.release()
        try:
            import slowmod             # the SIGINT comes while running: raised
        except KeyboardInterrupt as exc:
            print('first raised:', exc, flush=True)
            try:
                os.kill(os.getpid(), signal.SIGINT)    # launch's, during the teardown
                os.kill(os.getpid(), signal.SIGTERM)
                for _ in range(100000):
                    pass
            except KeyboardInterrupt as exc:
                print('second raised:', exc, flush=True)
                sys.exit(6)
            print('later signals kept', flush=True)
            sys.exit(0)
        sys.exit(5)
    ''')
    assert code == 0, out
    assert 'first raised: signal 2' in out and 'later signals kept' in out, out


def test_stopping_keeps_a_signal_after_the_node_ended_by_itself(tmp_path):
    # a node that ended by itself (the plant at duration_s) tears down after stopping():
    # the SIGINT launch sends the other processes then, or a Ctrl-C, is only kept
    code, out = _run(tmp_path, '''
        import sys
        from skintrace_infra import entry
        entry.defer()
        entry.hold()
        entry.release()
        entry.stopping()
        try:
            import slowmod             # the SIGINT comes in the teardown
        except KeyboardInterrupt:
            sys.exit(6)
        print('kept', entry.stop_requested(), flush=True)
        sys.exit(0)
    ''')
    assert code == 0 and 'kept True' in out, out
