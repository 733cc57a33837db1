"""Console-script entries of the skintrace_control nodes: each imports its node module only
after :func:`skintrace_infra.entry.defer` (a SIGINT during the imports is kept
for a clean stop, see that module)."""

from skintrace_infra.entry import main


def ladrc_controller():
    """``ladrc_controller``: :func:`skintrace_control.controller_node.main`."""
    return main('skintrace_control.controller_node')


def frequency_commander():
    """``frequency_commander``: :func:`skintrace_control.commander_node.main`."""
    return main('skintrace_control.commander_node')


def exciter():
    """``exciter``: :func:`skintrace_control.exciter_node.main`."""
    return main('skintrace_control.exciter_node')
