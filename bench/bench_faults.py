#!/usr/bin/env python3
"""Fault campaign: restarts, link cuts and sensor failures under a CPU hog.

For each time mode (lockstep; real time at 1x, 20x, 50x) the paper circuit
runs as separate node processes (paper.launch.yaml, recorder on) while a CPU
hog (one busy-looping process per core, started and stopped here) loads the
machine. The pipe starts at the setpoint (plant ``resume_*`` parameters: the
steady-state power in flight, the converter idle: the controller's first start
is a start beside a converter at 0 Hz). Once the loop is in the 2 % band, the
faults run one after the other, each from a settled loop:

- ``kill_controller`` / ``kill_commander`` / ``kill_plant``: SIGKILL, then the
  process is started again after ``--respawn-delay-s`` (the plant resumes at
  the sample it had reached, with the pipe's temperature: the pipe does not
  cool to ambient because its converter process died; the plant also plays the
  limiter's sensor module, so the campaign gives the limiter a stale timeout of
  ``LIMITER_STALE_TIMEOUT_S``, longer than a plant's restart);
- ``link_cut``: the commander is frozen (SIGSTOP) for 60 s of sim time (real
  time; in lockstep sim time stands still while the loop waits, so for 3 s of
  wall time), then continued: no command reaches the converter meanwhile;
- ``sensor_failure``: the plant sends NaN for 3 samples (its
  ``sensor_nan_samples`` parameter), the controller goes to safe_hold and back;
- the faults the independent temperature limiter answers: ``kill_limiter``
  (SIGKILL: its enable lease expires, the converter goes to 0 W; started
  again it arms at its first reading), ``ground_fault``, ``limiter_sensor_open``
  (the plant's fault switches: the limiter trips; the switch is cleared and
  the limiter reset with its credential) and ``current_while_off`` (the
  heater-health alarm, then cleared). Per fault: the sample periods from the
  first faulty interval (the dead limiter's last beat) to the enable off (the
  alarm), target 3 for the lease, 1 for a ground fault and for current while
  off, 0 for an open sensor.

Per fault the script reports the largest true temperature above the setpoint
(from the fault until back in band), trips, whether the converter was at 0 Hz
within 2 sample periods of losing its controller (real time, controller kills
and link cuts: the first PlantState at 0 Hz after the last command stamp), and
the sim time from the end of the fault to 3 consecutive samples in the 2 %
band. At the end of each mode every node gets SIGINT and its stop time is
measured (target: within 2 s), and the bag is compared with what an observer
saw: samples of /pipe/state, /heating/power and /ladrc_controller/state it
lacks are "lost".

At 1x real time one fault cycle takes minutes of wall time, so that mode runs
``--rt1-circuits`` (10) circuits side by side, each in its own ROS domain, the
faults shared out over them and one hog for all (``--circuits`` does the same
for the other modes): the issue's counts in under an hour, every fault still
in real time under the hog.

Targets (exit code 1 when one is missed): excursion <= 2 K, no trip, 0 Hz
within 2 periods, recovered within 400 s of sim time, no sample lost from the
bag, every node stopped within 2 s of SIGINT.

    python bench/bench_faults.py            # the full campaign (long)
    python bench/bench_faults.py --quick    # a few cycles under the hog (make test)

Prints a markdown section and, as its last line, a JSON object.
"""

import argparse
import json
import math
import os
import shutil
import signal
import sys
import tempfile
import threading
import time

from skintrace_bringup.fault_campaign import Hog, SharedHog, split_counts  # noqa: F401

TOP = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

SETPOINT_C = 80.0
BAND = 0.02 * SETPOINT_C
H_S = 10.0
H_NS = 10_000_000_000
TRIP_C = 110.0
MODES = {'lockstep': ('lockstep', 1.0), 'rt1': ('realtime', 1.0), 'rt20': ('realtime', 20.0),
         'rt50': ('realtime', 50.0)}
#: Faults the independent temperature limiter answers (it trips, or its lease expires, or it
#: alarms), each then cleared and the limiter reset with the credential of config/limiter.yaml.
LIMITER_FAULTS = ('kill_limiter', 'ground_fault', 'limiter_sensor_open', 'current_while_off')
FAULTS = ('kill_controller', 'kill_commander', 'kill_plant', 'link_cut',
          'sensor_failure') + LIMITER_FAULTS
#: Sample periods from the first faulty interval (or the dead limiter's last beat) to the
#: limiter's action: the enable off (trips, lease) or the alarm (current while off).
LIMITER_TARGET_PERIODS = {'kill_limiter': 3, 'ground_fault': 1, 'limiter_sensor_open': 0,
                          'current_while_off': 1}
LIMITER_CREDENTIAL = 'change-me'
#: The limiter's stale timeout in the campaign [s] (Circuit: a plant kill silences its
#: sensor for the restart).
LIMITER_STALE_TIMEOUT_S = 30.0


#: Set when the campaign is told to stop (SIGINT/SIGTERM) while circuits run side by
#: side in threads: every circuit's waits end, and each stops its nodes (run_mode).
STOP = threading.Event()


def steady_power_w():
    from skintrace_plant.presets import get_preset
    from skintrace_plant.simulator import DISTURBANCE_COEFFS
    p = get_preset('paper')
    m = p.discrete_model(p.nominal_velocity_m_s, H_S)
    gain = m.b1 / (1.0 + m.a1) * (DISTURBANCE_COEFFS[0] + DISTURBANCE_COEFFS[1])
    return (SETPOINT_C - p.ambient_c) / gain


class Circuit:
    """The paper graph in a graph session, its processes killed and started again."""

    def __init__(self, mode, rtf, env, workdir, domain, cancelled=None):
        from skintrace_bringup.graph_session import GraphSession
        from skintrace_bringup.launch_file import load, resolve_launch_path
        self.workdir = workdir
        self.bag = os.path.join(workdir, 'bag')
        specs, _ = load(resolve_launch_path('paper.launch.yaml'),
                        {'duration_s': '0.0', 'mode': mode, 'real_time_factor': str(rtf),
                         'start_paused': 'true', 'record': 'true', 'record_dir': self.bag})
        by_exe = {s.executable: s for s in specs}
        plant = by_exe['pipe_plant']
        # typed values: the launch layer renders them with their ROS types (a '0'
        # string for the integer resume_step made the plant exit with a type error)
        plant.params.update({'resume_step': 0, 'resume_temperature_c': float(SETPOINT_C),
                             'resume_power_w': float(steady_power_w())})
        by_exe['ladrc_controller'].params['converter_feedback'] = 'converter'
        # the simulated plant also plays the limiter's sensor module: a plant kill silences
        # the limiter's sensor for as long as the restart takes (the respawn delay, the
        # wait for the dead plant's last answers, the start-up under the hog: 5-15 s),
        # which its 5 s stale timeout would take for a failed sensor (latched). In the field
        # its module is its own; the limiter's faults are tested on their own here
        # (kill_limiter, limiter_sensor_open, ground_fault)
        by_exe['temperature_limiter'].params['stale_timeout_s'] = LIMITER_STALE_TIMEOUT_S
        self.session = GraphSession(specs, [{'namespace': '', 'recording': True}], workdir,
                                    env=env, domain_id=domain, cancelled=cancelled)

    @property
    def procs(self):
        """{executable: its current Popen}."""
        return {p.spec.executable: p.popen for p in self.session.group.procs}

    def log_path(self, exe):
        return self.session.group.find(exe).log_path

    def start(self, exe, extra=None):
        """Start ``exe`` again (after a kill), ``extra`` parameters for this start."""
        group = self.session.group
        group.restart(group.find(exe), extra)

    def kill(self, exe):
        group = self.session.group
        group.kill(group.find(exe))

    def stop_all(self):
        """SIGINT every node (the recorder last): {executable: (seconds it took to exit,
        inf when it needed SIGTERM/SIGKILL; exit code)}."""
        group = self.session.group
        codes = self.session.stop()
        out = {}
        for p in group.procs:
            label = p.spec.label
            t = group.stop_times.get(label, 0.0)
            out[p.spec.executable] = (math.inf if t is None else t, codes.get(label))
        return out


class Observer:
    """What the graph publishes, recorded on the graph session's own node."""

    def __init__(self, session):
        from diagnostic_msgs.msg import DiagnosticArray
        from skintrace_bringup.graph import STATE_READER_QOS as STATE_QOS  # every sample
        from skintrace_infra.stamps import time_to_ns
        from skintrace_msgs.msg import (AppliedHeating, ControllerState, FrequencyCommand,
                                        HeatingPower, PlantState)
        self.node = session.monitor.node
        self.ex = session.monitor.ex
        self.states, self.powers, self.ctl_states, self.freqs, self.diags = {}, {}, {}, [], []
        self.kills = []   # (executable, sample reached) of every SIGKILL
        t = time_to_ns
        n = self.node
        n.create_subscription(PlantState, '/pipe/state', lambda m: self.states.__setitem__(m.step, m),
                              STATE_QOS)
        n.create_subscription(HeatingPower, '/heating/power',
                              lambda m: self.powers.__setitem__(t(m.header.stamp), m), STATE_QOS)
        n.create_subscription(ControllerState, '/ladrc_controller/state',
                              lambda m: self.ctl_states.setdefault(t(m.header.stamp), []).append(m),
                              STATE_QOS)
        n.create_subscription(FrequencyCommand, '/heating/frequency', self.freqs.append, STATE_QOS)
        n.create_subscription(DiagnosticArray, '/diagnostics', self.diags.append, 10)
        from skintrace_msgs.msg import HeatingEnable, LimiterInputs, LimiterState
        from skintrace_msgs.srv import ResetLimiter
        self.lim_states, self.beats, self.lim_inputs = [], [], {}
        n.create_subscription(LimiterState, '/limiter/state', self.lim_states.append, STATE_QOS)
        n.create_subscription(HeatingEnable, '/heating/enable', self.beats.append, STATE_QOS)
        n.create_subscription(LimiterInputs, '/limiter/inputs',
                              lambda m: self.lim_inputs.setdefault(t(m.header.stamp) // H_NS, m),
                              STATE_QOS)
        self.reset_client = n.create_client(ResetLimiter, '/temperature_limiter/reset')
        self._reset_type = ResetLimiter
        self.applied = {}
        n.create_subscription(AppliedHeating, '/heating/applied',
                              lambda m: self.applied.__setitem__(m.step, m)
                              if m.sample_period_s > 0 else None, STATE_QOS)

    def spin(self, dt=0.02):
        self.ex.spin_once(dt)

    def wait(self, pred, timeout_s, what):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if pred():
                return True
            if STOP.is_set():
                raise RuntimeError(f'stopped (SIGINT) while waiting for {what}')
            self.spin()
        if pred():
            return True
        raise TimeoutError(f'timed out after {timeout_s:g} s waiting for {what}')

    def newest(self):
        return max(self.states) if self.states else -1

    def reset_limiter(self, timeout_s=60.0):
        """Reset the limiter with the credential (retried until accepted: a reset needs a
        healthy reading after the fault was cleared); returns the accepted answer's text."""
        deadline = time.monotonic() + timeout_s
        why = 'no answer'
        while time.monotonic() < deadline:
            self.wait(self.reset_client.service_is_ready, 30.0, 'the limiter reset service')
            fut = self.reset_client.call_async(self._reset_type.Request(
                credential=LIMITER_CREDENTIAL, reason='fault campaign'))
            self.wait(fut.done, 30.0, 'the limiter reset answer')
            res = fut.result()
            if res.success:
                return res.message
            why = res.message
            t_end = time.monotonic() + 0.2
            while time.monotonic() < t_end:
                self.spin()
        raise TimeoutError(f'the limiter reset was refused until the deadline: {why}')

    def limiter_after(self, k0, pred, timeout_s, what):
        """The first LimiterState stamped after sample k0 for which ``pred`` holds."""
        def find():
            return next((m for m in self.lim_states
                         if _ns(m.header.stamp) > k0 * H_NS and pred(m)), None)
        self.wait(lambda: find() is not None, timeout_s, what)
        return find()

    def in_band(self, n=3):
        """The last n samples are within the 2 % band."""
        if len(self.states) < n:
            return False
        k = self.newest()
        return all(k - i in self.states and
                   abs(self.states[k - i].true_temperature_c - SETPOINT_C) <= BAND
                   for i in range(n))

    def back_in_band(self, k_end, n=3):
        """The first sample k_back after k_end + 1 from which n samples in a row were
        received within the 2 % band (None: not yet). Read from the record, not from
        the newest sample at the moment of asking: in lockstep the observer takes
        hundreds of samples in one spin, and the newest then is far past the recovery."""
        run = 0
        for k in range(k_end + 2, self.newest() + 1):
            st = self.states.get(k)
            run = run + 1 if st is not None and \
                abs(st.true_temperature_c - SETPOINT_C) <= BAND else 0
            if run >= n:
                return k - n + 1
        return None



def set_param(obs, node_name, values):
    from skintrace_bringup.graph import ParamClient
    ParamClient(obs.node, obs.ex, node_name, timeout_s=60).set(values)


def _say_graph(obs, exe, circ):
    """On stderr: the nodes the observer sees, who subscribes the loop's inputs and
    publishes its outputs; SIGUSR1 to ``exe`` (its stacks into its log)."""
    n = obs.node
    lines = [f'  {exe} not back: nodes seen {sorted(x for x, _ in n.get_node_names_and_namespaces())}']
    for t in ('/pipe/temperature', '/heating/applied', '/heating/frequency'):
        lines.append(f'    subscribers of {t}: '
                     f'{sorted(i.node_name for i in n.get_subscriptions_info_by_topic(t))}')
    for t in ('/heating/power', '/ladrc_controller/state', '/pipe/temperature'):
        lines.append(f'    publishers of {t}: '
                     f'{sorted(i.node_name for i in n.get_publishers_info_by_topic(t))}')
    print('\n'.join(lines), file=sys.stderr, flush=True)
    p = circ.procs.get(exe)
    if p is not None and p.poll() is None:
        p.send_signal(signal.SIGUSR1)
        t_end = time.monotonic() + 1.0
        while time.monotonic() < t_end:
            obs.spin()


def run_fault(kind, circ, obs, mode, rtf, settle_timeout_s, respawn_delay_s):
    """One fault from a settled loop; returns its row."""
    realtime = mode == 'realtime'
    wall_per_sample = H_S / rtf if realtime else 0.002
    obs.wait(lambda: obs.in_band(3), settle_timeout_s, f'{kind}: a settled loop first')
    k0 = obs.newest()
    last_cmd_ns = None
    not_back = False
    t_fault = time.monotonic()
    if kind.startswith('kill_') and kind not in LIMITER_FAULTS:
        exe = {'kill_controller': 'ladrc_controller', 'kill_commander': 'frequency_commander',
               'kill_plant': 'pipe_plant'}[kind]
        obs.kills.append((exe, obs.newest()))   # the sample reached when it was killed
        circ.kill(exe)
        t_restart = time.monotonic() + respawn_delay_s
        while time.monotonic() < t_restart:
            obs.spin()
        extra = None
        if exe == 'pipe_plant':
            # the dead plant's last samples are still being answered: wait until the
            # graph is quiet (nothing new for 1 s, at most 10 s) so that this observer
            # has seen the newest answer (seen: it was two samples behind under load)
            quiet_since, seen = time.monotonic(), (len(obs.powers), len(obs.ctl_states))
            t_quiet_end = time.monotonic() + 10.0
            while time.monotonic() - quiet_since < 1.0 and time.monotonic() < t_quiet_end:
                obs.spin()
                now_seen = (len(obs.powers), len(obs.ctl_states))
                if now_seen != seen:
                    seen, quiet_since = now_seen, time.monotonic()
            k = obs.newest()
            st = obs.states[k]
            # the sample the loop had reached, as this observer saw it: a state or a
            # sample the dead plant sent may not have reached it, nor the newest answers
            # (seen: two and four samples behind under load). A plant resumed behind the
            # controller's newest sample is followed by the controller once three of its
            # samples came (SupervisedLoop: the converter's time went back); before that,
            # the lockstep campaign stalled there
            k_next = max(k + 1, max(obs.powers, default=0) // H_NS)
            # the powers in flight, as the converter reported them (a 0 Hz gap of its
            # own watchdog still in flight must still dip; one power for all of them
            # made the resumed pipe cool at once while the loop had been told the
            # heat was on its way: +16.8 K once at 50x)
            flight = []
            for j in range(k_next - 8, k_next):
                rep = obs.applied.get(j)
                if rep is None and j in obs.states:
                    flight.append(float(obs.states[j].applied_power_w))
                elif rep is not None:
                    flight.append(float(rep.power_w))
            extra = {'resume_step': int(k_next),
                     'resume_temperature_c': float(st.true_temperature_c),
                     'resume_power_w': float(st.applied_power_w),
                     'paused': False}
            if flight:
                extra['resume_powers_w'] = flight
        n_ctl, n_cmd = len(obs.ctl_states), len(obs.freqs)
        if exe == 'ladrc_controller':
            cmds = [f for f in obs.freqs if not f.watchdog]
            last_cmd_ns = max((_ns(f.header.stamp) for f in cmds), default=None)
        k_kill = obs.newest()
        circ.start(exe, extra)
        # the fault ends when the restarted process is back in the loop
        back = {'ladrc_controller': lambda: any(
                    m.mode == 'run' for st, ms in obs.ctl_states.items() if st > k_kill * H_NS
                    for m in ms) and len(obs.ctl_states) > n_ctl,
                'frequency_commander': lambda: any(
                    not f.watchdog and _ns(f.header.stamp) > k_kill * H_NS
                    for f in obs.freqs[n_cmd:]),
                'pipe_plant': lambda: obs.newest() > k_kill}[exe]
        try:
            obs.wait(back, 180.0, f'{kind}: the restarted {exe} back in the loop')
        except TimeoutError:
            # not back (seen twice in ~150 controller restarts: alive, spinning, no sample
            # received): what the graph knows of it, its stacks into its log, then one
            # more start, as a respawning launch would after it had exited; the row
            # counts as failed (not_back) and the campaign goes on
            not_back = True
            _say_graph(obs, exe, circ)
            circ.kill(exe)
            circ.start(exe, extra)
            obs.wait(back, 180.0, f'{kind}: the {exe} started again back in the loop')
        t_back = time.monotonic()
        k_end = obs.newest()
    elif kind == 'link_cut':
        p = circ.procs['frequency_commander']
        p.send_signal(signal.SIGSTOP)
        cmds = [f for f in obs.freqs if not f.watchdog]
        last_cmd_ns = max((_ns(f.header.stamp) for f in cmds), default=None)
        cut_wall = 60.0 / rtf if realtime else 3.0
        t_end = time.monotonic() + cut_wall
        while time.monotonic() < t_end:
            obs.spin()
        p.send_signal(signal.SIGCONT)
        k_end = obs.newest()
    elif kind == 'sensor_failure':
        set_param(obs, '/pipe_plant', {'sensor_nan_samples': 3})
        obs.wait(lambda: obs.newest() >= k0 + 4, 60 + 10 * wall_per_sample, 'the NaN samples')
        k_end = obs.newest()
    elif kind in LIMITER_FAULTS:
        limiter_periods = limiter_fault(kind, circ, obs, k0, 60 + 20 * wall_per_sample,
                                        respawn_delay_s)
        k_end = obs.newest()
    else:
        raise ValueError(kind)
    # back: 3 consecutive samples in band, at most 400 s of sim time (+ margin) later
    recover_wall = 60.0 + 60 * wall_per_sample
    try:
        obs.wait(lambda: obs.back_in_band(k_end) is not None, recover_wall,
                 f'{kind}: back in the 2 % band')
        k_back = obs.back_in_band(k_end)
    except TimeoutError:
        k_back = None
    ks = [k for k in obs.states if k >= k0]
    peak = max(obs.states[k].true_temperature_c for k in ks)
    trip = any(m.trip_over_temperature for st, ms in obs.ctl_states.items()
               if st >= k0 * H_NS for m in ms) or peak >= TRIP_C
    # the converter's own view: the age (in periods) of the command behind every
    # interval it heated in; it must be at 0 Hz once the newest command is 2 periods old
    zero_in = 0
    cmd_k = None
    for k in sorted(k for k in obs.applied if k >= k0 - 5):
        rep = obs.applied[k]
        if rep.command_received:
            cmd_k = rep.command_stamp_ns // H_NS
        if k >= k0 and rep.frequency_hz > 0.0 and cmd_k is not None:
            zero_in = max(zero_in, k - cmd_k)
    recover_s = None if k_back is None else max(0.0, (k_back - k_end) * H_S)
    row = {'fault': kind, 'k0': k0, 'peak_c': peak, 'excursion_k': peak - SETPOINT_C,
           'not_back': not_back,
           'trip': bool(trip), 'zero_hz_after_periods': zero_in, 'recover_s': recover_s,
           'wall_s': time.monotonic() - t_fault}
    if kind.startswith('kill_') and kind != 'kill_limiter':
        row['restart_wall_s'] = t_back - t_fault
    if kind in LIMITER_FAULTS:
        row['limiter_periods'] = limiter_periods
    return row


def limiter_fault(kind, circ, obs, k0, timeout_s, respawn_delay_s):
    """One fault the limiter answers, cleared again (the limiter reset); returns the sample
    periods from the first faulty interval to the limiter's action (None: not seen)."""
    def disabled_after(k):
        obs.wait(lambda: any(not obs.applied[j].enabled for j in obs.applied if j > k),
                 timeout_s, f'{kind}: the converter without the enable')
        return min(j for j in obs.applied if j > k and not obs.applied[j].enabled)
    if kind == 'kill_limiter':
        circ.kill('temperature_limiter')
        k_off = disabled_after(k0)
        last_beat = max((_ns(b.header.stamp) // H_NS for b in obs.beats), default=k0)
        t_restart = time.monotonic() + respawn_delay_s
        while time.monotonic() < t_restart:
            obs.spin()
        circ.start('temperature_limiter')
        # no state file in the campaign's launch: the restarted limiter arms at its first
        # valid reading
        k_back = obs.newest()
        obs.wait(lambda: any(obs.applied[j].enabled for j in obs.applied if j > k_back),
                 180.0, f'{kind}: the restarted limiter enabling the converter')
        return k_off - last_beat
    switch = {'ground_fault': 'ground_fault', 'limiter_sensor_open': 'limiter_sensor_open',
              'current_while_off': 'current_while_off'}[kind]
    set_param(obs, '/pipe_plant', {switch: True})
    if kind == 'current_while_off':
        st = obs.limiter_after(k0, lambda m: 'current_while_off' in m.alarms, timeout_s,
                               f'{kind}: the alarm')
        first = min((j for j in obs.applied if j >= k0 and not obs.applied[j].output_on
                     and obs.applied[j].current_a > 0.5), default=None)
        set_param(obs, '/pipe_plant', {switch: False})
        k_off = _ns(st.header.stamp) // H_NS
        obs.limiter_after(k_off, lambda m: 'current_while_off' not in m.alarms, timeout_s,
                          f'{kind}: the alarm gone')
        return None if first is None else k_off - first
    st = obs.limiter_after(k0, lambda m: m.mode == 'tripped', timeout_s, f'{kind}: the trip')
    k_off = disabled_after(k0)
    if kind == 'ground_fault':
        first = min((j for j in obs.applied if j >= k0 and obs.applied[j].leakage_ma >= 30.0),
                    default=None)
    else:
        first = min((j for j, m in obs.lim_inputs.items() if j >= k0
                     and m.temperature_c >= 850.0), default=None)
    set_param(obs, '/pipe_plant', {switch: False})
    obs.limiter_after(_ns(st.header.stamp) // H_NS, lambda m: True, timeout_s,
                      f'{kind}: a reading after the fault')
    obs.reset_limiter()
    return None if first is None else k_off - first


def _ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


#: Which process publishes the recorded topics the loss count checks.
_OWNER = {'/pipe/state': 'pipe_plant', '/heating/power': 'ladrc_controller',
          '/ladrc_controller/state': 'ladrc_controller'}
#: Samples before (and the one after) a SIGKILL of a topic's publisher whose
#: messages may die with it: not counted as lost (the target is "no sample of a
#: process that stayed alive"); they are counted apart, under 'at_kills'.
_KILL_WINDOW = (3, 1)


def _lost(bag, obs):
    from skintrace_bringup.bag.decode import deserialize
    from skintrace_bringup.bag.reader import open_bag
    seen = {'/pipe/state': set(obs.states), '/heating/power': set(obs.powers),
            '/ladrc_controller/state': set(obs.ctl_states)}
    got = {t: set() for t in seen}
    with open_bag(bag) as b:
        for m in b.messages(topics=list(seen)):
            msg = deserialize(m.type, m.data)
            if m.topic == '/pipe/state':
                got[m.topic].add(msg.step)
            else:
                got[m.topic].add(_ns(msg.header.stamp))
    out, at_kills = {}, 0
    for t in seen:
        missing = seen[t] - got[t]
        step = (lambda k: k) if t == '/pipe/state' else (lambda ns: ns // H_NS)
        dying = {s for s in missing for exe, k in obs.kills
                 if exe == _OWNER[t] and k - _KILL_WINDOW[0] <= step(s) <= k + _KILL_WINDOW[1]}
        at_kills += len(dying)
        out[t] = len(missing - dying)
    out['at_kills'] = at_kills
    return out


def run_mode(name, counts, domain, respawn_delay_s, keep, hog, label=None):
    from skintrace_infra.ros_domains import ros_env
    mode, rtf = MODES[name]
    tag = label or name
    env = ros_env(domain)
    work = tempfile.mkdtemp(prefix=f'skintrace-faults-{name}-')
    circ = Circuit(mode, rtf, env, work, domain, cancelled=STOP.is_set)
    session = circ.session
    obs = None
    rows, stops, lost, error = [], {}, {}, ''
    wall_per_sample = H_S / rtf if mode == 'realtime' else 0.002
    settle_timeout = 120.0 + 80 * wall_per_sample
    try:
        session.start()
        obs = Observer(session)
        from skintrace_bringup.graph import circuit_expectations
        # the observer's readers: one more subscriber of every topic it takes
        expect = {t: (p, s + 1) for t, (p, s) in circuit_expectations(recording=True).items()
                  if t != 'pipe/temperature'}
        session.base_expectations = expect
        session.wait_ready(180.0)
        session.release(temperature_subscribers=2)
        # the graph starts unloaded; every fault and the final stop run under the hog
        obs.wait(lambda: obs.in_band(3) and obs.newest() > 20, settle_timeout, 'a settled loop')
        if hog is not None:
            hog.__enter__()
        plan = []
        for i in range(max(counts.values(), default=0)):
            plan += [f for f in FAULTS if i < counts[f]]
        for kind in plan:
            rows.append(run_fault(kind, circ, obs, mode, rtf, settle_timeout, respawn_delay_s))
            r = rows[-1]
            print(f'  {tag} {kind}: peak {r["peak_c"]:.3f} C, trip {r["trip"]}, recover '
                  f'{r["recover_s"]} s, 0 Hz after {r["zero_hz_after_periods"]} periods',
                  file=sys.stderr, flush=True)
    except Exception as exc:   # noqa: BLE001 - reported in the table, the run goes on
        error = f'{type(exc).__name__}: {exc}'
        print(f'  {tag}: {error}', file=sys.stderr, flush=True)
        # where every node is now: each dumps its threads' Python stacks into its log
        # (SIGUSR1, faulthandler: skintrace_infra.node_main.enable_stack_dump)
        for p in circ.procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGUSR1)
    finally:
        t_end = time.monotonic() + 2.0
        while obs is not None and time.monotonic() < t_end:
            obs.spin()
        stops = circ.stop_all()
        if hog is not None:
            hog.__exit__(None, None, None)
        try:
            lost = _lost(circ.bag, obs) if obs is not None else {'error': 'no observer'}
        except Exception as exc:   # noqa: BLE001
            lost = {'error': f'{type(exc).__name__}: {exc}'}
        session.close()
        bad_stop = {exe: rc for exe, (t, rc) in stops.items() if rc != 0 or t > 2.0}
        for exe in bad_stop:   # a node that did not stop cleanly: say why, from its log
            try:
                with open(circ.log_path(exe), errors='replace') as fh:
                    tail = fh.read()[-1500:]
            except OSError:
                tail = '(no log)'
            print(f'  {tag}: {exe} stopped with {stops[exe]}; its log ends:\n{tail}',
                  file=sys.stderr, flush=True)
        # the logs of a failed mode are what explains it
        keep = keep or bool(error) or bool(bad_stop)
        if not keep:
            shutil.rmtree(work, ignore_errors=True)
        else:
            print(f'  {tag}: logs and bag kept in {work}', file=sys.stderr, flush=True)
    return {'mode': name, 'rows': rows, 'stops': stops, 'lost': lost, 'error': error,
            'workdir': work if keep else None}


def run_mode_parallel(name, counts, domain, respawn_delay_s, keep, hog, circuits):
    """:func:`run_mode` on ``circuits`` circuits at once (domains ``domain`` ..
    ``domain + circuits - 1``), the faults shared out over them and one CPU hog for
    all; the result is one mode's, every row and stop labelled with its circuit.

    Why: at 1x real time one fault cycle takes minutes of wall time (a restart and
    the recovery to the band, up to 400 s of sim time), so the issue's counts on one
    circuit would take hours; side by side, each circuit loads the machine little
    (a sample per 10 s) and every fault still runs in real time under the hog."""
    if circuits <= 1:
        return run_mode(name, counts, domain, respawn_delay_s, keep, hog)
    shared = SharedHog(hog, circuits) if hog is not None else None
    results = [None] * circuits

    def work(i, share):
        results[i] = run_mode(name, share, domain + i, respawn_delay_s, keep, shared,
                              label=f'{name}#{i}')

    threads = [threading.Thread(target=work, args=(i, share), name=f'circuit{i}')
               for i, share in enumerate(split_counts(counts, circuits))]
    for t in threads:
        t.start()
    try:
        for t in threads:
            t.join()
    except KeyboardInterrupt:
        STOP.set()          # the circuits stop their nodes and the hog, then we go
        for t in threads:
            t.join()
        raise
    rows, stops, lost, errors = [], {}, {}, []
    for i, res in enumerate(results):
        if res is None:
            errors.append(f'circuit {i}: no result')
            continue
        rows += [dict(r, circuit=i) for r in res['rows']]
        stops.update({f'{exe}#{i}': v for exe, v in res['stops'].items()})
        if not isinstance(res['lost'], dict) or 'error' in res['lost']:
            lost = {'error': f'circuit {i}: {res["lost"]}'}
        elif 'error' not in lost:
            for t, v in res['lost'].items():
                lost[t] = lost.get(t, 0) + v
        if res['error']:
            errors.append(f'circuit {i}: {res["error"]}')
    return {'mode': name, 'rows': rows, 'stops': stops, 'lost': lost, 'error': '; '.join(errors),
            'workdir': None, 'circuits': circuits}


def verdicts(res):
    """Per-target pass/fail over one mode's result."""
    rows = res['rows']
    v = {}
    v['excursion_le_2K'] = all(r['excursion_k'] <= 2.0 for r in rows)
    v['no_trip'] = not any(r['trip'] for r in rows)
    v['zero_hz_within_2_periods'] = all(r['zero_hz_after_periods'] <= 2 for r in rows)
    v['recovered_within_400s'] = all(r['recover_s'] is not None and r['recover_s'] <= 400.0
                                     for r in rows)
    lost = res['lost']
    v['no_sample_lost'] = isinstance(lost, dict) and 'error' not in lost and \
        lost.get('/pipe/state', 1) == 0 and lost.get('/ladrc_controller/state', 1) == 0 and \
        lost.get('/heating/power', 1) == 0
    v['stop_within_2s'] = bool(res['stops']) and all(t <= 2.0 and rc == 0
                                                     for t, rc in res['stops'].values())
    v['every_restart_back'] = not any(r.get('not_back') for r in rows)
    lim = [r for r in rows if r['fault'] in LIMITER_FAULTS]
    if lim:
        v['limiter_acts_in_time'] = all(
            r['limiter_periods'] is not None
            and r['limiter_periods'] <= LIMITER_TARGET_PERIODS[r['fault']] for r in lim)
    v['ran'] = not res['error'] and bool(rows)
    return v


def _stop_on_sigterm(signum, frame):
    """SIGTERM (a test's timeout, `kill`) unwinds like ^C: the finally blocks stop the
    circuit's nodes and the hog (they run in their own sessions and would outlive us).
    SIGINT is installed explicitly too: started as a background job of a script, the
    campaign inherits SIGINT ignored, and Python then installs no handler of its own."""
    raise KeyboardInterrupt(f'signal {signum}')


def main(argv=None):
    signal.signal(signal.SIGTERM, _stop_on_sigterm)
    signal.signal(signal.SIGINT, _stop_on_sigterm)
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--quick', action='store_true',
                    help='one mode (rt50): a controller kill, a link cut, a sensor failure, '
                         'under the hog (make test)')
    ap.add_argument('--modes', default=None, help='comma list of ' + ', '.join(MODES))
    ap.add_argument('--kills', type=int, default=20, help='kill cycles per process')
    ap.add_argument('--cuts', type=int, default=10)
    ap.add_argument('--sensor-failures', type=int, default=10)
    ap.add_argument('--limiter-faults', type=int, default=5,
                    help='cycles of each fault the limiter answers (' + ', '.join(LIMITER_FAULTS)
                         + ')')
    ap.add_argument('--respawn-delay-s', type=float, default=0.5)
    ap.add_argument('--rt1-cycles', type=int, default=20,
                    help='at most this many cycles of each fault at 1x real time (a cycle takes '
                         'minutes of wall time there)')
    ap.add_argument('--rt1-circuits', type=int, default=10,
                    help='circuits side by side at 1x real time (see --circuits): the full '
                         'counts in under an hour')
    ap.add_argument('--faults', default=None, help='comma list of ' + ', '.join(FAULTS))
    ap.add_argument('--no-hog', action='store_true', help='without the CPU hog (for comparison)')
    ap.add_argument('--domain', type=int, default=int(os.environ.get('ROS_DOMAIN_ID', '0') or 0) or 90)
    ap.add_argument('--keep', action='store_true', help='keep the bags and logs')
    ap.add_argument('--circuits', type=int, default=1,
                    help='run each mode but rt1 on this many circuits side by side (domains '
                         '--domain and up), the faults shared out over them, one hog for all')
    args = ap.parse_args(argv)
    if args.quick:
        modes = (args.modes or 'rt50').split(',')
        counts = dict.fromkeys(FAULTS, 1)
        # the slowest restarts; the full campaign covers them; the limiter's faults run in
        # their own quick run (--quick --faults kill_limiter,...: tests/test_bench_faults_limiter.py)
        counts['kill_plant'] = counts['kill_commander'] = 0
        counts.update(dict.fromkeys(LIMITER_FAULTS, 0))
    else:
        modes = (args.modes or ','.join(MODES)).split(',')
        counts = {'kill_controller': args.kills, 'kill_commander': args.kills,
                  'kill_plant': args.kills, 'link_cut': args.cuts,
                  'sensor_failure': args.sensor_failures,
                  **dict.fromkeys(LIMITER_FAULTS, args.limiter_faults)}
    if args.faults:
        chosen = args.faults.split(',')
        bad = [f for f in chosen if f not in FAULTS]
        if bad:
            ap.error(f'unknown fault {bad[0]!r}: one of {", ".join(FAULTS)}')
        counts = {f: (n if f in chosen else 0) for f, n in counts.items()}
        if args.quick:
            counts.update({f: 1 for f in chosen})
    for m in modes:
        if m not in MODES:
            ap.error(f'unknown mode {m!r}: one of {", ".join(MODES)}')
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    results = []
    t0 = time.monotonic()
    per_mode = {m: (counts if m != 'rt1' or args.quick else
                    {f: min(n, args.rt1_cycles) for f, n in counts.items()}) for m in modes}
    hog = Hog() if not args.no_hog else None

    def circuits_of(m):
        return 1 if args.quick else (args.rt1_circuits if m == 'rt1' else args.circuits)
    for m in modes:
        results.append(run_mode_parallel(m, per_mode[m], args.domain, args.respawn_delay_s,
                                         args.keep, hog, circuits_of(m)))
    ok = True
    lines = ['## Fault campaign (bench_faults.py)', '',
             f'{"Quick run" if args.quick else "Campaign"} (graph started unloaded; faults and the final SIGINT stop) under a CPU hog on '
             f'{hog.n if hog else 0} cores, paper circuit, setpoint {SETPOINT_C:g} C, '
             f'respawn delay {args.respawn_delay_s:g} s'
             + ''.join(f', {m}: {circuits_of(m)} circuits side by side (domains {args.domain}-'
                       f'{args.domain + circuits_of(m) - 1}; the faults shared out over them)'
                       for m in modes if circuits_of(m) > 1) + '. Excursion = largest true temperature '
             'above the setpoint from the fault until back in the 2 % band; recovery = sim time '
             'from the end of the fault (the restarted process back in the loop) to 3 samples in the '
             'band; command age = the largest age, in sample periods, of the command behind an '
             'interval the converter heated in (target <= 2: at 0 Hz within 2 periods of losing '
             'its controller).', '',
             '| mode | fault | n | max excursion [K] | trips | max command age [periods] | '
             'max recovery [s sim] | failed runs (not recovered, or a restarted process not '
             'back within 180 s) |',
             '| --- | --- | --- | --- | --- | --- | --- | --- |']
    summary = {}
    for res in results:
        v = verdicts(res)
        ok &= all(v.values())
        summary[res['mode']] = {'verdicts': v, 'lost': res['lost'], 'error': res['error'],
                                'stops_s': {k: t for k, (t, _) in res['stops'].items()},
                                'stop_codes': {k: rc for k, (_, rc) in res['stops'].items()},
                                'faults': {}}
        for f in FAULTS:
            rs = [r for r in res['rows'] if r['fault'] == f]
            if not rs:
                continue
            exc = max(r['excursion_k'] for r in rs)
            zs = [r['zero_hz_after_periods'] for r in rs if r['zero_hz_after_periods'] is not None]
            rec = [r['recover_s'] for r in rs]
            bad = sum(1 for r in rs if r['recover_s'] is None or r.get('not_back'))
            rec_max = max((r for r in rec if r is not None), default=None)
            lines.append(f'| {res["mode"]} | {f} | {len(rs)} | {exc:+.3f} | '
                         f'{sum(r["trip"] for r in rs)} | {max(zs) if zs else "n/a"} | '
                         f'{"n/a" if rec_max is None else f"{rec_max:.0f}"} | {bad} |')
            summary[res['mode']]['faults'][f] = {'n': len(rs), 'max_excursion_k': exc,
                                                 'trips': sum(r['trip'] for r in rs),
                                                 'max_zero_hz_periods': max(zs) if zs else None,
                                                 'max_recover_s': rec_max, 'not_recovered': bad,
                                                 'not_back': sum(bool(r.get('not_back'))
                                                                 for r in rs)}
            if f in LIMITER_FAULTS:
                lp = [r['limiter_periods'] for r in rs]
                summary[res['mode']]['faults'][f]['limiter_periods'] = lp
                lines.append(f'|   | {f}: limiter acted after {lp} sample periods (target '
                             f'<= {LIMITER_TARGET_PERIODS[f]}) | | | | | | |')
    lines += ['', 'Samples lost from the bag: per topic, of processes that stayed alive; '
              "'at_kills' = samples of a killed publisher within 3 samples before (1 after) "
              'its SIGKILL, which may die with it (not counted against the target).',
              '', '| mode | samples lost from the bag | slowest stop after SIGINT [s] | '
              'exit codes at the stop | targets missed | error |',
              '| --- | --- | --- | --- | --- | --- |']
    for res in results:
        v = summary[res['mode']]['verdicts']
        stops = res['stops']
        slow = max((t for t, _ in stops.values()), default=math.nan)
        missed = ', '.join(k for k, ok_ in v.items() if not ok_) or 'none'
        codes = {exe: rc for exe, (_, rc) in stops.items()}
        lines.append(f'| {res["mode"]} | {res["lost"]} | {slow:.2f} | {codes} | {missed} | '
                     f'{res["error"] or ""} |')
    lines += ['', f'All targets met: {"yes" if ok else "no"} ({time.monotonic() - t0:.0f} s wall).']
    print('\n'.join(lines))
    print(json.dumps({'ok': ok, 'quick': args.quick, 'modes': summary}, default=str))
    return 0 if ok else 1


if __name__ == '__main__':
    import benchlib
    # the quick version is a test (tests/test_bench_faults.py): it records no results
    sys.exit(benchlib.run(main, record='--quick' not in sys.argv))
