"""The independent temperature limiter through the ROS graph (lockstep).

Processes: ``pipe_plant`` (its converter under the limiter's enable lease),
``temperature_limiter`` (config/limiter.yaml) and, where the test says so, the
real ``frequency_commander``. The test plays the controller: a runaway one
that asks for the converter's full power whatever it measures, or one holding a
fixed frequency. The oracles are the plant's own open-loop step function
(which sample first reaches the limit under f_max) and the converter's reports
(``/heating/applied``: power, enable, leakage).
"""

import json
import math
import os
import signal
import subprocess

import pytest
import yaml

rclpy = pytest.importorskip('rclpy')

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import qos_profile_sensor_data  # noqa: E402
from sensor_msgs.msg import Temperature  # noqa: E402
from skintrace_bringup.graph import STATE_READER_QOS, ParamClient  # noqa: E402
from skintrace_infra.qos import COMMAND_PUB_QOS  # noqa: E402
from skintrace_infra.stamps import time_to_ns  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from skintrace_msgs.msg import (AppliedHeating, ControllerState, FrequencyCommand,  # noqa: E402
                                HeatingEnable, HeatingPower, LimiterState, PlantState)
from skintrace_msgs.srv import ResetLimiter, ResetTrip  # noqa: E402
from skintrace_plant.simulator import PlantConfig, PlantSimulator  # noqa: E402

from rosgraph import SKINTRACE, TOP, NodeProcess, fresh_domain_id, ros_env, wait_for  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.graph, pytest.mark.slow]
H_NS = 10_000_000_000
F_MAX_HZ = 300.0
CREDENTIAL = 'change-me'      # the example credential of config/limiter.yaml


def limiter_params(**over):
    with open(os.path.join(TOP, 'config', 'limiter.yaml'), encoding='utf-8') as fh:
        p = yaml.safe_load(fh)['temperature_limiter']['ros__parameters']
    p.update(over)
    return p


class Graph:
    """Plant + limiter (+ commander) processes and an in-process observer/controller."""

    def __init__(self, tmp_path, commander=False, plant=None, limiter=None):
        self.did = fresh_domain_id()
        self.env = ros_env(self.did)
        self.logs = tmp_path / 'logs'
        self.logs.mkdir(exist_ok=True)
        self.procs = {}
        self.plant_params = dict(mode='lockstep', duration_s=0.0, paused=True,
                                 min_temperature_subscribers=1, enable_lease_beats=3,
                                 enable_wait_s=0.2, **(plant or {}))
        self.limiter_params = limiter_params(**(limiter or {}))
        self.start('pipe_plant')
        self.start('temperature_limiter')
        if commander:
            self.start('frequency_commander')
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=self.did)
        self.node = rclpy.create_node('limiter_tester', context=self.ctx)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.applied, self.states, self.limiter, self.freqs = {}, {}, [], {}
        sub = self.node.create_subscription
        sub(AppliedHeating, '/heating/applied',
            lambda m: self.applied.__setitem__(m.step, m) if m.sample_period_s > 0 else None,
            STATE_READER_QOS)
        sub(PlantState, '/pipe/state', lambda m: self.states.__setitem__(m.step, m),
            STATE_READER_QOS)
        sub(LimiterState, '/limiter/state', self.limiter.append, STATE_READER_QOS)
        self.beats = []
        sub(HeatingEnable, '/heating/enable', self.beats.append, STATE_READER_QOS)
        sub(FrequencyCommand, '/heating/frequency',
            lambda m: self.freqs.__setitem__(time_to_ns(m.header.stamp), m), STATE_READER_QOS)
        self.answer = None          # stamp_ns -> the controller's answer (set by the test)
        self.power_pub = self.node.create_publisher(HeatingPower, '/heating/power',
                                                    COMMAND_PUB_QOS)
        self.freq_pub = self.node.create_publisher(FrequencyCommand, '/heating/frequency',
                                                   COMMAND_PUB_QOS)
        sub(Temperature, '/pipe/temperature', self._on_sample, qos_profile_sensor_data)
        self.reset_cli = self.node.create_client(ResetLimiter, '/temperature_limiter/reset')
        self.test_cli = self.node.create_client(ResetTrip,
                                                '/temperature_limiter/test_ground_fault')

    def start(self, exe, log_name=None):
        pkg = {'pipe_plant': 'skintrace_plant', 'temperature_limiter': 'skintrace_protection',
               'frequency_commander': 'skintrace_control',
               'ladrc_controller': 'skintrace_control'}[exe]
        params = {'pipe_plant': getattr(self, 'plant_params', None),
                  'temperature_limiter': getattr(self, 'limiter_params', None)}.get(exe)
        self.procs[exe] = NodeProcess(pkg, exe, self.env, self.logs, params=params,
                                      log_name=log_name)

    def _on_sample(self, msg):
        if self.answer is not None:
            self.answer(msg)

    def spin(self):
        self.ex.spin_once(timeout_sec=0.02)

    def until(self, pred, what, timeout_s=60.0):
        def why():
            return f'{what}; logs: ' + ' | '.join(
                f'{n}: {p.output()[-600:]}' for n, p in self.procs.items())
        wait_for(pred, timeout_s, spin=self.spin, what=why)

    def go(self):
        self.until(lambda: self.node.count_subscribers('/limiter/inputs') >= 1
                   and self.node.count_subscribers('/heating/enable') >= 1
                   and self.node.count_subscribers('/pipe/temperature') >= 1,
                   'graph discovery')
        self.plant = ParamClient(self.node, self.ex, '/pipe_plant', timeout_s=30)
        self.limiter_client = ParamClient(self.node, self.ex, '/temperature_limiter',
                                          timeout_s=30)
        assert self.plant.set({'paused': False}) == {'paused': (True, '')}

    def call(self, client, request):
        self.until(lambda: client.service_is_ready(), 'the limiter service')
        fut = client.call_async(request)
        self.until(fut.done, 'the service answer')
        return fut.result()

    def reset(self, credential):
        return self.call(self.reset_cli, ResetLimiter.Request(credential=credential,
                                                              reason='graph test'))

    def newest(self):
        return self.applied[max(self.applied)] if self.applied else None

    def close(self):
        for p in self.procs.values():
            p.stop()
        self.ex.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


def reset_verb(g, args, stdin=''):
    """``./skintrace reset-trip ARGS --json`` in the graph's domain, ``stdin`` its standard
    input: (exit code, its JSON answer or None, stderr)."""
    res = subprocess.run([SKINTRACE, 'reset-trip', *args, '--json', '--timeout-s', '30'],
                         env=g.env, input=stdin, capture_output=True, text=True, timeout=120,
                         cwd=TOP)
    assert 'Traceback' not in res.stderr, res.stderr
    lines = res.stdout.strip().splitlines()
    return res.returncode, json.loads(lines[-1]) if lines else None, res.stderr


def fixed_frequency(g, f_hz):
    def answer(msg):
        cmd = FrequencyCommand(frequency_hz=float(f_hz))
        cmd.header.stamp = msg.header.stamp
        g.freq_pub.publish(cmd)
    return answer


def runaway_controller(g, power_w):
    """A controller that asks for ``power_w`` (the converter's full power) at every sample."""
    def answer(msg):
        p = HeatingPower(power_w=float(power_w), unlimited_power_w=float(power_w), mode='run')
        p.header.stamp = msg.header.stamp
        g.power_pub.publish(p)
    return answer


def crossing_sample(limit_c):
    """The first sample whose temperature is at or above ``limit_c`` under f_max from 0 (the
    plant's own step function, open loop), and the peak after a cut there."""
    sim = PlantSimulator(PlantConfig())
    k = 0
    while sim.true_temperature_c() < limit_c:
        sim.step(F_MAX_HZ)
        k += 1
    peak = sim.true_temperature_c()
    for _ in range(20):
        sim.step(0.0)
        peak = max(peak, sim.true_temperature_c())
    return k, peak


def test_runaway_trips_at_the_limit_power_0_through_the_enable_path(tmp_path):
    """Commander (real) and controller (a runaway) keep commanding f_max; the limiter trips on
    the first sample at or above 120 C and the converter applies 0 W from that interval on.
    The plant's dead time (7 samples of f_max in flight) overshoots the limit after the cut:
    the peak is the open-loop oracle's, 60.3 K above the limit on the paper plant."""
    g = Graph(tmp_path, commander=True)
    try:
        max_power_w = PlantSimulator(PlantConfig()).nonlinearity.max_power_w
        k_cross, peak = crossing_sample(120.0)
        run = runaway_controller(g, 1.2 * max_power_w)
        hold = {'ns': (k_cross + 3) * H_NS}     # the loop holds there (sim time stops): hot

        def answer(msg):
            if time_to_ns(msg.header.stamp) < hold['ns']:
                run(msg)
        g.answer = answer
        g.go()
        g.until(lambda: k_cross + 2 in g.applied and k_cross + 2 in g.states,
                'the run past the trip')
        # while the pipe is hot, a reset is refused with the reason; so is a wrong credential
        assert g.states[k_cross + 2].true_temperature_c > 110.0
        res = g.reset(CREDENTIAL)
        assert not res.success and 'not below limit - hysteresis' in res.message
        res = g.reset('wrong')
        assert not res.success
        # refused for the credential, checked before the temperature (a hot pipe alone
        # would refuse it too)
        assert res.message.startswith('credential refused'), res.message
        code, out, _ = reset_verb(g, ['--limiter'], CREDENTIAL + '\n')
        assert code == 1 and not out['success'] and out['target'] == 'limiter'
        assert 'not below limit - hysteresis' in out['message']
        hold['ns'] = math.inf
        g.until(lambda: k_cross + 12 in g.applied and k_cross + 12 in g.states, 'the run on')
        assert all(g.applied[k].power_w > 0 and g.applied[k].enabled for k in range(k_cross))
        for k in range(k_cross, k_cross + 12):
            a = g.applied[k]
            assert a.power_w == 0.0 and not a.enabled and 'over_limit' in a.enable_reason, k
            # the commander still commands f_max for those samples
            assert g.freqs[k * H_NS].frequency_hz == pytest.approx(F_MAX_HZ), k
        trip = next(s for s in g.limiter if s.mode == 'tripped')
        assert time_to_ns(trip.header.stamp) == k_cross * H_NS and trip.cause == 'over_limit'
        assert trip.temperature_c >= 120.0
        assert all(s.mode == 'tripped' for s in g.limiter if time_to_ns(s.header.stamp)
                   > k_cross * H_NS)
        top = max(s.true_temperature_c for s in g.states.values())
        assert top == pytest.approx(peak, abs=1e-9) and top - 120.0 < 61.0
        # the limit cannot be changed at run time
        (ok, reason), = g.limiter_client.set({'limit_c': 200.0}).values()
        assert not ok and reason
        assert g.limiter_client.get(['limit_c'])['limit_c'] == 120.0
    finally:
        g.close()


def test_ground_fault_test_button_sensor_open_and_current_while_off(tmp_path):
    g = Graph(tmp_path)
    try:
        g.answer = fixed_frequency(g, 150.0)
        g.go()
        g.until(lambda: max(g.applied, default=-1) >= 3, 'a few heated intervals')
        assert g.newest().power_w > 0 and g.newest().leakage_ma == 2.0

        def after(k0, pred, what):
            g.until(lambda: any(pred(s) for s in g.limiter if time_to_ns(s.header.stamp)
                                > k0 * H_NS), what)
            return next(s for s in g.limiter if time_to_ns(s.header.stamp) > k0 * H_NS
                        and pred(s))

        # leakage above the alarm level: the alarm, no trip
        k0 = max(g.applied)
        g.plant.set({'leakage_ma': 25.0})
        s = after(k0, lambda s: 'ground_fault' in s.alarms, 'the ground-fault alarm')
        assert s.mode == 'armed' and s.enable
        g.until(lambda: any(a.leakage_ma == 25.0 for a in g.applied.values()), 'its report')
        first = min(k for k in g.applied if g.applied[k].leakage_ma == 25.0)
        assert time_to_ns(s.header.stamp) == (first + 1) * H_NS      # within one sample
        # above the trip level: trips within one sample, 0 W from the next interval
        k0 = max(g.applied)
        g.plant.set({'leakage_ma': 35.0})
        s = after(k0, lambda s: s.mode == 'tripped', 'the ground-fault trip')
        g.until(lambda: any(a.leakage_ma == 35.0 for a in g.applied.values()), 'its report')
        first = min(k for k in g.applied if g.applied[k].leakage_ma == 35.0)
        assert s.cause == 'ground_fault' and time_to_ns(s.header.stamp) == (first + 1) * H_NS
        g.until(lambda: first + 1 in g.applied, 'the interval after the trip')
        assert g.applied[first + 1].power_w == 0.0 and not g.applied[first + 1].enabled
        res = g.reset(CREDENTIAL)
        assert not res.success and 'earth leakage' in res.message
        g.plant.set({'leakage_ma': 2.0})
        k0 = max(g.applied)
        g.until(lambda: max(g.applied) > k0 + 1, 'a reading of the healthy leakage')
        res = g.reset(CREDENTIAL)
        assert res.success, res.message
        k_reset = max(g.applied)
        g.until(lambda: any(g.applied[k].power_w > 0 for k in g.applied if k > k_reset + 1),
                'heating again after the reset')
        # the test button: trips, reported as a test
        k0 = max(g.applied)
        assert g.call(g.test_cli, ResetTrip.Request(reason='test')).success
        s = after(k0, lambda s: s.mode == 'tripped', 'the test trip')
        assert s.cause == 'ground_fault_test' and s.test and 'ground_fault' not in s.alarms
        assert g.reset(CREDENTIAL).success
        # the limiter's own sensor open: trip with the cause
        k0 = max(g.applied)
        g.plant.set({'limiter_sensor_open': True})
        s = after(k0, lambda s: s.mode == 'tripped', 'the sensor-open trip')
        assert s.cause == 'sensor_open' and s.temperature_c >= 850.0
        g.plant.set({'limiter_sensor_open': False})
        k0 = max(g.applied)
        g.until(lambda: max(g.applied) > k0 + 1, 'a healthy reading')
        assert g.reset(CREDENTIAL).success
        # current while off: the heater-health alarm within one sample
        k0 = max(g.applied)
        g.plant.set({'current_while_off': True})
        s = after(k0, lambda s: 'current_while_off' in s.alarms, 'the current-while-off alarm')
        def stuck():
            return [k for k in g.applied if k > k0 and not g.applied[k].output_on
                    and g.applied[k].current_a > 0.5]
        g.until(lambda: stuck(), 'the report of the stuck current')
        first = min(stuck())
        assert time_to_ns(s.header.stamp) == (first + 1) * H_NS
        assert s.mode == 'armed'         # an alarm: the enable cannot clear a stuck switch
    finally:
        g.close()


def test_killed_limiter_stops_the_heating_until_back_and_reset(tmp_path):
    latch = tmp_path / 'limiter.latch'
    g = Graph(tmp_path, limiter={'state_file': str(latch)})
    try:
        g.answer = fixed_frequency(g, 150.0)
        g.go()
        g.until(lambda: max(g.applied, default=-1) >= 3, 'a few heated intervals')
        assert g.newest().enabled and g.newest().power_w > 0
        g.procs['temperature_limiter'].proc.send_signal(signal.SIGKILL)
        g.procs['temperature_limiter'].proc.wait(10)
        g.until(lambda: g.newest().power_w == 0.0, 'the lease to expire')
        last_beat = max(time_to_ns(b.header.stamp) for b in g.beats)   # the dead limiter's last
        k_off = min(k for k in g.applied if g.applied[k].power_w == 0)
        assert 'expired' in g.applied[k_off].enable_reason
        # heated on the beats it had, 0 W at the third missed one
        assert all(g.applied[k].enabled for k in range(k_off))
        assert k_off * H_NS - last_beat == 3 * H_NS
        # back: latched (it was killed while armed), still no heat
        n_states = len(g.limiter)
        g.procs['temperature_limiter'].stop()
        g.start('temperature_limiter', log_name='temperature_limiter.restart')
        g.until(lambda: len(g.limiter) > n_states, 'the restarted limiter')
        s = g.limiter[-1]
        assert s.mode == 'tripped' and s.cause == 'restart'
        k_back = max(g.applied)
        g.until(lambda: max(g.applied) >= k_back + 3, 'intervals under the restarted limiter')
        assert all(g.applied[k].power_w == 0.0 for k in g.applied if k > k_back)
        assert not g.reset('not the credential').success
        res = g.reset(CREDENTIAL)
        assert res.success, res.message
        k_reset = max(g.applied)
        g.until(lambda: any(g.applied[k].power_w > 0 for k in g.applied if k > k_reset),
                'heating after the reset')
    finally:
        g.close()
    assert not math.isnan(g.newest().leakage_ma)


def test_limiter_works_with_the_controller_and_commander_dead(tmp_path):
    """The real controller and commander run the loop; both are SIGKILLed. The limiter goes
    on answering the converter's samples (lockstep: the waiting plant re-publishes its
    sample), its test button trips it, and when the two come back the converter applies
    0 W under its enable until the limiter is reset."""
    g = Graph(tmp_path, commander=True)
    try:
        g.start('ladrc_controller')
        g.go()
        g.until(lambda: max(g.applied, default=-1) >= 30 and g.newest().power_w > 0,
                'the loop heating', timeout_s=120.0)
        for exe in ('ladrc_controller', 'frequency_commander'):
            g.procs[exe].proc.send_signal(signal.SIGKILL)
            g.procs[exe].proc.wait(10)
        n_beats = len(g.beats)
        g.until(lambda: len(g.beats) >= n_beats + 3, 'beats with the controller dead')
        assert g.call(g.test_cli, ResetTrip.Request(reason='test')).success
        g.until(lambda: g.limiter and g.limiter[-1].mode == 'tripped', 'the test trip')
        trip = g.limiter[-1]
        assert trip.cause == 'ground_fault_test' and trip.test
        k_trip = time_to_ns(trip.header.stamp) // H_NS      # the sample the plant holds at
        n_beats = len(g.beats)
        g.until(lambda: len(g.beats) >= n_beats + 2, 'beats after the trip')
        newest = max(g.beats, key=lambda b: b.sequence)
        assert not newest.enable and 'ground_fault_test' in newest.reason
        for exe in ('ladrc_controller', 'frequency_commander'):
            g.procs[exe].stop()
            g.start(exe, log_name=f'{exe}.restart')
        g.until(lambda: max(g.applied) >= k_trip + 5, 'the loop going on', timeout_s=120.0)
        after = [g.applied[k] for k in g.applied if k >= k_trip]
        assert all(a.power_w == 0.0 and not a.enabled for a in after)
        assert any(a.commanded_frequency_hz > 0.0 for a in after)   # commands, not heat
        assert g.reset(CREDENTIAL).success
        k_reset = max(g.applied)
        g.until(lambda: any(g.applied[k].power_w > 0 for k in g.applied if k > k_reset),
                'heating after the reset', timeout_s=120.0)
    finally:
        g.close()


def test_the_controller_shows_the_limiters_trip_in_its_state_and_diagnostics(tmp_path):
    """The real controller and commander run the loop; the limiter's test button trips it.
    The controller's ~/state and its /diagnostics status then carry the limiter's mode and
    cause; a limiter reset shows there too. The controller has no way to clear it."""
    g = Graph(tmp_path, commander=True)
    try:
        ctl_states, diags = [], []
        g.node.create_subscription(ControllerState, '/ladrc_controller/state',
                                   ctl_states.append, STATE_READER_QOS)
        g.node.create_subscription(DiagnosticArray, '/diagnostics', diags.append, 10)
        g.start('ladrc_controller')
        g.go()
        g.until(lambda: max(g.applied, default=-1) >= 3 and g.newest().power_w > 0,
                'the loop heating', timeout_s=120.0)
        g.until(lambda: any(s.limiter_mode == 'armed' for s in ctl_states),
                'the controller seeing the armed limiter')
        assert not any(s.limiter_tripped for s in ctl_states)
        assert g.call(g.test_cli, ResetTrip.Request(reason='test')).success
        g.until(lambda: any(s.mode == 'tripped' for s in g.limiter), 'the test trip')
        k_trip = time_to_ns(next(s for s in g.limiter if s.mode == 'tripped').header.stamp)
        g.until(lambda: any(s.limiter_tripped for s in ctl_states), 'the controller state')
        seen = next(s for s in ctl_states if s.limiter_tripped)
        assert seen.limiter_mode == 'tripped' and seen.limiter_cause == 'ground_fault_test'
        assert time_to_ns(seen.header.stamp) >= k_trip
        # its own trip is not latched by the limiter's: the controller keeps controlling
        assert not seen.trip_over_temperature and seen.mode != 'tripped'

        def ctl_values():
            for arr in diags:
                for st in arr.status:
                    if 'ladrc_controller' in st.name:
                        yield {kv.key: kv.value for kv in st.values}
        g.until(lambda: any(v.get('limiter_mode') == 'tripped'
                            and v.get('limiter_cause') == 'ground_fault_test'
                            for v in ctl_values()), "the controller's /diagnostics")
        # the controller's reset (the verb without --limiter) does not reach the limiter,
        # and says that the limiter is what keeps the heating off
        code, out, err = reset_verb(g, [])
        assert code == 0 and out['success'] and out['node'] == '/ladrc_controller', err
        assert 'limiter_tripped' in out, (out, err)
        assert out['limiter_tripped'] and out['limiter_cause'] == 'ground_fault_test'
        assert 'limiter /temperature_limiter is tripped' in err and '--limiter' in err
        n = len(g.limiter)
        g.until(lambda: len(g.limiter) > n + 1, 'limiter states after the controller reset')
        assert g.limiter[-1].mode == 'tripped'
        # the limiter's reset: refused without a credential and with a wrong one
        code, out, err = reset_verb(g, ['--limiter'], '')
        assert code == 2 and out is None and 'no limiter credential on standard input' in err
        code, out, _ = reset_verb(g, ['--limiter', '/temperature_limiter'], 'guess\n')
        assert code == 1 and 'credential refused' in out['message']
        assert g.limiter[-1].mode == 'tripped'
        code, out, _ = reset_verb(g, ['--limiter'], CREDENTIAL + '\n')
        assert code == 0 and out['success'] and 'ground_fault_test' in out['message']
        n = len(ctl_states)
        g.until(lambda: any(s.limiter_mode == 'armed' for s in ctl_states[n:]),
                'the controller seeing the reset')
    finally:
        g.close()
