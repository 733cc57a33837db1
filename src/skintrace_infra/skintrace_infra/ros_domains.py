"""The ROS domains the tests and the benchmarks may use (``SKINTRACE_TEST_DOMAINS``).

Pure (environment variables only): the graph-test harness ``tests/rosgraph.py`` and
the bench scripts share these, so a benchmark and the tests of one checkout draw
their graphs from the same range, and two checkouts on one machine never share one.
"""

import os


def domain_range():
    """(first, count) of the ROS_DOMAIN_IDs the tests may use: 1..100 unless
    ``SKINTRACE_TEST_DOMAINS=FIRST-LAST`` (inclusive) narrows it, so that two
    checkouts testing on one machine never share a graph.

    1..100: the range ROS 2's own test tooling draws from (domain_coordinator);
    the ROS 2 docs call 0..101 the safe domain IDs on Linux: above 101 a domain's
    DDS ports (7400 + 250 x domain + ...) fall into the kernel's ephemeral port
    range (32768-60999 here), where a port a participant needs may already be
    taken by an outgoing socket."""
    spec = os.environ.get('SKINTRACE_TEST_DOMAINS', '').strip()
    if not spec:
        return 1, 100
    lo, _, hi = spec.partition('-')
    lo, hi = int(lo), int(hi or lo)
    if not 0 <= lo <= hi <= 232:
        raise ValueError(f'SKINTRACE_TEST_DOMAINS={spec!r}: want FIRST-LAST within 0..232')
    return lo, hi - lo + 1


def xdist_worker():
    """(index, count) of this pytest-xdist worker (``PYTEST_XDIST_WORKER=gw<i>``), or
    (0, 1) when the tests run in one process."""
    name = os.environ.get('PYTEST_XDIST_WORKER', '')
    count = int(os.environ.get('PYTEST_XDIST_WORKER_COUNT', '1') or 1)
    if not name.startswith('gw') or count < 2:
        return 0, 1
    return int(name[2:]), count


def worker_domain_range():
    """(first, count) of the domains this process may use: with pytest-xdist, worker
    i of n gets the i-th of n equal slices of :func:`domain_range`, so graphs of
    tests running at the same time on different workers never share a domain."""
    lo, n = domain_range()
    index, workers = xdist_worker()
    if workers == 1:
        return lo, n
    per = n // workers
    if per < 1:
        raise ValueError(f'{n} test domains cannot be shared by {workers} pytest-xdist '
                         f'workers; widen SKINTRACE_TEST_DOMAINS or use fewer workers')
    return lo + index * per, per


def ros_env(domain_id, **extra):
    """The environment of a process of the graph on ``domain_id``: this process's own,
    loopback discovery only, unbuffered output, the isolated domains of this process's
    slice (:func:`worker_domain_range`), then ``extra``."""
    env = dict(os.environ)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['ROS_DOMAIN_ID'] = str(domain_id)
    env['PYTHONUNBUFFERED'] = '1'
    # an isolated graph (commissioning) takes its domain from this process's own slice:
    # never a domain another worker's tests use at the same time
    lo, n = worker_domain_range()
    env.setdefault('SKINTRACE_ISOLATED_DOMAINS', f'{lo}-{lo + n - 1}')
    env.update({k: str(v) for k, v in extra.items()})
    return env


__all__ = ['domain_range', 'xdist_worker', 'worker_domain_range', 'ros_env']
