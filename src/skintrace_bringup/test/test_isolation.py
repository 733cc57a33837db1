"""The isolated graph's domain candidates and the foreign-publisher check (pure: a
stand-in for the node's graph queries)."""

from types import SimpleNamespace

import pytest

from skintrace_bringup import isolation


def test_candidates_skip_the_callers_domain():
    assert isolation.candidates({'ROS_DOMAIN_ID': '10', 'SKINTRACE_ISOLATED_DOMAINS': '9-12'}) \
        == [9, 11, 12]
    got = isolation.candidates({'ROS_DOMAIN_ID': '231'})
    assert got[:3] == [232, 0, 1] and 231 not in got and len(got) == isolation.SEARCH
    with pytest.raises(ValueError, match='LO-HI'):
        isolation.candidates({'SKINTRACE_ISOLATED_DOMAINS': 'ten'})


class _Graph:
    def __init__(self, pubs):
        self.pubs, self.looks = pubs, 0

    def get_publishers_info_by_topic(self, topic):
        self.looks += 1
        return [SimpleNamespace(node_name=n, node_namespace=ns)
                for n, ns in self.pubs.get(topic, [])]


def test_a_foreign_publisher_is_named():
    g = _Graph({'/pipe/temperature': [('pipe_plant', '/')],
                '/heating/frequency': [('exciter', '/'), ('ladrc_controller', '/live')]})
    assert isolation.foreign_publishers(g, ['/pipe/temperature', '/heating/frequency'],
                                        ['/pipe_plant', 'exciter']) == [
        '/heating/frequency: /live/ladrc_controller']


def test_an_unnamed_publisher_is_waited_for_then_counts_as_foreign():
    g = _Graph({'/pipe/temperature': [(isolation.UNKNOWN, '/')]})
    out = isolation.foreign_publishers(g, ['/pipe/temperature'], ['/pipe_plant'],
                                       timeout_s=0.2)
    assert out == [f'/pipe/temperature: /{isolation.UNKNOWN}'] and g.looks > 1
