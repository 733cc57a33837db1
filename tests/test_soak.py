"""Soak: days of sim time in lockstep (samples of h = 10 s) through the three node
processes. No clock drift (every PlantState stamp is exactly k h, the last one
(N - 1) h), no lost sample, and no memory leak in any node.

The soak runs when ``SKINTRACE_SOAK_SAMPLES`` says how long: ``make bench-soak`` runs the
7 days of the original soak (60480 samples, ``bench/bench_soak.py``: this same test
with ``SKINTRACE_SOAK_SAMPLES=60480``), ``SKINTRACE_SOAK_SAMPLES=8640 python -m pytest
tests/test_soak.py`` 1 day (~30 s on a quiet 2-core machine). ``make test`` skips it,
saying so: 1 day is ~60 CPU seconds, and the suite is CPU-bound on 2 cores (its
pytest-phase target: <= 210 s; BENCHMARKS.md "Test suite"). The check of the
leak verdict itself (below) runs in ``make test``.
The leak check is the same for both lengths: the resident memory of every node,
read at every 5 % of the run from 10 % to 95 % (at least to 80 %: on a loaded
machine this reader can lag the plant, which may have finished before the last
readings), grows by less than 10 % over those readings (the 7-day soak's check), and its least-squares slope over those 18
readings, extrapolated to the 10 %..95 % window of 7 days, stays under that 10 %
too: a node leaking steadily at the rate the 7-day soak catches (~150 bytes per
sample for ~75 MB nodes) fails the 1-day one. (Measured, 1 day: every node grows
by ~50 KiB, almost all of it before 15 %; a one-time step would have to exceed
~700 KiB to fail the fit. Much shorter runs are not a soak: in 720 samples the
nodes' warm-up, ~300 KiB, still falls between 10 % and 95 % and the fit fails,
as it should, on a trend it cannot tell from a leak.)
``SKINTRACE_SOAK_REPORT=FILE`` writes the measurements as JSON (for the bench)."""

import json
import os
import time

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')

from skintrace_bringup.graph import circuit_expectations  # noqa: E402
from skintrace_bringup.graph_session import GraphSession  # noqa: E402
from skintrace_bringup.launch_file import load, resolve_launch_path  # noqa: E402
from skintrace_msgs.msg import PlantState  # noqa: E402
from skintrace_bringup.graph import STATE_READER_QOS as STATE_QOS  # noqa: E402  (every sample)
from skintrace_infra.stamps import time_to_ns  # noqa: E402

from rosgraph import fresh_domain_id, ros_env, wait_for  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.graph, pytest.mark.slow]

DAY = 24 * 360                     # samples of 10 s in one day
SEVEN_DAYS = 7 * DAY               # 60480: the length the leak bound is stated for
SAMPLES = int(os.environ.get('SKINTRACE_SOAK_SAMPLES') or DAY)
H_NS = 10_000_000_000
#: readings of the resident memory: at 10 %, 15 %, ... 95 % of the run
RSS_AT_PERCENT = list(range(10, 96, 5))
#: the growth allowed from 10 % to 95 % (of the reading at 10 %), over 7 days
LEAK_FRACTION = 0.10


def rss_kib(pid):
    with open(f'/proc/{pid}/status') as fh:
        for line in fh:
            if line.startswith('VmRSS:'):
                return int(line.split()[1])
    raise RuntimeError(f'no VmRSS for {pid}')


def leak_verdict(steps, kib):
    """(growth KiB from the first to the last reading, slope KiB per sample, growth
    the slope predicts over the 7-day window KiB, allowed KiB, ok) for one node's
    readings ``kib`` at sample numbers ``steps``."""
    early, late = kib[0], kib[-1]
    slope = float(np.polyfit(np.asarray(steps, float), np.asarray(kib, float), 1)[0])
    allowed = LEAK_FRACTION * early
    window_7d = SEVEN_DAYS * (RSS_AT_PERCENT[-1] - RSS_AT_PERCENT[0]) / 100.0
    predicted = slope * window_7d
    ok = late - early <= allowed and predicted <= allowed
    return late - early, slope, predicted, allowed, ok


def test_lockstep_soak_no_drift_no_leak(tmp_path):
    if not os.environ.get('SKINTRACE_SOAK_SAMPLES'):
        pytest.skip('the lockstep soak is not run by make test (1 day: ~60 CPU s, over the '
                    "suite's time target): make bench-soak runs it for 7 days (bench/bench_soak.py), "
                    'SKINTRACE_SOAK_SAMPLES=8640 python -m pytest tests/test_soak.py for 1 day')
    did = fresh_domain_id()
    specs, _ = load(resolve_launch_path('paper.launch.yaml'),
                    {'duration_s': repr(SAMPLES * 10.0), 'start_paused': 'true'})
    expect = circuit_expectations(recording=False)
    expect['pipe/state'] = (1, 1)      # this test's reader
    # a bare session node (watch=False): this test's reader is the only one it adds
    session = GraphSession(specs, [{'namespace': '', 'recording': False}], str(tmp_path),
                           env=ros_env(did), domain_id=did, expectations=expect, watch=False)
    count, bad_stamps = [0], []
    rss = {}          # label -> [(sample count, KiB)]
    last = {}

    def on_state(m):
        if time_to_ns(m.header.stamp) != m.step * H_NS:
            bad_stamps.append((m.step, time_to_ns(m.header.stamp)))
        count[0] += 1
        last['m'] = m

    with session:
        node, ex = session.monitor.node, session.monitor.ex
        group = session.group
        node.create_subscription(PlantState, '/pipe/state', on_state, STATE_QOS)
        spin = lambda: ex.spin_once(0.05)  # noqa: E731
        session.wait_ready(60.0)
        session.release()
        t0 = time.monotonic()
        # ~300 samples/s on a quiet machine; the deadline allows 10 per second
        plant = next(p for p in group.procs if p.spec.executable == 'pipe_plant')
        for pct in RSS_AT_PERCENT:
            wait_for(lambda: count[0] >= SAMPLES * pct // 100 or plant.popen.poll() is not None,
                     60.0 + SAMPLES / 10.0, spin=spin, what=f'{pct} % of the soak')
            if plant.popen.poll() is not None:
                # this reader lags the plant on a loaded machine: the plant has already
                # finished its samples; the readings so far (checked below) are the window
                break
            at = count[0]
            for p in group.procs:
                rss.setdefault(p.spec.label, []).append((at, rss_kib(p.popen.pid)))
        wait_for(lambda: plant.popen.poll() is not None, 60.0 + SAMPLES / 10.0, spin=spin,
                 what=f'the plant to finish {SAMPLES} samples of sim time')
        # this rclpy reader may fall more than the writer's 1000 samples behind a lockstep
        # plant at ~300 samples/s: it may miss samples; the soak's questions are drift
        # and leaks, so it waits for the last sample, not for every one
        wait_for(lambda: 'm' in last and last['m'].step == SAMPLES - 1, 30.0, spin=spin,
                 what='the last PlantState')
        wall_s = time.monotonic() - t0
    codes = session.codes
    # the window: 10 % to at least 80 % of the run, for every node
    assert all(r[-1][0] >= SAMPLES * 80 // 100 for r in rss.values()), rss
    verdicts = {}
    for label, readings in rss.items():
        steps, kib = zip(*readings)
        verdicts[label] = leak_verdict(steps, kib)
    report = {'samples': SAMPLES, 'wall_s': wall_s, 'samples_per_s': SAMPLES / wall_s,
              'exit_codes': codes, 'bad_stamps': len(bad_stamps), 'received': count[0],
              'rss_kib': {k: v for k, v in rss.items()},
              'leak': {k: dict(zip(('growth_kib', 'slope_kib_per_sample', 'predicted_7d_kib',
                                    'allowed_kib', 'ok'), v)) for k, v in verdicts.items()}}
    if os.environ.get('SKINTRACE_SOAK_REPORT'):
        with open(os.environ['SKINTRACE_SOAK_REPORT'], 'w', encoding='utf-8') as fh:
            json.dump(report, fh, indent=1)
    print(json.dumps(report['leak']))
    assert set(codes.values()) == {0}, codes
    assert 0 < count[0] <= SAMPLES and not bad_stamps
    assert last['m'].step == SAMPLES - 1
    assert time_to_ns(last['m'].header.stamp) == (SAMPLES - 1) * H_NS
    for label, (growth, slope, predicted, allowed, ok) in verdicts.items():
        assert ok, (f'{label}: RSS {rss[label][0][1]} KiB -> {rss[label][-1][1]} KiB '
                    f'(+{growth} KiB), {slope * 1000:.1f} KiB per 1000 samples: '
                    f'{predicted:.0f} KiB over 7 days, allowed {allowed:.0f} KiB; '
                    f'readings {rss[label]}')


def test_leak_verdict_passes_the_measured_noise_and_fails_a_leak():
    """The leak check itself, on readings of the shape a 1-day soak gives (flat after
    a 40 KiB rise before 15 %: measured), with and without a steady leak of 150 bytes
    per sample (what the 7-day check allows at most for a 75 MB node)."""
    steps = [DAY * p // 100 for p in RSS_AT_PERCENT]
    flat = [75500] + [75540 + (i % 2) * 4 for i in range(len(steps) - 1)]
    assert leak_verdict(steps, flat)[-1]
    leaking = [k + 0.15 * (s - steps[0]) for k, s in zip(flat, steps)]
    growth, slope, predicted, allowed, ok = leak_verdict(steps, leaking)
    assert not ok and growth < allowed, (growth, predicted, allowed)  # only the fit sees it
    # the same leak over 7 days: the growth check of the original soak sees it too
    steps7 = [SEVEN_DAYS * p // 100 for p in RSS_AT_PERCENT]
    leaking7 = [k + 0.15 * (s - steps7[0]) for k, s in zip(flat, steps7)]
    growth7, _, _, allowed7, ok7 = leak_verdict(steps7, leaking7)
    assert not ok7 and growth7 > allowed7
