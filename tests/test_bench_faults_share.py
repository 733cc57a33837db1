"""The fault campaign's side-by-side circuits (bench/bench_faults.py --circuits;
:mod:`skintrace_bringup.fault_campaign`):
the faults are shared out without losing or adding one, and the one CPU hog
starts only once every circuit still running has settled, does not wait for a
circuit that failed before, and stops when the last circuit is done. Pure (a
stand-in hog, threads), no ROS."""

import threading

from skintrace_bringup import fault_campaign


def test_split_counts_keeps_every_fault():
    counts = {'kill_controller': 20, 'kill_commander': 20, 'kill_plant': 20, 'link_cut': 10,
              'sensor_failure': 10}
    for n in (1, 3, 8, 10, 25):
        shares = fault_campaign.split_counts(counts, n)
        assert len(shares) == n
        for f, total in counts.items():
            assert sum(s[f] for s in shares) == total
            assert max(s[f] for s in shares) - min(s[f] for s in shares) <= 1


class FakeHog:
    n = 2

    def __init__(self):
        self.log = []

    def __enter__(self):
        self.log.append('start')
        return self

    def __exit__(self, *exc):
        self.log.append('stop')


def test_shared_hog_waits_for_every_settled_circuit_and_not_for_a_failed_one():
    fake = FakeHog()
    shared = fault_campaign.SharedHog(fake, 3)
    entered = []
    released = threading.Event()

    def settled(i):
        with shared:
            entered.append((i, list(fake.log)))
            released.wait(10)

    t0 = threading.Thread(target=settled, args=(0,))
    t0.start()
    t1 = threading.Thread(target=settled, args=(1,))
    t1.start()
    t0.join(0.2)
    assert fake.log == [] and entered == []   # two of three settled: no hog yet
    shared.__exit__(None, None, None)          # the third failed before it settled
    t0.join(0.0)
    deadline = threading.Event()
    for _ in range(200):
        if len(entered) == 2:
            break
        deadline.wait(0.01)
    assert sorted(i for i, _ in entered) == [0, 1]
    assert all(log == ['start'] for _, log in entered)   # the hog ran once both were in
    released.set()
    t0.join(10)
    t1.join(10)
    assert fake.log == ['start', 'stop']       # stopped once, after the last circuit
