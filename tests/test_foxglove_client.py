"""Watch and tune a running circuit with Foxglove's own client library.

``./skintrace up --foxglove PORT --mode realtime`` runs the paper circuit with
the bridge; ``tests/foxglove_client/client.cjs`` (Node) connects with
``@foxglove/ws-protocol`` 0.8.0 over ``ws``, once per subprotocol the bridge
serves (``foxglove.websocket.v1``: Lichtblick and the library's default;
``foxglove.sdk.v1``: the current Foxglove app), and decodes the CDR messages
with ``@foxglove/rosmsg`` + ``@foxglove/rosmsg2-serialization`` (the parser and
reader those apps use) from the advertised ``ros2msg`` schemas. Each client
reads the parameters, calls the reset-trip service, has an out-of-range
setpoint rejected with the node's reason, sets ``setpoint_c`` and sees the
controller and then the plant follow, receives a push when this test sets the
setpoint through ROS, and measures sim time (``time`` capability) against the
wall clock. SIGINT to ``up``: both clients see a clean close (1000).

The npm packages are installed with ``npm ci`` from the committed lock file
into ``build/foxglove_client`` (never into the source tree). Without Node/npm
(or the registry) the test is skipped with the reason; with ``CI`` set it fails
instead.
"""

import json
import os
import queue
import signal
import socket
import subprocess
import threading
import time
from pathlib import Path

import pytest

from rosgraph import (SKINTRACE, TOP, free_port, fresh_domain_id, install_node_client,
                      kill_logging_into, ros_env, wait_for)

pytestmark = [pytest.mark.graph, pytest.mark.slow]

CLIENT_SRC = Path(__file__).parent / 'foxglove_client'
CLIENT_DIR = Path(TOP) / 'build' / 'foxglove_client'
RTF = 20.0
SUBPROTOCOLS = ('foxglove.websocket.v1', 'foxglove.sdk.v1')
#: (viewer setpoint, setpoint then set through ROS) for each client in turn
SETPOINTS = ((50.0, 51.0), (65.0, 66.0))


def _unavailable(reason):
    if os.environ.get('CI'):
        pytest.fail(f'CI: {reason}')
    pytest.skip(f'official Foxglove client test NOT RUN: {reason}')


def install_client():
    """node_modules from the lock file into build/foxglove_client; the node binary."""
    return install_node_client(CLIENT_SRC, CLIENT_DIR, '@foxglove/ws-protocol', _unavailable)


class Client:
    """The Node client as a process; its JSON lines in a queue."""

    def __init__(self, node, options):
        self.proc = subprocess.Popen([node, 'client.cjs', json.dumps(options)], cwd=CLIENT_DIR,
                                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.lines = queue.Queue()
        self.seen = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.proc.stdout:
            self.lines.put(line)

    def next_event(self, want, timeout_s):
        deadline = time.monotonic() + timeout_s
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise AssertionError(f'no {want!r} event within {timeout_s:g} s; got: '
                                     + ''.join(self.seen)[-4000:])
            try:
                line = self.lines.get(timeout=left)
            except queue.Empty:
                continue
            self.seen.append(line)
            try:
                event = json.loads(line)
            except ValueError:
                continue   # a stray line (npm/node warning)
            if event.get('event') == 'error':
                raise AssertionError(f'client failed: {event["error"]}\n'
                                     + json.dumps(event.get('partial'))[-3000:])
            if event.get('event') == want:
                return event

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(5)


def port_open(port):
    with socket.socket() as s:
        s.settimeout(0.2)
        return s.connect_ex(('127.0.0.1', port)) == 0


def set_setpoint_through_ros(domain, value):
    """``setpoint_c`` through the controller's own parameter service (not the viewer)."""
    import rclpy
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    from rclpy.executors import SingleThreadedExecutor
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    try:
        node = rclpy.create_node('fox_test_setter', context=ctx)
        cli = node.create_client(SetParameters, '/ladrc_controller/set_parameters')
        assert cli.wait_for_service(timeout_sec=20.0), 'no /ladrc_controller/set_parameters'
        req = SetParameters.Request(parameters=[Parameter(
            name='setpoint_c', value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                                    double_value=float(value)))])
        fut = cli.call_async(req)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        ex.spin_until_future_complete(fut, timeout_sec=20.0)
        assert fut.done() and fut.result().results[0].successful, fut.result()
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)


def check_report(rep, subprotocol, setpoint, external, first):
    where = f'[{subprotocol}] '
    assert rep['negotiated'] == subprotocol, where + str(rep['negotiated'])
    assert {'parameters', 'parametersSubscribe', 'time', 'services'} <= set(rep['capabilities'])
    assert rep['metadata'].get('ROS_DISTRO')
    # real schemas: ROS types, cdr + ros2msg, parsed by Foxglove's own parser
    assert rep['schemaErrors'] == [], where + str(rep['schemaErrors'])
    types = {'/pipe/temperature': 'sensor_msgs/msg/Temperature',
             '/ladrc_controller/state': 'skintrace_msgs/msg/ControllerState',
             '/heating/power': 'skintrace_msgs/msg/HeatingPower',
             '/heating/frequency': 'skintrace_msgs/msg/FrequencyCommand',
             '/pipe/state': 'skintrace_msgs/msg/PlantState',
             '/clock': 'rosgraph_msgs/msg/Clock'}
    for topic, type_name in types.items():
        ch = rep['channels'][topic]
        assert (ch['encoding'], ch['schemaName'], ch['schemaEncoding']) == (
            'cdr', type_name, 'ros2msg'), where + topic + str(ch)
    state = rep['decoded']['/ladrc_controller/state']
    assert state['controller_type'] == 'ladrc' and state['mode'] in ('run', 'init')
    assert {'alarm_low_temperature', 'alarm_high_temperature', 'trip_over_temperature',
            'observer_states', 'power_w'} <= set(state)
    assert state['header']['frame_id'] is not None
    assert 0.0 <= rep['decoded']['/heating/frequency']['frequency_hz'] <= 300.0
    assert rep['stampChecks'] > 10 and rep['stampMismatches'] == 0, where + 'log time != stamp'
    # parameters of every node of the circuit, through their own services
    names = set(rep['parameterNames'])
    assert {'/ladrc_controller.setpoint_c', '/pipe_plant.real_time_factor',
            '/pipe_plant.flow_velocity_m_s', '/frequency_commander.f_max_hz'} <= names, where
    assert '/foxglove_bridge.port' not in names
    # an integral JSON number for the double setpoint, before any read: set as a double
    assert rep['firstSet']['statuses'] == [], where + str(rep['firstSet'])
    assert rep['firstSet']['value'] == first == rep['setpointBefore'], where + str(rep['firstSet'])
    # reset-trip through the services capability
    assert rep['resetTrip'].get('success') is True, where + str(rep['resetTrip'])
    # rejected: the node's reason reaches the client, the old value stays
    assert rep['rejectedValueAfter'] == rep['setpointBefore'], where + str(rep)
    assert any(s['level'] == 1 and 'out of range' in s['message'] and '500' in s['message']
               for s in rep['rejectStatus']), where + str(rep['rejectStatus'])
    # accepted: the controller follows, then the plant (from the old setpoint's steady state)
    assert rep['acceptedValueAfter'] == setpoint
    assert abs(rep['temperatureAtSet'] - setpoint) > 10.0, where + 'plant was already there'
    assert abs(rep['plantFollowed']['temperature_c'] - setpoint) <= 3.0
    assert rep['plantFollowed']['sim_s'] > 0
    # a change made through ROS is pushed to the subscribed viewer
    assert any(p['value'] == external for p in rep['externalPush']), where + str(rep)
    # sim time at the real-time factor (least squares over every time message of the run)
    t = rep['time']
    assert t['wall_s'] > 5.0 and t['samples'] >= 10, where + str(t)
    assert abs(t['slope'] / RTF - 1.0) < 0.10, where + f'sim/wall = {t["slope"]:.2f}, RTF {RTF:g}'
    return t


def test_official_client_watches_and_tunes_the_circuit(tmp_path):
    node = install_client()
    domain = fresh_domain_id()
    env = ros_env(domain)
    port = free_port()
    up = subprocess.Popen(
        [SKINTRACE, 'up', '--foxglove', str(port), '--mode', 'realtime', '--real-time-factor',
         str(RTF), '--arg', 'duration_s:=0.0', '--json', '--log-dir', str(tmp_path / 'logs')],
        env=env, cwd=TOP, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        start_new_session=True)
    clients = []
    try:
        try:
            wait_for(lambda: port_open(port) or up.poll() is not None, 180.0,
                     what=f'the bridge to listen on port {port}')
        except AssertionError as exc:
            up.send_signal(signal.SIGINT)
            raise AssertionError(f'{exc}: {up.communicate(timeout=60)[0][-3000:]}') from None
        assert up.poll() is None, up.communicate()[0][-3000:]
        rates = []
        for subprotocol, (setpoint, external) in zip(SUBPROTOCOLS, SETPOINTS):
            # one above the setpoint in force (80 from the config, then the first client's
            # external one), as an integral JSON number before any read
            first = (80.0 if not clients else SETPOINTS[len(clients) - 1][1]) + 1.0
            c = Client(node, {'url': f'ws://127.0.0.1:{port}', 'subprotocol': subprotocol,
                              'setpoint_c': setpoint, 'external_setpoint_c': external,
                              'first_setpoint_c': first,
                              'timeout_s': 400, 'tolerance_c': 3.0})
            clients.append(c)
            assert c.next_event('open', 30.0)['subprotocol'] == subprotocol
            c.next_event('ready_for_external_set', 380.0)
            set_setpoint_through_ros(domain, external)
            rep = c.next_event('report', 30.0)
            rates.append(check_report(rep, subprotocol, setpoint, external, first))
            followed = rep['controllerFollowed']['wall_s']
            print(f'{subprotocol}: controller followed in {followed:.2f} '
                  f's, plant in {rep["plantFollowed"]["sim_s"]:.0f} s sim; sim/wall '
                  f'{rep["time"]["slope"]:.2f} over {rep["time"]["wall_s"]:.1f} s')
        # SIGINT: every connected client sees a close frame with code 1000, within 2 s
        t_int = time.time()
        up.send_signal(signal.SIGINT)
        for c, subprotocol in zip(clients, SUBPROTOCOLS):
            try:
                closed = c.next_event('closed', 10.0)
            except AssertionError as exc:
                # what the graph said while it stopped (the bridge's log, the runner's)
                try:
                    out = up.communicate(timeout=30)[0]
                except subprocess.TimeoutExpired:
                    out = '(up still running 30 s after SIGINT)'
                raise AssertionError(f'{str(exc)[-1500:]}\nup after SIGINT: {out[-4000:]}') \
                    from None
            assert (closed['code'], closed['wasClean']) == (1000, True), (subprotocol, closed)
            assert closed['wall_ms'] / 1000.0 - t_int < 2.0, closed
        out, _ = up.communicate(timeout=60)
        summary = json.loads([ln for ln in out.splitlines() if ln.startswith('{')][-1])
        assert summary['exit_codes'].get('foxglove_bridge') == 0, summary['exit_codes']
    finally:
        for c in clients:
            c.kill()
        if up.poll() is None:
            up.send_signal(signal.SIGINT)
            try:
                up.wait(30)
            except subprocess.TimeoutExpired:
                pass
        try:
            os.killpg(up.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        up.wait(10)
        kill_logging_into(tmp_path / 'logs')   # the nodes too: each has its own session
