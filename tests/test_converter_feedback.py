"""Converter feedback at node level (separate processes, lockstep, pipe starting at
the setpoint): the controller does not act on a sample before the path to the
converter is matched both ways (ControllerState mode 'wait_link', WARN on
/diagnostics); a SIGKILLed controller that is started again starts from the
power the converter reports applied (/heating/applied), so its first request is
that power and the pipe stays at the setpoint; the plant reports every interval
it applied."""

import signal

import pytest

rclpy = pytest.importorskip('rclpy')
pytest.importorskip('diagnostic_msgs.msg', reason='diagnostic_msgs is not installed '
                    '(requirements/ros.in: ros-jazzy-diagnostic-msgs)')

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from skintrace_bringup.graph import STATE_READER_QOS as STATE_QOS  # noqa: E402  (every sample)
from skintrace_infra.stamps import time_to_ns  # noqa: E402
from skintrace_msgs.msg import AppliedHeating, ControllerState, HeatingPower, PlantState  # noqa: E402

from rosgraph import NodeProcess, fresh_domain_id, ros_env, wait_for  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.graph, pytest.mark.slow]
H_NS = 10_000_000_000
SETPOINT = 80.0


def steady_power_w():
    from skintrace_plant.presets import get_preset
    from skintrace_plant.simulator import DISTURBANCE_COEFFS
    p = get_preset('paper')
    m = p.discrete_model(p.nominal_velocity_m_s, 10.0)
    return SETPOINT / (m.b1 / (1.0 + m.a1) * sum(DISTURBANCE_COEFFS))


def test_wait_link_then_controller_restart_from_converter_power(tmp_path):
    did = fresh_domain_id()
    env = ros_env(did)
    p_ss = steady_power_w()
    plant = NodeProcess('skintrace_plant', 'pipe_plant', env, tmp_path, params=dict(
        disturbance='input', resume_step=0, resume_temperature_c=SETPOINT,
        resume_power_w=p_ss, min_temperature_subscribers=1, republish_period_s=0.2))
    ctl_params = dict(converter_feedback='converter', use_sim_time=True)
    ctl = NodeProcess('skintrace_control', 'ladrc_controller', env, tmp_path, params=ctl_params,
                      name='ladrc_controller')
    cmd = restarted = None
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=did)
    node = rclpy.create_node('feedback_tester', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    states, applied, powers, ctl_states, diags = {}, {}, {}, [], []
    node.create_subscription(PlantState, '/pipe/state',
                             lambda m: states.__setitem__(m.step, m), STATE_QOS)
    node.create_subscription(AppliedHeating, '/heating/applied',
                             lambda m: applied.__setitem__((m.step, m.sample_period_s > 0), m),
                             STATE_QOS)
    node.create_subscription(HeatingPower, '/heating/power',
                             lambda m: powers.__setitem__(time_to_ns(m.header.stamp), m), STATE_QOS)
    node.create_subscription(ControllerState, '/ladrc_controller/state', ctl_states.append,
                             STATE_QOS)
    node.create_subscription(DiagnosticArray, '/diagnostics', diags.append, 10)
    spin = lambda: ex.spin_once(0.02)  # noqa: E731

    def diag(name):
        return [s for a in diags for s in a.status if s.name == name]
    try:
        # 1. no commander: the controller takes samples but does not act on them
        wait_for(lambda: any(s.mode == 'wait_link' for s in ctl_states), 90.0, spin=spin,
                 what="the controller's wait_link state")
        w = next(s for s in ctl_states if s.mode == 'wait_link')
        assert not w.link_ready and w.converter_feedback
        assert not powers, 'a power request before the commander was matched'
        wait_for(lambda: any(s.level == b'\x01' and 'converter' in s.message
                             for s in diag('ladrc_controller: circuit main')), 30.0, spin=spin,
                 what='a WARN status of the controller on /diagnostics')
        # 2. the commander comes: the loop runs, from the converter's idle state (0 W)
        cmd = NodeProcess('skintrace_control', 'frequency_commander', env, tmp_path,
                          params=dict(use_sim_time=True))
        wait_for(lambda: len(states) >= 60, 180.0, spin=spin, what='60 samples of the loop')
        first = next(s for s in ctl_states if s.mode == 'run')
        assert first.link_ready and first.converter_feedback
        assert first.applied_power_w == 0.0            # the converter was idle
        # every interval the plant applied is reported, with the power PlantState has
        wait_for(lambda: all((k, True) in applied for k in range(50)), 10.0, spin=spin,
                 what="the converter's reports of intervals 0-49")
        for k in range(50):
            rep = applied[(k, True)]
            assert rep.power_w == pytest.approx(states[k].applied_power_w, rel=0, abs=1e-9)
            assert rep.frequency_hz == pytest.approx(states[k].frequency_hz, abs=1e-12)
            assert rep.command_received and time_to_ns(rep.header.stamp) == k * H_NS
        near = lambda: abs(states[max(states)].true_temperature_c - SETPOINT) <= 0.02 * SETPOINT  # noqa: E731
        wait_for(near, 120.0, spin=spin, what='the loop within 2 % of the setpoint')
        # 3. SIGKILL the controller at steady state, start a new one
        ctl.proc.send_signal(signal.SIGKILL)
        ctl.proc.wait(10)
        k_kill = max(states)
        # (its report and its state travel on different topics: either may come first)
        wait_for(lambda: (k_kill, True) in applied, 10.0, spin=spin,
                 what=f"the converter's report of interval {k_kill}")
        p_conv = applied[(k_kill, True)].power_w
        n_before = len(ctl_states)
        # the same node name (a restart as respawn does it: its state on the same topic)
        restarted = NodeProcess('skintrace_control', 'ladrc_controller', env, tmp_path,
                                params=ctl_params, name='ladrc_controller',
                                log_name='ladrc_controller_restart')
        # the new process itself has run (its start line in its own log): the states
        # judged below are then its own
        wait_for(lambda: 'mode init -> run' in restarted.output() or restarted.poll() is not None,
                 120.0, spin=spin, what=lambda: 'the restarted controller to run (its log: '
                 f'{restarted.output()[-500:]!r})')
        assert restarted.poll() is None, restarted.output()[-3000:]
        wait_for(lambda: max(states) >= k_kill + 40, 180.0, spin=spin,
                 what='40 samples after the restart')
        # the new controller's state reaches this reader only once discovery has matched
        # them, which under load can come after those 40 lockstep samples (seen in make
        # test -n 2: no 'run' state yet, 'min() arg is an empty sequence')
        # (the killed controller's last states may still arrive after n_before: the new
        # controller's are those of samples after k_kill, which the old one never saw)
        def new_run():
            return [s for s in ctl_states[n_before:] if s.mode == 'run'
                    and time_to_ns(s.header.stamp) > k_kill * H_NS]
        wait_for(lambda: new_run(), 60.0, spin=spin,
                 what="the restarted controller's state in mode run")
        new_run = new_run()
        r0 = min(new_run, key=lambda s: time_to_ns(s.header.stamp))
        # the restart started from what the converter reported (not 0 W, not a guess)
        assert r0.converter_feedback and r0.link_ready
        assert r0.power_w == pytest.approx(p_conv, rel=0.03), (r0.power_w, p_conv)
        after = [states[k].true_temperature_c for k in states if k > k_kill]
        assert max(after) <= SETPOINT + 0.05, max(after)
        assert min(after) >= SETPOINT - 0.02 * SETPOINT, min(after)
        # the restarted controller's first status (STALE: no sample yet, at its start) can
        # be the newest here: its next comes with the diagnostics' wall-clock period, and
        # the 40 lockstep samples above can take less (seen once in a fresh-clone make test)
        wait_for(lambda: diag('ladrc_controller: circuit main')[-1].level == b'\x00', 15.0,
                 spin=spin, what=lambda: "the restarted controller's status OK (newest: "
                 f"{[(s.level, s.message) for s in diag('ladrc_controller: circuit main')[-3:]]})")
        ok = diag('ladrc_controller: circuit main')
        values = {kv.key: kv.value for kv in ok[-1].values}
        assert values['mode'] == 'run' and values['alarm'] == 'none'
        assert float(values['setpoint_c']) == SETPOINT
        # the plant's and the commander's statuses come at least once a second (wall
        # clock); this reader is spun between lockstep floods and, under load, can have
        # matched their /diagnostics writers late (seen once in a full run: none yet here)
        seen = lambda: {s.name for a in diags for s in a.status}  # noqa: E731
        wait_for(lambda: {'pipe_plant: circuit main',
                          'frequency_commander: circuit main'} <= seen(), 15.0, spin=spin,
                 what=lambda: f'the plant and commander on /diagnostics (seen: {sorted(seen())})')
    finally:
        codes = {}
        for name, p in (('restarted', restarted), ('cmd', cmd), ('plant', plant)):
            if p is not None:
                codes[name] = p.stop(timeout_s=2.0)   # every node stops within 2 s of SIGINT
        ctl.stop(timeout_s=2.0)
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    assert codes == {'restarted': 0, 'cmd': 0, 'plant': 0}, codes
