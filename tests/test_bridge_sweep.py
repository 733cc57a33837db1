"""A few seeds of the compound-fault sweep (heater gaps, late restart requests and
controller kills, in-process: :mod:`skintrace_control.compound_faults`, swept by
bench/bench_bridge_sweep.py) stay within setpoint + 2 K, also at flows the
controller was not designed for. Seeds 16 and 31 are among the sweep's worst at
0.5 and 0.3 m/s."""

import pytest

from skintrace_control.compound_faults import SETPOINT_C, compound_fault_peak_c


@pytest.mark.parametrize('seed, flow', [(16, 0.5), (31, 0.3), (25, 0.3), (30, 0.8)])
def test_compound_faults_stay_within_setpoint_plus_2k(seed, flow):
    peak = compound_fault_peak_c(seed, flow_velocity_m_s=flow)
    assert peak <= SETPOINT_C + 2.0, peak
    # and the loop heats: a loop that never reached the setpoint would pass the bound above
    assert peak >= SETPOINT_C - 0.5, peak
