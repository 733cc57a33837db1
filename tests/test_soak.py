"""Soak: 7 days of sim time in lockstep (60480 samples of 10 s) through the
three node processes. No clock drift (every PlantState stamp is exactly k h,
the last one 60479 h), no lost sample, and the resident memory of every node
grows by less than 10 % between 10 % and 95 % of the run."""

import os

import pytest

rclpy = pytest.importorskip('rclpy')

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from skintrace_bringup.graph import ParamClient, circuit_expectations, graph_ready  # noqa: E402
from skintrace_bringup.launch_file import load, resolve_launch_path  # noqa: E402
from skintrace_bringup.runner import ProcessGroup  # noqa: E402
from skintrace_msgs.msg import PlantState  # noqa: E402
from skintrace_infra.qos import STATE_QOS  # noqa: E402
from skintrace_infra.stamps import time_to_ns  # noqa: E402

from rosgraph import fresh_domain_id, ros_env, wait_for  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.graph, pytest.mark.slow]

SAMPLES = int(os.environ.get('SKINTRACE_SOAK_SAMPLES', 7 * 24 * 360))   # 60480
H_NS = 10_000_000_000


def rss_kib(pid):
    with open(f'/proc/{pid}/status') as fh:
        for line in fh:
            if line.startswith('VmRSS:'):
                return int(line.split()[1])
    raise RuntimeError(f'no VmRSS for {pid}')


def test_seven_days_lockstep_no_drift_no_leak(tmp_path):
    did = fresh_domain_id()
    specs, _ = load(resolve_launch_path('paper.launch.yaml'),
                    {'duration_s': repr(SAMPLES * 10.0), 'start_paused': 'true'})
    group = ProcessGroup(specs, ros_env(did), str(tmp_path)).start()
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=did)
    node = rclpy.create_node('soak_tester', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    count, bad_stamps, rss = [0], [], {}
    last = {}

    def on_state(m):
        if time_to_ns(m.header.stamp) != m.step * H_NS:
            bad_stamps.append((m.step, time_to_ns(m.header.stamp)))
        count[0] += 1
        last['m'] = m

    node.create_subscription(PlantState, '/pipe/state', on_state, STATE_QOS)
    spin = lambda: ex.spin_once(0.05)  # noqa: E731
    try:
        expect = circuit_expectations(recording=False)
        expect['pipe/state'] = (1, 1)
        wait_for(lambda: graph_ready(node, expect), 60.0, spin=spin, what='graph discovery')
        ParamClient(node, ex, '/pipe_plant', timeout_s=30).set({'paused': False})
        wait_for(lambda: count[0] >= SAMPLES // 10, 600.0, spin=spin, what='10 % of the soak')
        rss['early'] = {p.spec.label: rss_kib(p.popen.pid) for p in group.procs}
        wait_for(lambda: count[0] >= SAMPLES * 95 // 100, 1800.0, spin=spin,
                 what='95 % of the soak')
        rss['late'] = {p.spec.label: rss_kib(p.popen.pid) for p in group.procs}
        plant = next(p for p in group.procs if p.spec.executable == 'pipe_plant')
        wait_for(lambda: plant.popen.poll() is not None, 600.0, spin=spin,
                 what='the plant to finish 7 days of sim time')
        wait_for(lambda: count[0] >= SAMPLES, 30.0, spin=spin, what='the last PlantState')
    finally:
        codes = group.stop()
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    assert set(codes.values()) == {0}, codes
    assert count[0] == SAMPLES and not bad_stamps
    assert last['m'].step == SAMPLES - 1
    assert time_to_ns(last['m'].header.stamp) == (SAMPLES - 1) * H_NS
    for label, late in rss['late'].items():
        early = rss['early'][label]
        assert late <= 1.10 * early, f'{label}: RSS {early} KiB -> {late} KiB'
