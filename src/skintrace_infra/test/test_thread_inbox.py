"""ThreadInbox: a post from another thread runs on the draining thread, its answer or its
error through the future; a post while the wake-up is gone fails at once."""

import threading

import pytest

from skintrace_infra.thread_inbox import ThreadInbox


class _Node:
    """What ThreadInbox.attach needs of a node: a guard condition whose trigger is noted."""

    def __init__(self):
        self.triggered = threading.Event()
        self.callback = None

    def create_guard_condition(self, callback):
        self.callback = callback
        node = self

        class _Guard:
            def trigger(self):
                node.triggered.set()
        return _Guard()


def test_a_post_from_another_thread_runs_on_the_draining_thread():
    node = _Node()
    inbox = ThreadInbox('bridge').attach(node)
    ran_on = []

    def answer(future, x):
        ran_on.append(threading.get_ident())
        future.set_result(x * 2)

    futures = []
    t = threading.Thread(target=lambda: futures.append(inbox.post(answer, 21)))
    t.start()
    t.join()
    assert node.triggered.is_set() and not futures[0].done()
    node.callback()                      # the executor runs the guard condition's callback
    assert futures[0].result(timeout=1.0) == 42
    assert ran_on == [threading.get_ident()]


def test_an_error_is_the_futures_and_the_rest_still_run():
    inbox = ThreadInbox('gateway').attach(_Node())

    def fail(future):
        raise ValueError('no such parameter')

    bad = inbox.post(fail)
    good = inbox.post(lambda f: f.set_result('ok'))
    inbox.drain()
    with pytest.raises(ValueError, match='no such parameter'):
        bad.result(timeout=1.0)
    assert good.result(timeout=1.0) == 'ok'


def test_a_post_while_stopping_fails_at_once():
    class _Gone:
        def create_guard_condition(self, callback):
            class _G:
                def trigger(self):
                    raise RuntimeError('context is shut down')
            return _G()

    f = ThreadInbox('gateway').attach(_Gone()).post(lambda fut: fut.set_result(1))
    with pytest.raises(RuntimeError, match='gateway is stopping'):
        f.result(timeout=1.0)
