"""Console-script entry of the ``temperature_limiter`` node: it imports its node module only
after :func:`skintrace_infra.entry.defer` (a SIGINT during the imports is kept for a clean
stop, see that module)."""

from skintrace_infra.entry import main


def temperature_limiter():
    """``temperature_limiter``: :func:`skintrace_protection.limiter_node.main`."""
    return main('skintrace_protection.limiter_node')
