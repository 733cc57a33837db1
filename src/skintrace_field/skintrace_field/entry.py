"""Console-script entries of the skintrace_field nodes (node modules imported after
:func:`skintrace_infra.entry.defer`, as in the other packages)."""

from skintrace_infra.entry import main


def converter_bridge():
    """``converter_bridge``: :func:`skintrace_field.converter_bridge_node.main`."""
    return main('skintrace_field.converter_bridge_node')


def temperature_bridge():
    """``temperature_bridge``: :func:`skintrace_field.temperature_bridge_node.main`."""
    return main('skintrace_field.temperature_bridge_node')
