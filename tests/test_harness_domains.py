"""tests/rosgraph.py: the ROS_DOMAIN_IDs of the test graphs (no ROS needed)."""

import pytest

import rosgraph


@pytest.mark.parametrize('spec, workers', [('204-215', 2), ('100-199', 2), ('100-199', 3),
                                           ('120-131', 4)])
def test_xdist_workers_get_disjoint_domains_within_the_range(monkeypatch, spec, workers):
    monkeypatch.setenv('SKINTRACE_TEST_DOMAINS', spec)
    lo, hi = (int(x) for x in spec.split('-'))
    seen = []
    for w in range(workers):
        monkeypatch.setenv('PYTEST_XDIST_WORKER', f'gw{w}')
        monkeypatch.setenv('PYTEST_XDIST_WORKER_COUNT', str(workers))
        ids = {rosgraph.fresh_domain_id() for _ in range(50)}
        assert all(lo <= d <= hi for d in ids)
        seen.append(ids)
    for a in range(workers):
        for b in range(a + 1, workers):
            assert not seen[a] & seen[b], (a, b, seen[a] & seen[b])


def test_one_process_uses_the_whole_range(monkeypatch):
    monkeypatch.setenv('SKINTRACE_TEST_DOMAINS', '204-215')
    monkeypatch.delenv('PYTEST_XDIST_WORKER', raising=False)
    monkeypatch.delenv('PYTEST_XDIST_WORKER_COUNT', raising=False)
    assert {rosgraph.fresh_domain_id() for _ in range(200)} == set(range(204, 216))


def test_too_many_workers_for_the_range_is_a_clear_error(monkeypatch):
    monkeypatch.setenv('SKINTRACE_TEST_DOMAINS', '204-205')
    monkeypatch.setenv('PYTEST_XDIST_WORKER', 'gw0')
    monkeypatch.setenv('PYTEST_XDIST_WORKER_COUNT', '3')
    with pytest.raises(ValueError, match='SKINTRACE_TEST_DOMAINS'):
        rosgraph.fresh_domain_id()


def test_the_default_range_is_within_the_safe_domains(monkeypatch):
    """Without SKINTRACE_TEST_DOMAINS: 1..100 (ROS 2's safe 0..101 on Linux)."""
    monkeypatch.delenv('SKINTRACE_TEST_DOMAINS', raising=False)
    assert rosgraph.domain_range() == (1, 100)
