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


def node_container():
    """``node_container``: :func:`skintrace_bringup.container.main`."""
    return main('skintrace_bringup.container')


def opcua_gateway():
    """``opcua_gateway``: :func:`skintrace_bringup.opcua_node.main`."""
    return main('skintrace_bringup.opcua_node')


def field_device():
    """``field_device``: the simulated field device as a launch process
    (:func:`skintrace_bringup.cli.field_sim.process_main`; no rclpy)."""
    return main('skintrace_bringup.cli.field_sim', 'process_main')
