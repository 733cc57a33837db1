"""A Foxglove WebSocket server (protocol v1) on the ``websockets`` package.

Why not foxglove-sdk's server: its handshake accepts only the subprotocol
``foxglove.sdk.v1`` and answers 400 to ``foxglove.websocket.v1``, the one
Lichtblick and Foxglove's own ``@foxglove/ws-protocol`` client offer, and it
has no option to accept another. This server accepts both (the wire format is
the same for everything served here) and speaks the capabilities skintrace
uses: ``parameters``, ``parametersSubscribe``, ``time`` and ``services``.

It knows nothing of ROS. It runs an asyncio loop in a thread of its own; the
owner (the ``foxglove_bridge`` node) calls the thread-safe methods
(:meth:`FoxgloveServer.add_channel`, :meth:`~FoxgloveServer.publish`,
:meth:`~FoxgloveServer.broadcast_time`, ...) from its executor thread, and
answers client requests through a *backend* object whose methods return a
:class:`concurrent.futures.Future` (or a plain value)::

    backend.get_parameters(names)   -> (entries, errors)   # names [] = all
    backend.set_parameters(entries) -> (entries, errors)   # values after the set
    backend.call_service(name, encoding, payload) -> bytes # raises on failure

``entries`` are ``parameterValues`` entries (see
:func:`.protocol.to_foxglove_parameter`), ``errors`` one-line reasons, sent to
the requesting client as warning status messages.

Each connection has a bounded queue: data frames (messages, time) are dropped
oldest-first when a client is slower than the data (counted, one status
message), control messages never are. :meth:`FoxgloveServer.stop` closes every
connection with a close frame, code 1000, within its deadline.
"""

import asyncio
import collections
import concurrent.futures
import threading
import time

from . import protocol as fp

try:
    from websockets.asyncio.server import serve
    from websockets.exceptions import ConnectionClosed
except ImportError:   # pragma: no cover - reported by the node in one line
    serve = None
    ConnectionClosed = Exception

CAPABILITIES = ('parameters', 'parametersSubscribe', 'time', 'services')


class _Connection:
    """One client: its subscriptions and its outgoing queue."""

    def __init__(self, ws, data_limit):
        self.ws = ws
        self.subscriptions = {}        # subscription id -> channel id
        self.by_channel = {}           # channel id -> subscription id
        self.param_names = set()
        self.all_params = False
        self.control = collections.deque()
        self.data = collections.deque()
        self.data_limit = data_limit
        self.dropped = 0
        self.wake = asyncio.Event()

    def push_control(self, frame):
        self.control.append(frame)
        self.wake.set()

    def push_data(self, frame):
        if len(self.data) >= self.data_limit:
            self.data.popleft()
            self.dropped += 1
            if self.dropped == 1:
                self.control.append(fp.dumps(fp.status(
                    fp.STATUS_WARNING, 'client too slow: oldest messages are being dropped',
                    'dropping')))
        self.data.append(frame)
        self.wake.set()

    def wants_parameter(self, name):
        return self.all_params or name in self.param_names


class FoxgloveServer:
    """See the module docstring.

    Parameters
    ----------
    name : str
        Server name shown by the client.
    host : str
        Bind address (loopback by default in the node).
    port : int
        TCP port; 0 picks a free one (read :attr:`port` after :meth:`start`).
    backend : object or None
        Answers parameter and service requests (see the module docstring);
        None: those capabilities are not advertised.
    metadata : dict, optional
        ``serverInfo.metadata`` (``ROS_DISTRO`` makes Lichtblick load the ROS 2
        common types).
    queue_limit : int
        Data frames kept per client before the oldest is dropped.
    request_timeout_s : float
        Deadline of one backend request [s].
    log : callable(str), optional
        Where warnings go.
    """

    def __init__(self, name, host='127.0.0.1', port=8765, backend=None, metadata=None,
                 queue_limit=1024, request_timeout_s=5.0, log=None):
        if serve is None:
            raise ImportError('the websockets package is not installed; pip install websockets')
        self.name = name
        self.host = host
        self.requested_port = int(port)
        self.port = None
        self.backend = backend
        self.metadata = dict(metadata or {})
        self.queue_limit = int(queue_limit)
        self.request_timeout_s = float(request_timeout_s)
        self.log = log or (lambda text: None)
        self.capabilities = (['time'] if backend is None else list(CAPABILITIES))
        self.session_id = str(time.time_ns())
        self._loop = None
        self._thread = None
        self._server = None
        self._conns = set()
        self._channels = {}            # id -> advertise entry
        self._services = {}            # id -> advertiseServices entry
        self._next_channel = 1
        self._next_service = 1
        self._ids_lock = threading.Lock()
        self._last_time_ns = None
        self._tasks = set()

    # --- life cycle -----------------------------------------------------------------
    def start(self, timeout_s=10.0):
        """Bind and serve in a background thread; returns the port. OSError if it cannot bind."""
        ready = concurrent.futures.Future()
        self._thread = threading.Thread(target=self._run, args=(ready,), name='foxglove_ws',
                                        daemon=True)
        self._thread.start()
        self.port = ready.result(timeout=timeout_s)
        return self.port

    def _run(self, ready):
        loop = asyncio.new_event_loop()
        self._loop = loop
        asyncio.set_event_loop(loop)
        async def open_server():
            return await serve(
                self._handler, self.host, self.requested_port, subprotocols=list(fp.SUBPROTOCOLS),
                compression=None, close_timeout=1.0, ping_interval=20, ping_timeout=20,
                max_size=2 ** 22)

        try:
            self._server = loop.run_until_complete(open_server())
        except BaseException as exc:  # noqa: BLE001 - handed to start()
            ready.set_exception(exc)
            loop.close()
            return
        ready.set_result(self._server.sockets[0].getsockname()[1])
        try:
            loop.run_forever()
        finally:
            loop.close()

    def stop(self, timeout_s=1.5):
        """Close every connection (close frame, 1000) and stop the thread within ``timeout_s``.

        Returns True when everything stopped in time.
        """
        loop, thread = self._loop, self._thread
        if loop is None or thread is None or not thread.is_alive():
            return True
        deadline = time.monotonic() + timeout_s

        async def shutdown():
            self._server.close(close_connections=True, code=fp.CLOSE_NORMAL,
                               reason='skintrace foxglove_bridge stopped')
            try:
                await asyncio.wait_for(self._server.wait_closed(),
                                       max(0.1, deadline - time.monotonic() - 0.2))
            except (asyncio.TimeoutError, TimeoutError):
                pass
            for task in list(self._tasks):
                task.cancel()

        try:
            fut = asyncio.run_coroutine_threadsafe(shutdown(), loop)
            fut.result(timeout=max(0.1, deadline - time.monotonic()))
        except (concurrent.futures.TimeoutError, RuntimeError):
            pass
        try:
            loop.call_soon_threadsafe(loop.stop)
        except RuntimeError:
            pass   # the loop is already closed
        thread.join(max(0.0, deadline - time.monotonic()) + 0.05)
        return not thread.is_alive()

    # --- thread-safe API ------------------------------------------------------------
    def _call(self, fn, *args):
        loop = self._loop
        if loop is None or loop.is_closed():
            return
        try:
            loop.call_soon_threadsafe(fn, *args)
        except RuntimeError:
            pass   # loop closed meanwhile (shutting down)

    def add_channel(self, topic, encoding, schema_name, schema, schema_encoding=None):
        """Advertise a channel to every client (now and later ones); returns its id."""
        with self._ids_lock:
            cid = self._next_channel
            self._next_channel += 1
        entry = fp.channel(cid, topic, encoding, schema_name, schema, schema_encoding)
        self._call(self._add_channel, entry)
        return cid

    def remove_channel(self, channel_id):
        self._call(self._remove_channel, int(channel_id))

    def publish(self, channel_id, log_time_ns, payload):
        """Send one message to the clients subscribed to ``channel_id``."""
        self._call(self._publish, channel_id, log_time_ns, payload)

    def broadcast_time(self, timestamp_ns):
        """The ``time`` capability: the server's (sim) time to every client."""
        self._call(self._broadcast_time, int(timestamp_ns))

    def publish_parameter_values(self, entries):
        """Push parameter updates to the clients subscribed to those names."""
        self._call(self._publish_parameters, list(entries))

    def add_service(self, name, service_type, request, response, encoding='cdr',
                    schema_encoding='ros2msg'):
        """Advertise a service (``request``/``response``: (schemaName, schema)); returns its id."""
        with self._ids_lock:
            sid = self._next_service
            self._next_service += 1
        entry = fp.service(sid, name, service_type, request, response, encoding, schema_encoding)
        self._call(self._add_service, entry)
        return sid

    # --- loop-thread side -----------------------------------------------------------
    def _broadcast_control(self, text):
        for conn in self._conns:
            conn.push_control(text)

    def _add_channel(self, entry):
        self._channels[entry['id']] = entry
        self._broadcast_control(fp.dumps(fp.advertise([entry])))

    def _remove_channel(self, cid):
        if self._channels.pop(cid, None) is None:
            return
        for conn in self._conns:
            sub = conn.by_channel.pop(cid, None)
            if sub is not None:
                conn.subscriptions.pop(sub, None)
        self._broadcast_control(fp.dumps(fp.unadvertise([cid])))

    def _add_service(self, entry):
        self._services[entry['id']] = entry
        self._broadcast_control(fp.dumps(fp.advertise_services([entry])))

    def _publish(self, cid, log_time_ns, payload):
        for conn in self._conns:
            sub = conn.by_channel.get(cid)
            if sub is not None:
                conn.push_data(fp.message_data(sub, log_time_ns, payload))

    def _broadcast_time(self, ns):
        self._last_time_ns = ns
        frame = fp.time_frame(ns)
        for conn in self._conns:
            conn.push_data(frame)

    def _publish_parameters(self, entries):
        for conn in self._conns:
            mine = [e for e in entries if conn.wants_parameter(e['name'])]
            if mine:
                conn.push_control(fp.dumps(fp.parameter_values(mine)))

    def _spawn(self, coro):
        task = asyncio.get_running_loop().create_task(coro)
        self._tasks.add(task)
        task.add_done_callback(self._tasks.discard)
        return task

    async def _handler(self, ws):
        conn = _Connection(ws, self.queue_limit)
        encodings = ['cdr'] if self.backend is not None else []
        conn.push_control(fp.dumps(fp.server_info(self.name, self.capabilities, encodings,
                                                  self.metadata, self.session_id)))
        conn.push_control(fp.dumps(fp.advertise(self._channels.values())))
        if self._services:
            conn.push_control(fp.dumps(fp.advertise_services(self._services.values())))
        if self._last_time_ns is not None:
            conn.push_data(fp.time_frame(self._last_time_ns))
        self._conns.add(conn)
        sender = self._spawn(self._sender(conn))
        try:
            async for message in ws:
                try:
                    if isinstance(message, str):
                        self._on_text(conn, fp.parse_client_text(message))
                    else:
                        self._on_binary(conn, message)
                except fp.ProtocolError as exc:
                    conn.push_control(fp.dumps(fp.status(fp.STATUS_ERROR, str(exc))))
        except ConnectionClosed:
            pass
        finally:
            self._conns.discard(conn)
            sender.cancel()

    async def _sender(self, conn):
        ws = conn.ws
        try:
            while True:
                await conn.wake.wait()
                conn.wake.clear()
                while conn.control or conn.data:
                    frame = conn.control.popleft() if conn.control else conn.data.popleft()
                    await ws.send(frame)
        except (ConnectionClosed, asyncio.CancelledError):
            pass

    # --- client messages ------------------------------------------------------------
    def _need(self, conn, capability, op):
        if capability not in self.capabilities:
            raise fp.ProtocolError(f'{op}: the server has no {capability} capability')

    def _on_text(self, conn, msg):
        op = msg['op']
        if op == 'subscribe':
            self._subscribe(conn, msg.get('subscriptions'))
        elif op == 'unsubscribe':
            for sub in _int_list(msg.get('subscriptionIds'), 'subscriptionIds'):
                cid = conn.subscriptions.pop(sub, None)
                if cid is not None:
                    conn.by_channel.pop(cid, None)
        elif op == 'getParameters':
            self._need(conn, 'parameters', op)
            names = _str_list(msg.get('parameterNames', []), 'parameterNames')
            self._spawn(self._get_parameters(conn, names, msg.get('id')))
        elif op == 'setParameters':
            self._need(conn, 'parameters', op)
            entries = msg.get('parameters')
            if not isinstance(entries, list):
                raise fp.ProtocolError('setParameters: "parameters" must be a list')
            self._spawn(self._set_parameters(conn, entries, msg.get('id')))
        elif op == 'subscribeParameterUpdates':
            self._need(conn, 'parametersSubscribe', op)
            names = _str_list(msg.get('parameterNames', []), 'parameterNames')
            if names:
                conn.param_names.update(names)
            else:
                conn.all_params = True
        elif op == 'unsubscribeParameterUpdates':
            self._need(conn, 'parametersSubscribe', op)
            names = _str_list(msg.get('parameterNames', []), 'parameterNames')
            if names:
                conn.param_names.difference_update(names)
            else:
                conn.all_params = False
                conn.param_names.clear()
        else:
            raise fp.ProtocolError(f'unsupported operation {op!r} (capabilities: '
                                   f'{", ".join(self.capabilities)})')

    def _subscribe(self, conn, subs):
        if not isinstance(subs, list):
            raise fp.ProtocolError('subscribe: "subscriptions" must be a list')
        problems = []
        for sub in subs:
            sid = sub.get('id') if isinstance(sub, dict) else None
            cid = sub.get('channelId') if isinstance(sub, dict) else None
            if not isinstance(sid, int) or not isinstance(cid, int):
                problems.append(f'subscription {sub!r}: needs integer id and channelId')
            elif cid not in self._channels:
                problems.append(f'subscription {sid}: no channel {cid}')
            elif sid in conn.subscriptions:
                problems.append(f'subscription {sid}: id already in use')
            elif cid in conn.by_channel:
                problems.append(f'subscription {sid}: channel {cid} already subscribed '
                                f'(subscription {conn.by_channel[cid]})')
            else:
                conn.subscriptions[sid] = cid
                conn.by_channel[cid] = sid
        if problems:
            raise fp.ProtocolError('subscribe: ' + '; '.join(problems))

    def _on_binary(self, conn, data):
        if not data:
            raise fp.ProtocolError('empty binary message')
        if data[0] != fp.OP_SERVICE_CALL_REQUEST:
            raise fp.ProtocolError(f'unsupported binary opcode 0x{data[0]:02x} '
                                   '(the server has no clientPublish capability)')
        self._need(conn, 'services', 'service call')
        service_id, call_id, encoding, payload = fp.parse_service_call_request(data)
        self._spawn(self._call_service(conn, service_id, call_id, encoding, payload))

    async def _await(self, result):
        if isinstance(result, concurrent.futures.Future):
            result = asyncio.wrap_future(result)
        if asyncio.isfuture(result) or asyncio.iscoroutine(result):
            return await asyncio.wait_for(result, self.request_timeout_s)
        return result

    async def _get_parameters(self, conn, names, request_id):
        try:
            entries, errors = await self._await(self.backend.get_parameters(names))
        except Exception as exc:  # noqa: BLE001 - the reason goes to the client
            entries, errors = [], [f'getParameters failed: {_reason(exc)}']
        for text in errors:
            conn.push_control(fp.dumps(fp.status(fp.STATUS_WARNING, text)))
        conn.push_control(fp.dumps(fp.parameter_values(entries, request_id)))

    async def _set_parameters(self, conn, entries, request_id):
        try:
            after, errors = await self._await(self.backend.set_parameters(entries))
        except Exception as exc:  # noqa: BLE001
            after, errors = [], [f'setParameters failed: {_reason(exc)}']
        for text in errors:
            conn.push_control(fp.dumps(fp.status(fp.STATUS_WARNING, text)))
        conn.push_control(fp.dumps(fp.parameter_values(after, request_id)))

    async def _call_service(self, conn, service_id, call_id, encoding, payload):
        entry = self._services.get(service_id)
        if entry is None:
            conn.push_control(fp.dumps(fp.service_call_failure(
                service_id, call_id, f'no service with id {service_id}')))
            return
        if encoding != entry['request']['encoding']:
            conn.push_control(fp.dumps(fp.service_call_failure(
                service_id, call_id, f'{entry["name"]}: request encoding {encoding!r} not '
                f'supported (use {entry["request"]["encoding"]!r})')))
            return
        try:
            response = await self._await(self.backend.call_service(entry['name'], encoding,
                                                                   payload))
        except Exception as exc:  # noqa: BLE001
            conn.push_control(fp.dumps(fp.service_call_failure(
                service_id, call_id, f'{entry["name"]}: {_reason(exc)}')))
            return
        conn.push_control(fp.service_call_response(service_id, call_id, encoding, response))


def _reason(exc):
    if isinstance(exc, (asyncio.TimeoutError, TimeoutError, concurrent.futures.TimeoutError)):
        return 'no answer in time'
    return str(exc) or type(exc).__name__


def _int_list(value, what):
    if not isinstance(value, list) or not all(isinstance(v, int) for v in value):
        raise fp.ProtocolError(f'"{what}" must be a list of integers')
    return value


def _str_list(value, what):
    if value is None:
        return []
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise fp.ProtocolError(f'"{what}" must be a list of strings')
    return value
