"""QoS profiles of the skintrace graph, in one place (imports rclpy)."""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# --- QoS of the skintrace graph ------------------------------------------------
# Temperatures use sensor-data QoS (best effort). Everything else is reliable.
# Publishers of commands and per-sample state keep a transient-local history of
# 1000 samples: a reader that matches late (a recorder whose discovery with
# this publisher finished after the loop started) still gets every sample,
# the way rosbag2 records transient-local topics. Subscribers in the loop use
# volatile QoS, so a restarted node never acts on stale history.

#: Subscriptions to commands: reliable, volatile.
COMMAND_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         history=HistoryPolicy.KEEP_LAST, durability=DurabilityPolicy.VOLATILE)
#: Publishers of commands (HeatingPower, FrequencyCommand) and of per-sample
#: state (PlantState, ControllerState, /clock); also what analysis subscribers
#: (recorder, monitor, tests) request, to receive the history.
STATE_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                       history=HistoryPolicy.KEEP_LAST,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
COMMAND_PUB_QOS = STATE_QOS
#: Subscriptions of the controller (to FrequencyCommand) and the commander (to
#: HeatingPower): reliable, transient-local, depth 10. A subscription that
#: matches late, or after a restart, receives the latest few commands; stale
#: ones are then ignored by their stamps. (Depth 1 lost a request when two
#: arrived between two takes.)
LATEST_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                        history=HistoryPolicy.KEEP_LAST,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)
CLOCK_QOS = STATE_QOS
