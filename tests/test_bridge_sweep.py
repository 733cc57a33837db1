"""A few seeds of bench/bench_bridge_sweep.py (compound heater gaps, late restart
requests and controller kills, in-process) stay within setpoint + 2 K.

Before the three bridge changes of session 5 (a restart asked while bridging extends
the bridge; a bridge below the band when the dip is an earlier gap's; the heating
before a gap estimated from heated intervals only) the 40-seed sweep peaked at 88.8 C
(0.5 m/s), 93.9 C (0.3 m/s) and 87.7 C (0.8 m/s), with 28, 37 and 11 seeds above 82 C.
Seeds 16 and 31 were among the worst at 0.5 and 0.3 m/s."""

import os
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                                'bench'))

from bench_bridge_sweep import SETPOINT_C, scenario  # noqa: E402


@pytest.mark.parametrize('seed, flow', [(16, 0.5), (31, 0.3), (25, 0.3), (30, 0.8)])
def test_compound_faults_stay_within_setpoint_plus_2k(seed, flow):
    peak = scenario(seed, flow_velocity_m_s=flow)
    assert peak <= SETPOINT_C + 2.0, peak
