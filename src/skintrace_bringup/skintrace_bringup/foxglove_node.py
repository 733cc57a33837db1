"""``foxglove_bridge``: watch and tune one circuit from Foxglove or Lichtblick.

A Foxglove WebSocket server (:mod:`.foxglove_ws.server`, on the ``websockets``
package) bound to ``host`` (loopback by default), accepting the subprotocols
``foxglove.websocket.v1`` (Lichtblick, ``@foxglove/ws-protocol``) and
``foxglove.sdk.v1`` (the current Foxglove app), with the capabilities:

- channels: every topic of ``topics`` (relative names resolve in the node's
  namespace, so the same node serves ``/circuit_<i>``) once it has a
  publisher, encoding ``cdr`` with its ``ros2msg`` schema generated from the
  installed interfaces (nested types included): the serialized message is
  passed through as DDS delivered it, so the ROS panels and message paths work,
  NaN stays NaN, and the schema text is the one the bags carry. The log time
  of a message is its header stamp (sim time), else the latest ``/clock``.
- ``time``: every ``/clock`` sample (rosgraph_msgs/Clock; ``/circuit_<i>/clock``
  when the runner remaps it) is sent as the server time, so the client's
  timeline and plots run on sim time.
- ``parameters`` / ``parametersSubscribe``: the parameters of every other node
  in the namespace, named ``<node>.<parameter>`` (``/ladrc_controller.setpoint_c``),
  read and set through the nodes' own parameter services. A rejected value
  keeps the old one: the node's reason reaches the client as a warning status
  and the reply carries the value in force. Changes made by anyone (``ros2
  param set``, ``./skintrace param set``, another viewer) come from
  ``/parameter_events`` and are pushed to the clients subscribed to them.
- ``services``: every service of ``services`` once it exists
  (``ladrc_controller/reset_trip``, skintrace_msgs/srv/ResetTrip), requests
  and responses in ``cdr``.

Threads: the ROS executor thread owns every rclpy entity; the server's asyncio
thread posts requests to it through a guard condition and gets the answers as
futures, so rclpy is never used from two threads. SIGINT: the server closes
every connection with a close frame (code 1000) and its thread stops within
``shutdown_timeout_s``.

``websockets`` missing: one line on stderr, exit 2 (the shared
:func:`skintrace_infra.node_main.run_node` shape).
"""

import concurrent.futures
import os
import time

from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterEvent, ParameterValue
from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import (DurabilityPolicy, QoSProfile, ReliabilityPolicy,
                       qos_profile_parameter_events)
from rclpy.serialization import deserialize_message, serialize_message

from skintrace_infra.thread_inbox import ThreadInbox
from skintrace_infra.node_main import run_node
from skintrace_infra.params import declare_all

from .bag.decode import message_class
from .foxglove_params import FOXGLOVE_BRIDGE
from .foxglove_ws import protocol as fp
from .foxglove_ws.schemas import SchemaNotFoundError, message_definition, service_definitions

#: First field types whose time sits in the first 8 bytes of the CDR body.
_STAMPED_FIRST = ('std_msgs/Header', 'builtin_interfaces/Time')
#: Types logged at the latest /clock instead of their stamp: a log record carries
#: the clock of the node that wrote it, wall time for nodes without sim time.
_CLOCK_TIMED = ('rcl_interfaces/msg/Log',)


def value_of(pv):
    """(type, value) of an rcl_interfaces/msg/ParameterValue."""
    field = fp.VALUE_FIELDS.get(pv.type)
    if field is None:
        return fp.NOT_SET, None
    value = getattr(pv, field)
    if pv.type in fp.ARRAY_TYPES:
        value = list(value)
    return pv.type, value


def parameter_value(ptype, value):
    """rcl_interfaces/msg/ParameterValue of (type, value)."""
    pv = ParameterValue(type=ptype)
    field = fp.VALUE_FIELDS.get(ptype)
    if field is not None:
        if ptype == fp.BYTE_ARRAY:
            value = [bytes([b]) for b in value]
        setattr(pv, field, value)
    return pv


class _Gather:
    """Answers of several service calls for one client request, with a deadline."""

    def __init__(self, future, deadline, finish):
        self.future = future
        self.deadline = deadline
        self.finish = finish          # called once with this object when all are in
        self.pending = 0
        self.entries = []
        self.errors = []
        self.waiting = set()          # who has not answered yet
        self.rejected = []            # (reason, full parameter name) of a set request
        self.done = False

    def start(self):
        self.pending += 1

    def end(self):
        self.pending -= 1
        if self.pending <= 0:
            self.complete()

    def complete(self):
        if self.done:
            return
        self.done = True
        try:
            self.finish(self)
        except Exception as exc:  # noqa: BLE001 - the reason goes to the client
            if not self.future.done():
                self.future.set_exception(exc)


class _ParamNode:
    def __init__(self, node, fqn):
        self.fqn = fqn
        self.list = node.create_client(ListParameters, f'{fqn}/list_parameters')
        self.get = node.create_client(GetParameters, f'{fqn}/get_parameters')
        self.set = node.create_client(SetParameters, f'{fqn}/set_parameters')
        self.values = {}              # name -> (type, value), from answers and events

    def ready(self):
        return self.get.service_is_ready()


class FoxgloveBridge(Node):
    """See the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('foxglove_bridge', **kwargs)
        v = declare_all(self, FOXGLOVE_BRIDGE)
        host, port, topics, services = v['host'], v['port'], v['topics'], v['services']
        self.discovery_period_s = v['discovery_period_s']
        self.request_timeout_s = v['request_timeout_s']
        self.shutdown_timeout_s = v['shutdown_timeout_s']
        try:
            from .foxglove_ws.server import FoxgloveServer
            import websockets  # noqa: F401
        except ImportError as exc:
            raise ValueError(f'websockets is not installed ({exc}); pip install websockets')
        self.topics = [self.resolve_topic_name(t) for t in topics if t]
        self.service_names = [self.resolve_service_name(s) for s in services if s]
        self.wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.channels = {}          # topic -> channel id
        self.subscriptions_ = {}    # topic -> subscription (None: cannot be shown)
        self.stamped = {}           # topic -> header/time first (stamp in the CDR body)
        self.services_ = {}         # name -> (client, srv class)
        self.param_nodes = {}       # fqn -> _ParamNode
        self.clock_ns = None
        self.clock_topics = set()
        self.logged = 0
        self.skipped = 0
        self._gathers = []
        self._inbox = ThreadInbox('bridge').attach(self)
        self._events = self.create_subscription(ParameterEvent, '/parameter_events',
                                                self._on_parameter_event,
                                                qos_profile_parameter_events)
        self.server = FoxgloveServer(
            f'skintrace {self.get_namespace()}', host=host, port=port, backend=self,
            metadata={'ROS_DISTRO': os.environ.get('ROS_DISTRO', 'jazzy'),
                      'namespace': self.get_namespace()},
            request_timeout_s=self.request_timeout_s + 1.0,
            log=lambda text: self.get_logger().warning(text))
        try:
            self.port = self.server.start()
        except OSError as exc:
            raise ValueError(f'cannot listen on {host}:{port} ({exc.strerror or exc})') from None
        self._timer = self.create_timer(self.discovery_period_s, self._discover, clock=self.wall)
        self._expire_timer = self.create_timer(0.2, self._expire, clock=self.wall)
        self._discover()
        self.get_logger().info(
            f'Foxglove WebSocket server on ws://{host}:{self.port} (subprotocols '
            f'{", ".join(fp.SUBPROTOCOLS)}) for {", ".join(self.topics)}')

    # --- graph discovery ---------------------------------------------------------
    def _discover(self):
        known = dict(self.get_topic_names_and_types())
        for topic in self.topics:
            if topic not in self.subscriptions_ and known.get(topic):
                self._add_topic(topic, known[topic][0])
        services = dict(self.get_service_names_and_types())
        for name in self.service_names:
            if name not in self.services_ and services.get(name):
                self._add_service(name, services[name][0])
        ns = self.get_namespace()
        me = self.get_fully_qualified_name()
        for name, node_ns in self.get_node_names_and_namespaces():
            if node_ns != ns or name.startswith('_'):
                continue
            fqn = (node_ns.rstrip('/') + '/' + name)
            if fqn != me and fqn not in self.param_nodes:
                self.param_nodes[fqn] = _ParamNode(self, fqn)

    def _qos_for(self, topic):
        """Reliable unless a publisher is best effort; always volatile (no replayed history)."""
        reliability = ReliabilityPolicy.RELIABLE
        for info in self.get_publishers_info_by_topic(topic):
            if info.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT:
                reliability = ReliabilityPolicy.BEST_EFFORT
        return QoSProfile(depth=100, reliability=reliability,
                          durability=DurabilityPolicy.VOLATILE)

    def _add_topic(self, topic, type_name):
        cls = message_class(type_name)
        try:
            if cls is None:
                raise SchemaNotFoundError(f'type {type_name} is not installed')
            schema_encoding, schema = message_definition(type_name)
        except (SchemaNotFoundError, ValueError) as exc:
            self.get_logger().warning(f'{topic}: not shown ({exc})')
            self.subscriptions_[topic] = None
            return
        fields = list(cls.get_fields_and_field_types().values())
        self.stamped[topic] = (bool(fields) and fields[0] in _STAMPED_FIRST
                               and type_name not in _CLOCK_TIMED)
        if type_name == 'rosgraph_msgs/msg/Clock':
            # the server time (the name may be remapped: /circuit_<i>/clock under --circuits)
            self.clock_topics.add(topic)
        self.channels[topic] = self.server.add_channel(topic, 'cdr', type_name, schema,
                                                       schema_encoding)
        self.subscriptions_[topic] = self.create_subscription(
            cls, topic, lambda data, t=topic: self._on_message(t, data), self._qos_for(topic),
            raw=True)

    def _add_service(self, name, type_name):
        cls = message_class(type_name)
        try:
            if cls is None:
                raise SchemaNotFoundError(f'type {type_name} is not installed')
            request, response = service_definitions(type_name)
        except (SchemaNotFoundError, ValueError) as exc:
            self.get_logger().warning(f'service {name}: not offered ({exc})')
            self.services_[name] = None
            return
        self.services_[name] = (self.create_client(cls, name), cls)
        self.server.add_service(name, type_name, request, response)

    # --- data --------------------------------------------------------------------
    def _on_message(self, topic, data):
        try:
            t = fp.cdr_leading_stamp_ns(data) if self.stamped.get(topic) else None
            if topic in self.clock_topics and t is not None:
                self.clock_ns = t
                self.server.broadcast_time(t)
            if t is None:
                t = self.clock_ns if self.clock_ns is not None else time.time_ns()
            self.server.publish(self.channels[topic], t, data)
            self.logged += 1
        except Exception as exc:  # noqa: BLE001 - a view must not take the node down
            self.skipped += 1
            self.get_logger().warning(f'{topic}: message not shown ({exc})',
                                      throttle_duration_sec=10.0)

    def _on_parameter_event(self, event):
        node = self.param_nodes.get(event.node)
        if node is None:
            return
        entries = []
        for p in list(event.new_parameters) + list(event.changed_parameters):
            ptype, value = value_of(p.value)
            node.values[p.name] = (ptype, value)
            entries.append(fp.to_foxglove_parameter(fp.join_parameter_name(node.fqn, p.name),
                                                    ptype, value))
        for p in event.deleted_parameters:
            node.values.pop(p.name, None)
            entries.append({'name': fp.join_parameter_name(node.fqn, p.name)})
        if entries:
            self.server.publish_parameter_values(entries)

    # --- requests from the server thread (backend) -----------------------------------
    def _expire(self):
        now = time.monotonic()
        alive = []
        for g in self._gathers:
            if g.done:
                continue
            if now >= g.deadline:
                g.errors.append('no answer within {:g} s from {}'.format(
                    self.request_timeout_s, ', '.join(sorted(g.waiting)) or 'the graph'))
                g.complete()
            else:
                alive.append(g)
        self._gathers = alive

    def _gather(self, future, finish):
        g = _Gather(future, time.monotonic() + self.request_timeout_s, finish)
        self._gathers.append(g)
        return g

    def _call(self, g, client, request, on_result, who):
        g.start()
        g.waiting.add(who)
        ros_future = client.call_async(request)

        def done(f):
            if g.done:
                return
            g.waiting.discard(who)
            try:
                on_result(f.result())
            except Exception as exc:  # noqa: BLE001
                g.errors.append(f'{who}: {exc}')
            g.end()
        ros_future.add_done_callback(done)

    def get_parameters(self, names):
        return self._inbox.post(self._get_parameters, list(names))

    def set_parameters(self, entries):
        return self._inbox.post(self._set_parameters, list(entries))

    def call_service(self, name, encoding, payload):
        return self._inbox.post(self._call_service, name, encoding, bytes(payload))

    def _fetch(self, g, node, names):
        """Ask ``node`` for ``names`` (None: all of them) into ``g.entries``."""
        def got(response):
            for pname, pv in zip(names_now, response.values):
                ptype, value = value_of(pv)
                node.values[pname] = (ptype, value)
                g.entries.append(fp.to_foxglove_parameter(
                    fp.join_parameter_name(node.fqn, pname), ptype, value))

        names_now = []
        if names is None:
            def listed(response):
                names_now.extend(sorted(response.result.names))
                self._call(g, node.get, GetParameters.Request(names=names_now), got,
                           node.fqn)
            self._call(g, node.list, ListParameters.Request(), listed, node.fqn)
        else:
            names_now.extend(names)
            self._call(g, node.get, GetParameters.Request(names=names_now), got, node.fqn)

    def _group(self, full_names, g):
        by_node = {}
        for full in full_names:
            split = fp.split_parameter_name(full, self.param_nodes)
            if split is None:
                g.errors.append(f'{full}: no such node.parameter in {self.get_namespace()}')
                continue
            by_node.setdefault(split[0], []).append(split[1])
        return by_node

    def _get_parameters(self, future, names):
        def finish(g):
            if not future.done():
                future.set_result((g.entries, g.errors))
        g = self._gather(future, finish)
        g.start()
        if names:
            for fqn, pnames in self._group(names, g).items():
                self._fetch(g, self.param_nodes[fqn], pnames)
        else:
            for node in self.param_nodes.values():
                if node.ready():
                    self._fetch(g, node, None)
        g.end()

    def _untyped(self, entries):
        """Names of set entries whose JSON value leaves the ROS type open (an integral
        number, a list of them, an empty list; no ``type`` hint) and whose parameter's
        type the bridge does not know yet."""
        out = []
        for entry in entries:
            if not isinstance(entry, dict) or entry.get('type') is not None:
                continue
            full, value = entry.get('name'), entry.get('value')
            open_type = (isinstance(value, int) and not isinstance(value, bool)) or (
                isinstance(value, list) and all(
                    isinstance(v, int) and not isinstance(v, bool) for v in value))
            split = (fp.split_parameter_name(full, self.param_nodes)
                     if isinstance(full, str) and open_type else None)
            if split is not None and split[1] not in self.param_nodes[split[0]].values:
                out.append(full)
        return out

    def _set_parameters(self, future, entries):
        # JSON has one number type: 61 for a double parameter means 61.0, as in
        # foxglove_bridge. Where the parameter's type is not known yet (no read and no
        # event of it so far), it is read first, then the set goes out with that type.
        untyped = self._untyped(entries)
        if untyped:
            types_known = concurrent.futures.Future()
            def then(_f):
                try:
                    self._set_known(future, entries)
                except Exception as exc:  # noqa: BLE001 - reported to the client
                    if not future.done():
                        future.set_exception(exc)
            types_known.add_done_callback(then)
            self._get_parameters(types_known, untyped)
            return
        self._set_known(future, entries)

    def _set_known(self, future, entries):
        requested = {}      # fqn -> [(pname, full, ptype, value)]

        def finish(g):
            # the values in force now (old ones where a set was rejected)
            after = concurrent.futures.Future()

            def reply(f):
                got, errors = f.result()
                now = {e['name']: e for e in got}
                texts = []
                for text, full in g.rejected:
                    kept = now.get(full)
                    if kept is not None and 'value' in kept:
                        text += f'; kept {kept["value"]}'
                    texts.append(text)
                if not future.done():
                    future.set_result((got, g.errors + texts + errors))
            after.add_done_callback(reply)
            names = [full for items in requested.values() for _, full, _, _ in items]
            names += [full for _, full in g.rejected if full not in names]
            if names:
                self._get_parameters(after, names)
            else:
                after.set_result(([], []))

        g = self._gather(future, finish)
        g.start()
        for entry in entries:
            full = entry.get('name') if isinstance(entry, dict) else None
            split = (fp.split_parameter_name(full, self.param_nodes)
                     if isinstance(full, str) else None)
            if split is None:
                g.errors.append(f'{full}: no such node.parameter in {self.get_namespace()}')
                continue
            fqn, pname = split
            current = self.param_nodes[fqn].values.get(pname, (None, None))[0]
            try:
                ptype, value = fp.from_foxglove_parameter(entry, current)
            except fp.ParameterInputError as exc:
                g.rejected.append((f'{full}: not set ({exc})', full))
                continue
            requested.setdefault(fqn, []).append((pname, full, ptype, value))
        for fqn, items in requested.items():
            node = self.param_nodes[fqn]
            request = SetParameters.Request(parameters=[
                ParameterMsg(name=pname, value=parameter_value(ptype, value))
                for pname, _, ptype, value in items])

            def results(response, items=items, fqn=fqn):
                for (pname, full, ptype, value), res in zip(items, response.results):
                    if not res.successful:
                        g.rejected.append(
                            (f'{full} = {fp.describe_value(ptype, value)} rejected by {fqn}: '
                             f'{res.reason or "no reason given"}', full))
            self._call(g, node.set, request, results, fqn)
        g.end()

    def _call_service(self, future, name, encoding, payload):
        entry = self.services_.get(name)
        if entry is None:
            raise RuntimeError(f'service {name} is not offered')
        client, cls = entry
        if not client.service_is_ready():
            raise RuntimeError(f'service {name} is not available')
        request = deserialize_message(payload, cls.Request)

        def finish(g):
            if future.done():
                return
            if g.errors:
                future.set_exception(RuntimeError('; '.join(g.errors)))
            else:
                future.set_result(serialize_message(g.entries[0]))
        g = self._gather(future, finish)
        g.start()
        self._call(g, client, request, g.entries.append, name)
        g.end()

    # --- shutdown ----------------------------------------------------------------
    def destroy_node(self):
        server = getattr(self, 'server', None)
        if server is not None:
            self.server = None
            if not server.stop(self.shutdown_timeout_s):
                self.get_logger().warning('WebSocket server thread did not stop in '
                                          f'{self.shutdown_timeout_s:g} s')
        for g in getattr(self, '_gathers', []):
            if not g.future.done():
                g.future.set_exception(RuntimeError('bridge stopped'))
        return super().destroy_node()


def main(args=None):
    return run_node(FoxgloveBridge, args, name='foxglove_bridge')


if __name__ == '__main__':
    raise SystemExit(main())
