"""Requests from another thread, run on a node's executor thread.

A server running in a thread of its own (the Foxglove WebSocket server, the OPC UA
server) must not call rclpy from that thread: it posts a function instead, and the
node's executor runs it when a guard condition wakes it. The answer comes back
through a :class:`concurrent.futures.Future`.
"""

import concurrent.futures
import queue


class ThreadInbox:
    """Functions posted from any thread, run by :meth:`drain` on the executor thread.

    Parameters
    ----------
    who : str
        What the inbox belongs to, for the error of a post made while it stops
        (e.g. ``'bridge'``, ``'gateway'``).
    """

    def __init__(self, who):
        self.who = who
        self._queue = queue.SimpleQueue()
        self._wake = None

    def attach(self, node):
        """Create the guard condition on ``node`` whose trigger runs :meth:`drain`."""
        self._wake = node.create_guard_condition(self.drain)
        return self

    def post(self, fn, *args):
        """Run ``fn(future, *args)`` on the executor thread; returns ``future``, which
        ``fn`` completes (an exception it raises is set on the future)."""
        future = concurrent.futures.Future()
        self._queue.put((fn, args, future))
        try:
            self._wake.trigger()
        except Exception as exc:  # noqa: BLE001 - shutting down
            future.set_exception(RuntimeError(f'{self.who} is stopping ({exc})'))
        return future

    def drain(self):
        """Run every posted function (on the executor thread)."""
        while True:
            try:
                fn, args, future = self._queue.get_nowait()
            except queue.Empty:
                return
            try:
                fn(future, *args)
            except Exception as exc:  # noqa: BLE001 - reported to the caller
                if not future.done():
                    future.set_exception(exc)
