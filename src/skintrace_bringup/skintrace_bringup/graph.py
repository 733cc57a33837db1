"""Graph-side helpers for a running skintrace graph (uses rclpy): readiness by
discovery, and a thin client over the standard parameter services (what
``ros2 param`` does on a full install)."""

import time

from rcl_interfaces.msg import ParameterType
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

#: What a reader that wants every per-sample state message requests (the runner's
#: monitor, tests): reliable, transient-local (the publisher's latest sample on
#: matching), and a deep history of its own so that no sample is overwritten before
#: it is taken. The publishers keep 1000 (skintrace_infra STATE_QOS).
STATE_READER_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                              history=HistoryPolicy.KEEP_LAST,
                              durability=DurabilityPolicy.TRANSIENT_LOCAL)


def circuit_expectations(recording=True):
    """What a running circuit looks like when fully discovered: per topic (relative
    to the circuit namespace) the least (publishers, subscribers)."""
    rec = 1 if recording else 0
    return {
        'pipe/temperature': (1, 1 + rec),
        'heating/power': (1, 1 + rec),
        'heating/frequency': (1, 2 + rec),   # plant and controller (applied power) listen
        'pipe/state': (1, rec),
        'ladrc_controller/state': (1, rec),
        'heating/applied': (1, 2 + rec),     # the converter's reports: controller, commander
    }


def graph_ready(node, expectations, namespace='/'):
    """True when every topic has at least the expected publishers and subscribers."""
    for topic, (pubs, subs) in expectations.items():
        name = topic if topic.startswith('/') else namespace.rstrip('/') + '/' + topic
        if node.count_publishers(name) < pubs or node.count_subscribers(name) < subs:
            return False
    return True


def missing_endpoints(node, expectations, namespace='/'):
    out = []
    for topic, (pubs, subs) in expectations.items():
        name = topic if topic.startswith('/') else namespace.rstrip('/') + '/' + topic
        p, s = node.count_publishers(name), node.count_subscribers(name)
        if p < pubs or s < subs:
            out.append(f'{name}: {p}/{pubs} publishers, {s}/{subs} subscribers')
    return out


def spin_until(executor, future, timeout_s):
    """Spin ``executor`` until ``future`` is done; returns its result or raises TimeoutError."""
    deadline = time.monotonic() + timeout_s
    while not future.done():
        if time.monotonic() > deadline:
            raise TimeoutError('no answer from the parameter service in time')
        executor.spin_once(timeout_sec=0.05)
    return future.result()


def parse_value(text):
    """A parameter value from command-line text, the way ``ros2 param set`` reads YAML."""
    import yaml
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


class ParamClient:
    """Synchronous list/get/set/describe over a node's parameter services."""

    def __init__(self, node, executor, target, timeout_s=5.0):
        self.client = AsyncParameterClient(node, target)
        self.executor = executor
        self.target = target
        self.timeout_s = timeout_s
        deadline = time.monotonic() + timeout_s
        while not self.client.services_are_ready():
            if time.monotonic() > deadline:
                raise TimeoutError(f'node {target!r} has no parameter services (is it running?)')
            executor.spin_once(timeout_sec=0.05)

    def list(self):
        res = spin_until(self.executor, self.client.list_parameters([], 0), self.timeout_s)
        return sorted(res.result.names)

    def get(self, names):
        res = spin_until(self.executor, self.client.get_parameters(list(names)), self.timeout_s)
        return {n: (None if v.type == ParameterType.PARAMETER_NOT_SET
                    else parameter_value_to_python(v))
                for n, v in zip(names, res.values)}

    def describe(self, names):
        res = spin_until(self.executor, self.client.describe_parameters(list(names)), self.timeout_s)
        return dict(zip(names, res.descriptors))

    def set(self, values):
        """Set ``{name: value}``; returns ``{name: (successful, reason)}``."""
        params = [Parameter(n, value=v) for n, v in values.items()]
        res = spin_until(self.executor, self.client.set_parameters(params), self.timeout_s)
        return {n: (r.successful, r.reason) for n, r in zip(values, res.results)}
