"""Console-script entries of the skintrace_plant nodes: each imports its node module only
after :func:`skintrace_infra.entry.defer` (a SIGINT during the imports is kept
for a clean stop, see that module)."""

from skintrace_infra.entry import main


def pipe_plant():
    """``pipe_plant``: :func:`skintrace_plant.plant_node.main`."""
    return main('skintrace_plant.plant_node')
