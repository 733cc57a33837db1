"""Every node declares from its schema: a bad start-up value is one line and exit
code 2 (plant, controller, commander, bag recorder and player, through the shared
run_node), the descriptors carry ranges and choices, and a rejected set keeps the
old value and says why."""

import pytest

rclpy = pytest.importorskip('rclpy', reason='rclpy (ROS 2) is not installed: node parameter '
                                            'tests NOT RUN')

from rosgraph import NodeProcess, fresh_domain_id, ros_env  # noqa: E402

pytestmark = [pytest.mark.ros]

CASES = [
    # a typo in a read-only choice: the plant must not silently run real time
    ('skintrace_plant', 'pipe_plant', {'mode': 'lockstp'},
     ["pipe_plant: error: parameter mode: must be one of lockstep, realtime, got 'lockstp'"]),
    ('skintrace_control', 'ladrc_controller', {'safe_mode': 'hld'},
     ['ladrc_controller: error: parameter safe_mode: must be one of hold, zero']),
    ('skintrace_control', 'frequency_commander', {'inverse': 'exact'},
     ['frequency_commander: error: parameter inverse: must be one of model, paper_printed']),
    ('skintrace_bringup', 'bag_player', {'input_dir': '/nonexistent', 'pace_by': 'stamp'},
     ['bag_player: error: parameter pace_by: must be one of log_time, header_stamp']),
    # out of the descriptor's range: rclpy's reason, in one line
    ('skintrace_bringup', 'bag_recorder', {'chunk_size_bytes': 10},
     ['bag_recorder: error:', 'chunk_size_bytes', 'Min: 64']),
    ('skintrace_bringup', 'bag_player', {'input_dir': '/nonexistent', 'rate': 0.0},
     ['bag_player: error:', 'rate']),
    # the field bridges: a profile that does not exist, a drive scaled below f_max, a typo
    ('skintrace_field', 'converter_bridge', {'profile': 'nope'},
     ["converter_bridge: error: unknown profile 'nope'"]),
    ('skintrace_field', 'converter_bridge', {'profile': 'abb_drives', 'f_max_hz': 400.0},
     ['converter_bridge: error:', 'scaling_hz 300 Hz is below f_max_hz 400 Hz']),
    ('skintrace_field', 'temperature_bridge', {'voting': 'mean'},
     ['temperature_bridge: error: parameter voting: must be one of median, 2oo3']),
]


@pytest.mark.parametrize('pkg, exe, params, said', CASES,
                         ids=[f'{c[1]}-{next(iter(c[2]))}' for c in CASES])
def test_a_bad_start_up_value_is_one_line_and_exit_2(tmp_path, pkg, exe, params, said):
    node = NodeProcess(pkg, exe, ros_env(fresh_domain_id()), tmp_path, params=params)
    code = node.wait(60.0)
    out = node.output()
    node.stop()
    assert code == 2, out
    assert 'Traceback' not in out, out
    errors = [line for line in out.splitlines() if ': error:' in line]
    assert len(errors) == 1, out
    for words in said:
        assert words in errors[0], out


def test_descriptors_and_a_rejected_set_keep_the_old_value():
    from rcl_interfaces.msg import ParameterType
    from rclpy.parameter import Parameter
    from skintrace_plant.plant_node import PipePlant
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=fresh_domain_id())
    try:
        node = PipePlant(context=ctx, parameter_overrides=[Parameter('paused', value=True)])
        try:
            d = node.describe_parameter('mode')
            assert d.read_only and d.type == ParameterType.PARAMETER_STRING
            assert d.additional_constraints == 'one of: lockstep, realtime'
            r = node.describe_parameter('flow_velocity_m_s').floating_point_range[0]
            assert (r.from_value, r.to_value) == (0.0, 5.0)
            # the paper plant cannot model zero flow: the plant refuses it, saying why
            for value, words in ((float('nan'), 'out of range'), (9.0, 'out of range'),
                                 (0.0, 'does not hold at zero flow'),
                                 (0.01, 'must be >= 0.05 m/s')):
                res = node.set_parameters([Parameter('flow_velocity_m_s', value=value)])[0]
                assert not res.successful and words in res.reason.lower(), res.reason
                assert node.get_parameter('flow_velocity_m_s').value == 0.5
            res = node.set_parameters([Parameter('flow_velocity_m_s', value=1.0)])[0]
            assert res.successful and node.get_parameter('flow_velocity_m_s').value == 1.0
            res = node.set_parameters([Parameter('mode', value='realtime')])[0]
            assert not res.successful and 'read-only' in res.reason
        finally:
            node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)


def test_a_plant_that_holds_at_zero_flow_takes_a_live_zero_flow():
    """flow_velocity_m_s := 0 on the 'pipeline' plant: accepted, and its simulator
    runs on at zero flow (the flow meter reads 0); the flow comes back the same way."""
    from rclpy.parameter import Parameter
    from skintrace_plant.plant_node import PipePlant
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=fresh_domain_id())
    try:
        node = PipePlant(context=ctx, parameter_overrides=[
            Parameter('paused', value=True), Parameter('preset', value='pipeline')])
        try:
            res = node.set_parameters([Parameter('flow_velocity_m_s', value=0.0)])[0]
            assert res.successful, res.reason
            assert node.get_parameter('flow_velocity_m_s').value == 0.0
            assert node.sim.flow_reading()['velocity_m_s'] == 0.0
            res = node.set_parameters([Parameter('flow_velocity_m_s', value=-0.1)])[0]
            assert not res.successful and node.get_parameter('flow_velocity_m_s').value == 0.0
            res = node.set_parameters([Parameter('flow_velocity_m_s', value=0.5)])[0]
            assert res.successful and node.sim.flow_reading()['velocity_m_s'] == 0.5
        finally:
            node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
