"""Hypothesis: malformed and extreme temperature messages against a live
controller + commander. Whatever arrives (NaN, inf, huge or negative values,
stamps from 0 to near the end of int32 seconds, in any order, repeated), no node
dies, every power request and frequency command they publish is finite and
non-negative, and a fresh valid sample afterwards is still answered."""

import math

import pytest

rclpy = pytest.importorskip('rclpy')
pytest.importorskip('hypothesis')

from hypothesis import HealthCheck, given, settings, strategies as st  # noqa: E402
from sensor_msgs.msg import Temperature  # noqa: E402

from test_faults import Harness  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.graph, pytest.mark.slow]

temperatures = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                         st.floats(min_value=-300.0, max_value=400.0),
                         st.sampled_from([0.0, -0.0, 1e308, -1e308, 5e-324, 109.99, 110.0]))
stamps = st.tuples(st.integers(min_value=0, max_value=2**31 - 1001),
                   st.integers(min_value=0, max_value=999_999_999))
batches = st.lists(st.tuples(stamps, temperatures, st.floats(allow_nan=True)),
                   min_size=1, max_size=20)


@pytest.fixture(scope='module')
def live(tmp_path_factory):
    h = Harness(tmp_path_factory.mktemp('msgfuzz'))
    yield h
    assert h.close() == (0, 0), (h.ctl.output()[-3000:], h.cmd.output()[-3000:])


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(batch=batches)
def test_no_message_crashes_a_node_or_yields_a_bad_command(live, batch):
    for (sec, nsec), value, variance in batch:
        m = Temperature()
        m.header.stamp.sec, m.header.stamp.nanosec = sec, nsec
        m.temperature, m.variance = value, variance
        live.pub.publish(m)
        live.ex.spin_once(0.0)          # take what has arrived, do not wait
    for _ in range(10):                 # ~0.2 s for the answers; later ones are checked
        live.spin()                     # by the next example and the last test
    assert live.ctl.poll() is None, live.ctl.output()[-3000:]
    assert live.cmd.poll() is None, live.cmd.output()[-3000:]
    for p in live.power.values():
        assert math.isfinite(p.power_w) and p.power_w >= 0.0, p
    for f in live.freq.values():
        assert math.isfinite(f.frequency_hz) and 0.0 <= f.frequency_hz <= 300.0, f


def test_still_answers_after_the_fuzz(live):
    # a sample later than anything the fuzz could send is answered normally
    live.k = (2**31 - 1000) // 10
    power, freq, state = live.sample(70.0)
    assert math.isfinite(freq.frequency_hz) and state.mode in ('run', 'safe_hold', 'tripped')
    # and every answer to the fuzz, also those that came after its last example's checks
    for p in live.power.values():
        assert math.isfinite(p.power_w) and p.power_w >= 0.0, p
    for f in live.freq.values():
        assert math.isfinite(f.frequency_hz) and 0.0 <= f.frequency_hz <= 300.0, f
