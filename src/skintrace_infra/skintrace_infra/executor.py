"""A lean single-threaded executor for the sample loop's nodes.

rclpy's :class:`~rclpy.executors.SingleThreadedExecutor` (Jazzy, rclpy 7.1)
rebuilds its wait set from every node's entity lists before each wait, wraps
every callback in a :class:`~rclpy.task.Task` coroutine and re-triggers its own
guard condition twice per callback, so the wait after a callback returns at
once and the wait set is rebuilt again for nothing. A node with parameter
services (seven services and a dozen QoS event handlers besides its two
topics) spends most of a lockstep sample in that bookkeeping.

:class:`SampleExecutor` keeps the same contract for what skintrace nodes use
(subscriptions, timers on any clock, services, clients, guard conditions,
waitables such as QoS event handlers, futures and tasks) and does less per
callback:

- the entity lists and a pointer -> entity map are cached and rebuilt only
  when rclpy says something changed: every ``create_*``/``destroy_*`` of a
  node, ``add_node``/``remove_node`` and context shutdown call
  :meth:`wake`, which marks the cache stale;
- a callback is called directly (a coroutine callback is driven to its end;
  one that suspends becomes a task, run when it is woken);
- every ready entity of one wait is served before the next wait.

- the QoS event handlers (rclpy gives every publisher and subscription two,
  for an incompatible QoS or type: half the entities of a node, and what a
  lockstep sample waits on most often for nothing) are in the wait set at
  least every :data:`EVENT_PERIOD_S`, not in every wait: a wait without them
  lasts at most until they are due, so an event is served at most that much
  later (it stays pending in the middleware until taken). Matched events (a
  peer matched or gone: what a node asks for with ``event_callbacks=...(matched=)``,
  the controller's link state) are in every wait, like any other waitable.

Callback groups are not consulted: one thread runs one callback at a time,
which is what a mutually exclusive group guarantees anyway.

Set ``SKINTRACE_EXECUTOR=single_threaded`` to run the nodes with rclpy's
executor instead (the benchmark compares both in one run).
"""

import os
import time

from rclpy.event_handler import EventHandler, QoSPublisherEventType, QoSSubscriptionEventType
from rclpy.exceptions import InvalidHandle
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.subscription import Subscription
from rclpy.task import Task
from rclpy.timer import Timer

EXECUTORS = ('sample', 'single_threaded')

#: Longest time between two waits that include the QoS event handlers [s].
EVENT_PERIOD_S = 0.05
_KINDS = ('timer', 'subscription', 'service', 'client', 'guard_condition')
#: QoS event types served in every wait (not every EVENT_PERIOD_S): a node asked for them
_PROMPT_EVENTS = (QoSSubscriptionEventType.RCL_SUBSCRIPTION_MATCHED,
                  QoSPublisherEventType.RCL_PUBLISHER_MATCHED)


def _periodic_event(w):
    """A QoS event handler of the kinds rclpy adds to every endpoint (incompatible QoS
    or type: a log line), waited on only every EVENT_PERIOD_S."""
    return type(w) is EventHandler and not any(w.event_type == e for e in _PROMPT_EVENTS)


def make_executor(kind=None, context=None):
    """The executor for a skintrace node.

    Parameters
    ----------
    kind : {'sample', 'single_threaded'} or None
        None reads ``SKINTRACE_EXECUTOR`` (default 'sample').
    context : rclpy.context.Context or None

    Raises
    ------
    ValueError
        For an unknown kind.
    """
    kind = kind or os.environ.get('SKINTRACE_EXECUTOR', 'sample') or 'sample'
    if kind == 'sample':
        return SampleExecutor(context=context)
    if kind == 'single_threaded':
        return SingleThreadedExecutor(context=context)
    raise ValueError(f'SKINTRACE_EXECUTOR must be one of {EXECUTORS}, got {kind!r}')


def _timeout_ns(timeout_sec):
    timeout = getattr(timeout_sec, 'timeout', timeout_sec)   # TimeoutObject or number
    if timeout is None or timeout < 0:
        return -1
    return int(timeout * 1e9)


class _Cache:
    """Entities of all nodes at one moment, and a wait set sized for them."""

    def __init__(self, executor):
        self.subs, self.timers, self.services, self.clients = [], [], [], []
        self.guards, self.waitables = [], []
        for node in executor.get_nodes():
            self.subs.extend(node.subscriptions)
            self.timers.extend(node.timers)
            self.services.extend(node.services)
            self.clients.extend(node.clients)
            self.guards.extend(node.guards)
            self.waitables.extend(node.waitables)
        own = [g for g in (executor._guard, executor._sigint_gc) if g is not None]
        self.own_guards = own
        n_events = 0
        extra = dict(subs=0, guards=0, timers=0, clients=0, services=0)
        for w in self.waitables:
            n = w.get_num_entities()
            n_events += n.num_events
            extra['subs'] += n.num_subscriptions
            extra['guards'] += n.num_guard_conditions
            extra['timers'] += n.num_timers
            extra['clients'] += n.num_clients
            extra['services'] += n.num_services
        self.wait_set = _rclpy.WaitSet(
            len(self.subs) + extra['subs'], len(self.guards) + len(own) + extra['guards'],
            len(self.timers) + extra['timers'], len(self.clients) + extra['clients'],
            len(self.services) + extra['services'], n_events, executor._context.handle)
        # QoS event handlers apart: in the wait set every EVENT_PERIOD_S (see the module
        # docstring); every other waitable is in every wait
        self.events = [w for w in self.waitables if _periodic_event(w)]
        self.others = [w for w in self.waitables if not _periodic_event(w)]
        self.by_pointer = {}
        for kind, items in (('subscription', self.subs), ('timer', self.timers),
                            ('service', self.services), ('client', self.clients),
                            ('guard_condition', self.guards)):
            table = {}
            for e in items:
                try:
                    table[e.handle.pointer] = e
                except InvalidHandle:
                    pass
            self.by_pointer[kind] = table

    def fill(self, events=True):
        """Add every entity to the wait set (the QoS event handlers only if ``events``)."""
        ws = self.wait_set
        ws.clear_entities()
        for e in self.subs:
            ws.add_subscription(e.handle)
        for e in self.clients:
            ws.add_client(e.handle)
        for e in self.services:
            ws.add_service(e.handle)
        for e in self.timers:
            ws.add_timer(e.handle)
        for e in self.guards:
            ws.add_guard_condition(e.handle)
        for g in self.own_guards:
            ws.add_guard_condition(g.handle)
        for w in (self.waitables if events else self.others):
            w.add_to_wait_set(ws)


class SampleExecutor(Executor):
    """Single-threaded executor with a cached wait set (see the module docstring).

    Parameters
    ----------
    context : rclpy.context.Context or None
        The default context when None.
    """

    def __init__(self, *, context=None, take_all=False, event_period_s=None):
        super().__init__(context=context)
        #: longest time between two waits that include the QoS event handlers [s]
        self.event_period_ns = int((EVENT_PERIOD_S if event_period_s is None
                                    else float(event_period_s)) * 1e9)
        self._cache = None
        self._events_due_ns = 0   # monotonic time the event handlers are next due [ns]
        #: True: a ready subscription is served until its queue is empty (every
        #: message that has arrived, in order), not one message per wait; for a
        #: reader that is spun at its own pace rather than woken per message.
        self.take_all = take_all

    # rclpy calls wake() whenever a node gains or loses an entity, a node is added
    # or removed, or the context shuts down: the cached entity lists are stale then
    def wake(self):
        self._cache = None
        super().wake()

    def shutdown(self, timeout_sec=None):
        ok = super().shutdown(timeout_sec)
        self._cache = None   # drops the wait set (it holds the context)
        return ok

    def spin_once(self, timeout_sec=None):
        """Wait (at most ``timeout_sec`` seconds; None: no limit) and run every
        callback that is ready."""
        self._spin_once(_timeout_ns(timeout_sec))

    def spin_once_until_future_complete(self, future, timeout_sec=None):
        # Executor.spin_until_future_complete has made the future wake this executor
        if not future.done():
            self._spin_once(_timeout_ns(timeout_sec))

    # --- internals -----------------------------------------------------------------
    def _run_tasks(self):
        """Tasks from create_task and from futures' done callbacks (rarely any)."""
        with self._tasks_lock:
            if not self._tasks:
                return
            tasks, self._tasks = self._tasks, []
        waiting = []
        for entry in tasks:
            task = entry[0]
            if not task.done() and not task.executing():
                task()
            if not task.done():
                waiting.append(entry)
        if waiting:
            with self._tasks_lock:
                self._tasks[:0] = waiting

    def _call(self, callback, *args):
        result = callback(*args)
        if hasattr(result, 'send'):   # a coroutine callback: drive it to its end
            try:
                result.send(None)
            except StopIteration as stop:
                return stop.value
            task = Task(result, executor=self)   # it suspended: a task from now on
            with self._tasks_lock:
                self._tasks.append((task, None, None))
            return None
        return result

    def _spin_once(self, timeout_ns):
        if self._is_shutdown:
            return
        self._run_tasks()
        cache = self._cache
        if cache is None:
            cache = self._cache = _Cache(self)
        ws = cache.wait_set
        deadline_ns = None if timeout_ns < 0 else time.monotonic_ns() + timeout_ns
        while True:
            now_ns = time.monotonic_ns()
            wait_ns = -1 if deadline_ns is None else max(0, deadline_ns - now_ns)
            events = not cache.events or now_ns >= self._events_due_ns
            capped = False
            if events:
                self._events_due_ns = now_ns + self.event_period_ns
            else:   # wait no longer than until the event handlers are due
                left = self._events_due_ns - now_ns
                if wait_ns < 0 or left < wait_ns:
                    wait_ns, capped = left, True
            try:
                cache.fill(events)
            except InvalidHandle:
                self._cache = None   # an entity went away since the cache was built
                return
            ws.wait(wait_ns)
            if self._is_shutdown:
                return
            if not self._context.ok():
                raise ExternalShutdownException()
            ready_waitables = [w for w in (cache.waitables if events else cache.others)
                               if w.is_ready(ws)]
            if not capped or ready_waitables or any(
                    ws.get_ready_entities(k) for k in _KINDS):
                break
            # the wait ended only because the event handlers are due: wait on, with them,
            # for what is left of the caller's timeout
        timers = ws.get_ready_entities('timer')
        subs = ws.get_ready_entities('subscription')
        services = ws.get_ready_entities('service')
        clients = ws.get_ready_entities('client')
        guards = ws.get_ready_entities('guard_condition')
        table = cache.by_pointer
        for w in ready_waitables:
            data = w.take_data()
            self._call(w.execute, data)
        for p in timers:
            self._serve_timer(table['timer'].get(p))
        for p in subs:
            self._serve_subscription(table['subscription'].get(p))
        for p in services:
            self._serve_service(table['service'].get(p))
        for p in clients:
            self._serve_client(table['client'].get(p))
        for p in guards:
            gc = table['guard_condition'].get(p)
            if gc is not None and gc.callback is not None:
                self._call(gc.callback)
        self._run_tasks()

    def _serve_timer(self, tmr: Timer):
        if tmr is None:
            return
        try:
            with tmr.handle:
                if not tmr.handle.is_timer_ready():   # a cancelled timer can show ready
                    return
                tmr.handle.call_timer()
        except InvalidHandle:
            return
        self._call(tmr.callback)

    def _serve_subscription(self, sub: Subscription):
        if sub is None:
            return
        while True:
            try:
                with sub.handle:
                    taken = sub.handle.take_message(sub.msg_type, sub.raw)
            except InvalidHandle:
                return
            if taken is None:
                return
            if sub._callback_type is Subscription.CallbackType.MessageOnly:
                self._call(sub.callback, taken[0])
            else:
                self._call(sub.callback, *taken)
            if not self.take_all:
                return

    def _serve_service(self, srv):
        if srv is None:
            return
        try:
            with srv.handle:
                request, header = srv.handle.service_take_request(srv.srv_type.Request)
        except InvalidHandle:
            return
        if header is None:
            return
        response = self._call(srv.callback, request, srv.srv_type.Response())
        try:
            srv.send_response(response, header)
        except InvalidHandle:
            pass

    def _serve_client(self, client):
        if client is None:
            return
        try:
            with client.handle:
                header, response = client.handle.take_response(client.srv_type.Response)
        except InvalidHandle:
            return
        if header is None:
            return
        try:
            future = client.get_pending_request(header.request_id.sequence_number)
        except KeyError:
            return   # cancelled
        future._set_executor(self)
        future.set_result(response)
