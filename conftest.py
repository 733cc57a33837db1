"""Root conftest: tests/ (the graph-test harness, tests/rosgraph.py) is importable
from every test, also the package tests under src/*/test, so that all of them take
their ROS_DOMAIN_IDs from one place (rosgraph.fresh_domain_id: SKINTRACE_TEST_DOMAINS,
split between pytest-xdist workers)."""
import os
import sys

_TESTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'tests')
if _TESTS not in sys.path:
    sys.path.insert(0, _TESTS)


def pytest_collection_modifyitems(session, config, items):
    """Under pytest-xdist (``make test`` runs ``-n 2``): the longest tests first
    (``slow``, then the other ``graph`` tests, then the rest; stable within each),
    so that the soak starts at once on one worker while the other takes the many
    short tests, instead of ending the run alone. Every worker sorts the same way,
    as xdist requires; a run in one process keeps the file order."""
    if not os.environ.get('PYTEST_XDIST_WORKER'):
        return

    def rank(item):
        if item.get_closest_marker('slow'):
            return 0
        return 1 if item.get_closest_marker('graph') else 2

    items.sort(key=rank)
