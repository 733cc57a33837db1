"""``opcua_gateway``: an OPC UA server for the plant's DCS (asyncua), every circuit in one.

The node is the ROS side only: per circuit (``circuits``: namespaces, default
its own) it subscribes to the controller's state and the commanded frequency,
and hands each sample to :class:`.opcua_server.GatewayServer` (its own asyncio
thread) with the wall time it arrived (the SourceTimestamp; the sample's sim
time is the ``SimTime`` variable). An operator's write of ``Setpoint`` or
``OperatingMode`` is a ``set_parameters`` call on the circuit's ``ladrc_controller`` (its validation
decides; a refusal keeps the old value), ``ResetTrip`` is its ``reset_trip``
service. Requests from the server thread reach the executor thread through a
guard condition (rclpy is used from one thread only).

Start-up refusals (one line, exit 2): no ``users_file`` unless
``allow_anonymous`` (then a warning: security None and anonymous login are
offered), a users file that cannot be read, a port in use. ``/diagnostics``
carries the failed logins, the throttled ones and the refused writes and calls.
"""

import time

from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from skintrace_infra import diagnostics as dg
from skintrace_infra.thread_inbox import ThreadInbox
from skintrace_infra.diagnostics_ros import DiagnosticsPublisher
from skintrace_infra.node_main import run_node
from skintrace_infra.params import declare_all
from skintrace_infra.qos import COMMAND_QOS
from skintrace_msgs.msg import ControllerState, FrequencyCommand
from skintrace_msgs.srv import ResetTrip

from . import opcua_space as sp
from .opcua_params import OPCUA_GATEWAY

CONTROLLER = 'ladrc_controller'


def _join(ns, name):
    return ('/' + '/'.join(p for p in (ns.strip('/'), name) if p))


class OpcUaGateway(Node):
    """See the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('opcua_gateway', **kwargs)
        v = declare_all(self, OPCUA_GATEWAY)
        self.circuits = [c if c.startswith('/') else '/' + c
                         for c in (v['circuits'] or [self.get_namespace()]) if c] or ['/']
        try:
            from . import opcua_server
            from . import opcua_users
        except ImportError as exc:
            raise ValueError(f'asyncua is not installed ({exc})') from None
        if v['users_file']:
            users = opcua_users.load_users(v['users_file'])
        elif v['allow_anonymous']:
            users = {}
        else:
            raise ValueError('no users file: refusing to start (give users_file, made with '
                             '`./skintrace opcua user add`, or allow_anonymous:=true for a lab)')
        if v['allow_anonymous']:
            self.get_logger().warning('allow_anonymous: security None and anonymous login '
                                      '(as operator) are offered; for a lab only')
        ranges = {k: tuple(v[k]) for k in ('temperature_range_c', 'power_range_w',
                                            'frequency_range_hz')}
        for key, r in ranges.items():
            if len(r) != 2 or not r[0] < r[1]:
                raise ValueError(f'{key} must be [low, high] with low < high, got {list(r)}')
        self.timeout_s = v['request_timeout_s']
        self._inbox = ThreadInbox('gateway').attach(self)
        self._set = {c: self.create_client(SetParameters, _join(c, f'{CONTROLLER}/set_parameters'))
                     for c in self.circuits}
        self._reset = {c: self.create_client(ResetTrip, _join(c, f'{CONTROLLER}/reset_trip'))
                       for c in self.circuits}
        self.server = opcua_server.GatewayServer(
            v['host'], v['port'], self.circuits, self, users, v['pki_dir'], ranges,
            allow_anonymous=v['allow_anonymous'], login_delay_s=v['login_delay_s'],
            request_timeout_s=self.timeout_s, log=self._log)
        try:
            self.port = self.server.start()
        except OSError as exc:
            raise ValueError(f'cannot listen on {v["host"]}:{v["port"]} '
                             f'({exc.strerror or exc})') from None
        for c in self.circuits:
            self.create_subscription(ControllerState, _join(c, f'{CONTROLLER}/state'),
                                     lambda m, c=c: self._on_state(c, m), COMMAND_QOS)
            self.create_subscription(FrequencyCommand, _join(c, 'heating/frequency'),
                                     lambda m, c=c: self._on_frequency(c, m), COMMAND_QOS)
        self.diag = DiagnosticsPublisher(self, self._status)
        self._seen = None
        self.create_timer(0.2, self._check_counts, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.diag.update()
        self.get_logger().info(
            f'OPC UA server on {sp.endpoint_url(v["host"], self.port)} (namespace '
            f'{sp.NAMESPACE_URI}) for {", ".join(self.circuits)}; PKI {v["pki_dir"]}')

    # --- samples -----------------------------------------------------------------
    def _on_state(self, circuit, msg):
        sim_s = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        self.server.publish_state(circuit, msg, sim_s, time.time())

    def _on_frequency(self, circuit, msg):
        self.server.publish(circuit, {'Frequency': float(msg.frequency_hz)}, time.time())

    # --- requests from the server thread ---------------------------------------------
    def write_parameter(self, circuit, name, value):
        return self._inbox.post(self._write_parameter, circuit, name, value)

    def reset_trip(self, circuit, reason):
        return self._inbox.post(self._reset_trip, circuit, reason)

    def _write_parameter(self, future, circuit, name, value):
        client = self._set[circuit]
        if not client.service_is_ready():
            future.set_result((False, f'{client.srv_name} is not available'))
            return
        pv = (ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)
              if isinstance(value, str) else
              ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(value)))
        ros = client.call_async(SetParameters.Request(
            parameters=[ParameterMsg(name=name, value=pv)]))

        def done(f):
            try:
                res = f.result().results[0]
                future.set_result((res.successful, res.reason or ''))
            except Exception as exc:  # noqa: BLE001
                future.set_result((False, str(exc)))
        ros.add_done_callback(done)

    def _reset_trip(self, future, circuit, reason):
        client = self._reset[circuit]
        if not client.service_is_ready():
            future.set_result((False, f'{client.srv_name} is not available'))
            return
        ros = client.call_async(ResetTrip.Request(reason=reason))

        def done(f):
            try:
                res = f.result()
                future.set_result((res.success, res.message))
            except Exception as exc:  # noqa: BLE001
                future.set_result((False, str(exc)))
        ros.add_done_callback(done)

    # --- diagnostics ---------------------------------------------------------------
    def _counts(self):
        th = self.server.throttle
        return (th.failed_total, th.throttled_total, self.server.refused_writes,
                self.server.refused_calls)

    def _check_counts(self):
        if self.server is None:
            return
        counts = self._counts()
        if counts != self._seen:
            self._seen = counts
            self.diag.update()

    def _status(self):
        failed, throttled, writes, calls = self._counts()
        level = dg.WARN if failed else dg.OK
        msg = (f'{failed} failed logins (last: {self.server.throttle.last_failed_user})'
               if failed else f'serving {len(self.circuits)} circuit(s)')
        return dg.Status(level, dg.status_name('opcua_gateway', 'gateway'), msg, 'opcua_gateway', (
            ('endpoint', sp.endpoint_url(self.server.host, self.server.port)),
            ('failed_logins', str(failed)), ('throttled_logins', str(throttled)),
            ('refused_writes', str(writes)), ('refused_calls', str(calls)),
            ('circuits', ' '.join(self.circuits))))

    def _log(self, level, text):
        # one call site per severity (rclpy keys a call site's severity)
        if level == 'warn':
            self.get_logger().warning(text)
        else:
            self.get_logger().info(text)

    def stop(self):
        server = getattr(self, 'server', None)
        if server is not None:
            self.server = None
            server.stop()


def main(args=None):
    return run_node(OpcUaGateway, args, name='opcua_gateway')


if __name__ == '__main__':
    raise SystemExit(main())
