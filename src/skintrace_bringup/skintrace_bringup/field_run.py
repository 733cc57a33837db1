"""``up`` over the field boundary: the release of a field circuit and its summary.

A launch with a ``temperature_bridge`` (``field.launch.yaml``) has no ``pipe_plant``:
no ground truth and no PlantState. :class:`FieldExtension` (one of ``up``'s
extensions) then

- waits until the circuit is discovered (bridges, controller, commander; the
  simulated device accepting connections when the launch starts one) and releases
  ``temperature_bridge`` (``paused:=false``), the circuit's sample clock;
- takes ``/pipe/temperature``, ``/heating/applied`` and the bridges'
  ``/diagnostics`` during the run;
- computes the usual metrics from the *measured* temperature
  (:func:`field_summary`; the summary says so in ``temperature_source``), and a
  ``field`` object: Modbus ``requests``, ``errors``, ``reconnects`` (both bridges
  summed) and ``round_trip_p99_ms`` (the larger of the two).
"""

import math
import socket
import time

#: What the summary says about its temperature.
MEASURED = ('measured: /pipe/temperature as temperature_bridge reports it (a field '
            'circuit has no ground truth)')


def _float(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def field_counters(diagnostics):
    """The ``field`` object from the newest ``/diagnostics`` values of the bridges
    (``{status name: {key: text}}``)."""
    out = {'requests': 0, 'errors': 0, 'reconnects': 0, 'round_trip_p99_ms': None,
           'bridges': {}}
    for name, values in sorted(diagnostics.items()):
        node = name.split(':')[0]
        if node not in ('converter_bridge', 'temperature_bridge'):
            continue
        b = {k: _float(values.get(k)) for k in ('requests', 'errors', 'reconnects',
                                                'round_trip_p50_ms', 'round_trip_p99_ms')}
        b['link'] = values.get('link')
        out['bridges'][node] = b
        for k in ('requests', 'errors', 'reconnects'):
            out[k] += int(b[k] or 0)
        p99 = b['round_trip_p99_ms']
        if p99 is not None and math.isfinite(p99):
            out['round_trip_p99_ms'] = max(out['round_trip_p99_ms'] or 0.0, p99)
    return out


def field_summary(temperatures, applied, setpoints):
    """Step metrics from the measured temperature.

    Parameters
    ----------
    temperatures : dict
        stamp [ns] -> measured temperature [degC] (NaN: no valid input).
    applied : dict
        stamp [ns] -> (frequency [Hz], power [W]) the converter reported.
    setpoints : dict
        stamp [ns] -> (setpoint [degC], mode) from the controller's state.
    """
    import numpy as np
    from skintrace_control import metrics as m
    stamps = sorted(k for k, v in temperatures.items() if math.isfinite(v))
    out = {'temperature_source': MEASURED, 'steps': len(temperatures),
           'invalid_samples': len(temperatures) - len(stamps)}
    if len(stamps) < 2:
        return out
    t = np.array(stamps, dtype=float) * 1e-9
    y = np.array([temperatures[k] for k in stamps])
    # a sample without its interval report (the last one, whose report comes after the
    # run's end; a link gap) holds the report before it
    f, p, last = [], [], (0.0, 0.0)
    for k in stamps:
        got = applied.get(k)
        if got is not None and math.isfinite(got[0]) and math.isfinite(got[1]):
            last = got
        f.append(last[0])
        p.append(last[1])
    f, p = np.array(f), np.array(p)
    out['reported_intervals'] = sum(1 for k in stamps if k in applied)
    sp = [setpoints[k][0] for k in stamps if k in setpoints]
    if not sp:
        out.update(m.step_metrics(t, y, float(y[-1]), power_w=p, frequency_hz=f))
        for key in ('settling_time_s', 'overshoot_pct', 'final_error_c', 'iae', 'itae'):
            out[key] = None
        out['setpoint_unknown'] = 'no ControllerState received: setpoint-relative metrics null'
    else:
        out.update(m.step_metrics(t, y, float(sp[0]), power_w=p, frequency_hz=f))
        out['setpoint_c'] = float(sp[-1])
    out['final_measured_c'] = float(y[-1])
    out['max_measured_c'] = float(np.max(y))
    out['sim_time_s'] = float(t[-1] - t[0])
    return out


def device_up(host, port):
    """Does the (simulated) field device accept TCP connections at host:port?"""
    try:
        with socket.create_connection((host, int(port)), timeout=0.2):
            return True
    except (OSError, ValueError):
        return False


def release_field(session, expectations, device, timeout_s, what='field circuit not ready'):
    """Wait until every circuit of ``session`` is discovered (``expectations(circuit
    info)``: {topic: (publishers, subscribers)}) and, with ``device``, the simulated device
    at the launch's host:port accepts connections; then release each circuit's
    ``temperature_bridge`` (``paused:=false``), its sample clock. Sets the session's
    sample period and its ``released`` mark. Raises GraphFailure after ``timeout_s``
    (``what``: the line's start, the missing endpoints after it) or when a node died."""
    from .graph import graph_ready, missing_endpoints
    from .graph_session import GraphFailure
    mon = session.monitor
    deadline = time.monotonic() + float(timeout_s)
    while True:
        ok = all(graph_ready(mon.node, expectations(c), c['namespace'] or '/')
                 for c in session.info)
        largs = session.info[0]['args']
        if ok and device:
            ok = device_up(largs.get('host', '127.0.0.1'), largs.get('port', 15020))
        if ok:
            break
        if time.monotonic() > deadline:
            missing = []
            for c in session.info:
                missing += missing_endpoints(mon.node, expectations(c), c['namespace'] or '/')
            raise GraphFailure(f'{what}: ' + ('; '.join(missing) or 'the field device does '
                                              'not accept connections'))
        dead = [p for p in session.group.poll() if not p.respawning]
        if dead:
            raise GraphFailure(session.describe_exit(dead[0], 'start-up'))
        mon.spin(0.05)
    for c in session.info:
        client = mon.param_client(f"{c['namespace']}/temperature_bridge")
        got = client.get(['sample_period_s'])
        session.h = float(got['sample_period_s'])
        res = client.set({'paused': False})
        if not res['paused'][0]:
            raise GraphFailure(f'temperature_bridge refused paused:=false: {res["paused"][1]}')
    session.marks['released'] = time.monotonic()


class FieldExtension:
    """``up``'s field hook (see the module doc); inactive for a launch without
    ``temperature_bridge``."""

    def __init__(self):
        self._reset()

    def _reset(self):
        """A fresh record for each run (one instance serves every run of a process)."""
        self.active = False
        self.released = False
        self.temperatures = {}
        self.applied = {}
        self.diagnostics = {}
        self.not_applied = set()
        self.args = None
        self.session = None

    def add_arguments(self, parser):
        pass

    def extra_specs(self, args, info):
        return []

    def attach(self, args, session):
        self._reset()
        execs = {s.executable for s in session.all_specs()}
        self.active = 'temperature_bridge' in execs
        if not self.active:
            return
        self.args, self.session = args, session
        self.device = 'field_device' in execs
        session.tick_hooks.insert(0, self._tick)

    def _subscribe(self, node, ns):
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import Temperature
        from skintrace_infra.qos import HISTORY_QOS
        from skintrace_msgs.msg import AppliedHeating
        # the publisher's sensor-data QoS (best effort), with a deep history of our own
        deep = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)

        def stamp(m):
            return m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec

        node.create_subscription(Temperature, f'{ns}/pipe/temperature',
                                 lambda m: self.temperatures.__setitem__(stamp(m), m.temperature),
                                 deep)
        def on_applied(m):
            if m.sample_period_s > 0:     # not the idle report
                self.applied[stamp(m)] = (m.frequency_hz, m.power_w)
                if m.watchdog:
                    self.not_applied.add(stamp(m))
        node.create_subscription(AppliedHeating, f'{ns}/heating/applied', on_applied,
                                 HISTORY_QOS)

        def on_diag(arr):
            for st in arr.status:
                self.diagnostics[st.name] = {kv.key: kv.value for kv in st.values}
        from skintrace_infra.diagnostics_ros import DIAGNOSTICS_QOS
        node.create_subscription(DiagnosticArray, '/diagnostics', on_diag, DIAGNOSTICS_QOS)

    def _expectations(self, recording):
        rec = 1 if recording else 0
        return {'pipe/temperature': (1, 3 + rec), 'heating/power': (1, 1 + rec),
                'heating/frequency': (1, 2 + rec), 'heating/applied': (1, 3 + rec),
                'ladrc_controller/state': (1, 1 + rec)}

    def _tick(self, session):
        if self.released:
            return
        for c in session.info:
            self._subscribe(session.monitor.node, c['namespace'])
        release_field(session, lambda c: self._expectations(c['recording']), self.device,
                      float(getattr(self.args, 'ready_timeout_s', 60.0)),
                      'field circuit not ready within --ready-timeout-s')
        self.released = True

    def summary(self, args, session):
        if not self.active:
            return {}
        setpoints = session.circuits[0]['ctrl'] if session.circuits else {}
        out = field_summary(self.temperatures, self.applied, setpoints)
        run_s = session.marks.get('finished', 0) - session.marks.get('released', 0)
        out['steps_per_s'] = out['steps'] / run_s if run_s > 0 else None
        out['field'] = field_counters(self.diagnostics)
        # intervals the drive did not apply as asked (its comm-loss stop, a fault, a stop)
        out['field']['not_applied_intervals'] = len(self.not_applied)
        return out

    def table_rows(self, summary):
        if 'field' not in summary:
            return []
        f = summary['field']
        return [('temperature', summary.get('temperature_source', ''), ''),
                ('modbus requests', f['requests'], ''), ('modbus errors', f['errors'], ''),
                ('reconnects', f['reconnects'], ''),
                ('round trip p99', f['round_trip_p99_ms'], 'ms')]
