"""A respawned node keeps what the operator set at run time: the setpoint set to 60 C,
the controller SIGKILLed, the respawned one runs at 60 C (restored from its
parameter_store, the log says so), not at the parameter file's 80 C."""

import os
import signal

import pytest

rclpy = pytest.importorskip('rclpy', reason='rclpy (ROS 2) is not installed: respawn '
                                            'parameter test NOT RUN')

from skintrace_bringup.cli.up import give_parameter_stores  # noqa: E402
from skintrace_bringup.graph import ParamClient, circuit_expectations  # noqa: E402
from skintrace_bringup.graph_session import GraphSession  # noqa: E402
from skintrace_bringup.launch_file import load, resolve_launch_path  # noqa: E402
from skintrace_infra.params import load_store  # noqa: E402

from rosgraph import fresh_domain_id, ros_env, wait_for  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.graph, pytest.mark.slow]


def test_a_respawned_controller_restores_the_run_time_setpoint(tmp_path):
    did = fresh_domain_id()
    logs = str(tmp_path / 'logs')
    specs, _ = load(resolve_launch_path('paper.launch.yaml'),
                    {'duration_s': '0.0', 'mode': 'realtime', 'real_time_factor': '20.0',
                     'start_paused': 'true'})
    give_parameter_stores(specs, logs)
    store = next(s.params['parameter_store'] for s in specs
                 if s.executable == 'ladrc_controller')
    expect = {t: v for t, v in circuit_expectations(recording=False).items()
              if t != 'pipe/temperature'}
    session = GraphSession(specs, [{'namespace': '', 'recording': False}], logs,
                           env=ros_env(did), domain_id=did, expectations=expect)
    with session:
        node, ex = session.monitor.node, session.monitor.ex
        # the group's poll is what respawns a process that died (as up's run loop does)
        spin = lambda: (ex.spin_once(0.02), session.group.poll())  # noqa: E731
        session.wait_ready(60.0)
        session.release()
        client = ParamClient(node, ex, '/ladrc_controller', timeout_s=20.0)
        assert client.set({'setpoint_c': 60.0})['setpoint_c'] == (True, '')
        assert load_store(store) == {'setpoint_c': 60.0}
        group = session.group
        ctl = group.find('ladrc_controller')
        group.kill(ctl, signal.SIGKILL)
        wait_for(lambda: group.restarts().get('ladrc_controller') == 1, 30.0, spin=spin,
                 what='the controller to be respawned')
        seen = []

        def respawned_setpoint():
            # the dead process's services can still look ready for a moment: ask again
            try:
                seen.append(ParamClient(node, ex, '/ladrc_controller', timeout_s=2.0)
                            .get(['setpoint_c'])['setpoint_c'])
            except TimeoutError:
                return False
            return seen[-1] is not None
        wait_for(respawned_setpoint, 60.0, spin=spin, what='the respawned controller')
        assert seen[-1] == 60.0, seen
    log = open(os.path.join(logs, 'ladrc_controller.log'), encoding='utf-8',
               errors='replace').read()
    assert f'restored from {store} the run-time parameters setpoint_c=60' in log, log[-3000:]
