"""The controller's safety envelope on the parameter services (what ros2 param,
Foxglove and ./skintrace param set call): a set that breaks a rule is refused,
names the rule and keeps the old value; a start outside it is one line, exit 2."""

import pytest

rclpy = pytest.importorskip('rclpy', reason='rclpy (ROS 2) is not installed: envelope graph '
                                            'tests NOT RUN')

from rosgraph import NodeProcess, fresh_domain_id, ros_env, run_cli  # noqa: E402

pytestmark = [pytest.mark.ros]


def test_a_set_that_breaks_the_envelope_keeps_the_old_value():
    from rclpy.parameter import Parameter
    from skintrace_control.controller_node import HeatingController
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=fresh_domain_id())
    try:
        node = HeatingController(context=ctx)
        try:
            res = node.set_parameters([Parameter('setpoint_c', value=120.0)])[0]
            assert not res.successful
            assert res.reason.startswith('rule alarm_band_below_trip: '), res.reason
            assert '135 C must lie below trip_c (110 C)' in res.reason
            assert node.get_parameter('setpoint_c').value == 80.0
            assert node.core.setpoint_param_c == 80.0 and node.core.loop.setpoint_c == 80.0
            res = node.set_parameters([Parameter('power_max_w', value=0.0)])[0]
            assert not res.successful and 'rule power_limits_ordered' in res.reason
            assert node.get_parameter('power_max_w').value > 0.0
            res = node.set_parameters([Parameter('setpoint_c', value=90.0)])[0]
            assert res.successful and node.core.loop.setpoint_c == 90.0
        finally:
            node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)


def test_a_start_outside_the_envelope_is_one_line_and_exit_2(tmp_path):
    node = NodeProcess('skintrace_control', 'ladrc_controller', ros_env(fresh_domain_id()),
                       tmp_path, params={'setpoint_c': 100.0, 'trip_c': 105.0})
    code = node.wait(60.0)
    out = node.output()
    node.stop()
    assert code == 2, out
    assert 'Traceback' not in out, out
    errors = [line for line in out.splitlines() if ': error:' in line]
    assert len(errors) == 1 and 'rule alarm_band_below_trip' in errors[0], out



def test_an_exciter_start_outside_its_envelope_names_the_rule():
    from rclpy.parameter import Parameter
    from skintrace_control.exciter_node import Exciter
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=fresh_domain_id())
    try:
        with pytest.raises(ValueError, match='rule limit_above_setpoint: max_temperature_c '
                                             r'\(90 C\) must lie above setpoint_c \(95 C\)'):
            Exciter(context=ctx, parameter_overrides=[Parameter('setpoint_c', value=95.0)])
        Exciter(context=ctx).destroy_node()     # the defaults lie inside it
    finally:
        rclpy.try_shutdown(context=ctx)

def test_skintrace_param_set_is_refused_with_the_rule(tmp_path):
    env = ros_env(fresh_domain_id())
    node = NodeProcess('skintrace_control', 'ladrc_controller', env, tmp_path)
    try:
        res, _ = run_cli(['param', 'set', '/ladrc_controller', 'setpoint_c', '120',
                          '--timeout-s', '30'], env, timeout_s=90)
        assert res.returncode == 1, res.stdout + res.stderr
        assert 'rule alarm_band_below_trip' in res.stdout, res.stdout
        res, _ = run_cli(['param', 'get', '/ladrc_controller', 'setpoint_c', '--timeout-s',
                          '30'], env, timeout_s=90)
        assert res.returncode == 0 and res.stdout.strip() == '80.0', res.stdout + res.stderr
        # a name the node does not have: one line, no traceback, for get, set and describe
        for action in (['get'], ['set'], ['describe']):
            extra = ['1.0'] if action == ['set'] else []
            res, _ = run_cli(['param'] + action + ['/ladrc_controller', 'nonexistent'] + extra
                             + ['--timeout-s', '30'], env, timeout_s=90)
            assert res.returncode == 1 and 'Traceback' not in res.stderr, res.stderr
            assert res.stderr.strip() == ("skintrace param: /ladrc_controller has no "
                                          "parameter 'nonexistent'"), res.stderr
        res, _ = run_cli(['param', 'describe', '/ladrc_controller', 'setpoint_c',
                          '--timeout-s', '30'], env, timeout_s=90)
        assert 'type: double' in res.stdout, res.stdout
    finally:
        node.stop()
