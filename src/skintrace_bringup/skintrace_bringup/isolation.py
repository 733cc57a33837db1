"""A ROS domain of its own for a graph that must not touch a live circuit (the
commissioning experiment and its verification).

:func:`pick_domain` probes candidate domains and takes the first where no
participant answers; :func:`foreign_publishers` then checks, before the graph's
first command, that every publisher on its topics is one of its own nodes.
rclpy is imported when called.
"""

import os
import time

#: How long a candidate domain is watched for participants [s] (discovery on loopback
#: answers within a few hundred ms).
PROBE_S = 1.0
#: Candidates after the caller's domain when SKINTRACE_ISOLATED_DOMAINS is not set.
SEARCH = 32
#: ROS_DOMAIN_ID's largest value that maps to valid ports on Linux.
MAX_DOMAIN = 232


def candidates(environ=None):
    """The domains to try, in order: ``SKINTRACE_ISOLATED_DOMAINS=LO-HI`` when set,
    else the :data:`SEARCH` domains after the caller's ``ROS_DOMAIN_ID`` (wrapping);
    never the caller's own."""
    env = os.environ if environ is None else environ
    own = int(env.get('ROS_DOMAIN_ID', '0') or 0)
    text = env.get('SKINTRACE_ISOLATED_DOMAINS', '').strip()
    if text:
        try:
            lo, hi = (int(x) for x in text.split('-', 1))
        except ValueError:
            raise ValueError(f'SKINTRACE_ISOLATED_DOMAINS must be LO-HI, got {text!r}') from None
        if not 0 <= lo <= hi <= MAX_DOMAIN:
            raise ValueError(f'SKINTRACE_ISOLATED_DOMAINS {text!r}: 0 <= LO <= HI <= '
                             f'{MAX_DOMAIN}')
        return [d for d in range(lo, hi + 1) if d != own]
    return [(own + i) % (MAX_DOMAIN + 1) for i in range(1, SEARCH + 1)]


def participants_in(domain, probe_s=PROBE_S):
    """Names of the nodes seen in ``domain`` within ``probe_s`` (this probe left out)."""
    import rclpy
    ctx = rclpy.Context()
    rclpy.init(args=[], context=ctx, domain_id=int(domain))
    node = rclpy.create_node(f'skintrace_domain_probe_{os.getpid()}', context=ctx,
                             start_parameter_services=False)
    try:
        deadline = time.monotonic() + probe_s
        seen = set()
        while time.monotonic() < deadline:
            seen |= {f'{ns.rstrip("/")}/{n}' for n, ns in node.get_node_names_and_namespaces()
                     if n != node.get_name()}
            if seen:
                break
            time.sleep(0.05)
        return sorted(seen)
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def pick_domain(environ=None, probe_s=PROBE_S):
    """The first candidate domain without any participant; ValueError when none is free."""
    tried = []
    for d in candidates(environ):
        if not participants_in(d, probe_s):
            return d
        tried.append(d)
    raise ValueError('no free ROS domain for an isolated graph (tried '
                     f'{", ".join(map(str, tried))}); set SKINTRACE_ISOLATED_DOMAINS=LO-HI')


#: The name DDS gives a publisher whose participant's node names have not arrived yet.
UNKNOWN = '_NODE_NAME_UNKNOWN_'


def foreign_publishers(node, topics, own_nodes, spin=None, timeout_s=5.0):
    """``['<topic>: <node>']`` for every publisher on ``topics`` that is not one of
    ``own_nodes`` (fully qualified names, e.g. ``/pipe_plant``). A publisher whose node
    name has not been discovered yet is waited for (``spin()`` between looks, at most
    ``timeout_s``); one still unnamed then counts as foreign."""
    own = {n if n.startswith('/') else '/' + n for n in own_nodes}
    deadline = time.monotonic() + timeout_s
    while True:
        out, unnamed = [], False
        for topic in topics:
            for info in node.get_publishers_info_by_topic(topic):
                unnamed |= info.node_name == UNKNOWN
                name = f'{info.node_namespace.rstrip("/")}/{info.node_name}'
                if name not in own:
                    out.append(f'{topic}: {name}')
        if not unnamed or time.monotonic() > deadline:
            return out
        if spin is not None:
            spin()
        else:
            time.sleep(0.05)
