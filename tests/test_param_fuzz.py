"""Hypothesis against a live ladrc_controller: 1000 parameter sets through the
standard parameter services. Every set is either accepted (the node then reports
exactly the new values) or rejected with a reason (and every value stays what
it was); the node never dies. Values that are invalid by construction (NaN,
inf, negative bandwidths, min >= max, read-only names) must be rejected."""

import math

import pytest

rclpy = pytest.importorskip('rclpy')
hypothesis = pytest.importorskip('hypothesis')

from hypothesis import HealthCheck, given, settings, strategies as st  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from skintrace_bringup.graph import ParamClient  # noqa: E402

from rosgraph import NodeProcess, fresh_domain_id, ros_env, wait_for  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.graph, pytest.mark.slow]

DYNAMIC = ('omega_c', 'omega_o', 'b0', 'setpoint_c', 'power_min_w', 'power_max_w',
           'ramp_limit_w_per_s', 'applied_power_timeout_s')
READ_ONLY = ('order', 'controller_type', 'sample_period_s', 'tuning', 'trip_c', 'safe_mode')
NAMES = DYNAMIC + READ_ONLY

values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.floats(min_value=-10.0, max_value=100.0),
    st.floats(min_value=0.0, max_value=1e5),
    st.integers(min_value=-5, max_value=10),
    st.sampled_from(['ladrc', 'pid', '', 'x' * 50]),
    st.booleans(),
)
changes = st.dictionaries(st.sampled_from(NAMES), values, min_size=1, max_size=3)


@pytest.fixture(scope='module')
def live_controller(tmp_path_factory):
    did = fresh_domain_id()
    proc = NodeProcess('skintrace_control', 'ladrc_controller', ros_env(did),
                       tmp_path_factory.mktemp('fuzz'))
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=did)
    node = rclpy.create_node('param_fuzzer', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    client = ParamClient(node, ex, '/ladrc_controller', timeout_s=30.0)
    yield proc, client
    code = proc.stop()
    ex.shutdown()
    node.destroy_node()
    rclpy.try_shutdown(context=ctx)
    assert code == 0, proc.output()[-3000:]


def obviously_invalid(name, value):
    if name in READ_ONLY:
        return True
    if isinstance(value, (bool, str)):
        return True                       # wrong type for every dynamic parameter here
    x = float(value)
    if not math.isfinite(x):
        return True
    if name in ('omega_c', 'omega_o', 'b0') and x <= 0.0:
        return True
    if name in ('power_min_w', 'power_max_w', 'ramp_limit_w_per_s') and x < 0.0:
        return True
    return False


def coerce(value):
    # the parameters are doubles: an int is sent as a float (as `skintrace param set` does)
    return float(value) if isinstance(value, int) and not isinstance(value, bool) else value


#: the parameter values read after the last set of the previous example
_LAST = {}


@settings(max_examples=1000, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(change=changes)
def test_parameter_sets_accepted_exactly_or_rejected_with_reason(live_controller, change):
    proc, client = live_controller
    change = {k: coerce(v) for k, v in change.items()}
    # the values before this set: those read after the previous one (nothing else sets
    # this node's parameters; a third of the service calls less), read again when the
    # previous example did not get that far
    before = _LAST.pop('after', None) or client.get(NAMES)
    result = client.set(change)
    after = client.get(NAMES)
    _LAST['after'] = after
    assert proc.poll() is None, proc.output()[-3000:]
    for name, (ok, reason) in result.items():
        if ok:
            assert after[name] == change[name] or (
                isinstance(change[name], float) and math.isclose(after[name], change[name]))
        else:
            assert reason, (name, change[name])
            assert after[name] == before[name], (name, before[name], after[name])
        if obviously_invalid(name, change[name]):
            assert not ok, (name, change[name], reason)
    if after['power_max_w'] <= after['power_min_w']:
        pytest.fail(f'cross-check let power_max_w <= power_min_w through: {after}')
