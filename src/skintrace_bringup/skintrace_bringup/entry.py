"""Console-script entries of the skintrace_bringup nodes: each imports its node module only
after :func:`skintrace_infra.entry.defer` (a SIGINT during the imports is kept
for a clean stop, see that module)."""

from skintrace_infra.entry import main


def bag_recorder():
    """``bag_recorder``: :func:`skintrace_bringup.recorder_node.main`."""
    return main('skintrace_bringup.recorder_node')


def bag_player():
    """``bag_player``: :func:`skintrace_bringup.player_node.main`."""
    return main('skintrace_bringup.player_node')


def foxglove_bridge():
    """``foxglove_bridge``: :func:`skintrace_bringup.foxglove_node.main`."""
    return main('skintrace_bringup.foxglove_node')
