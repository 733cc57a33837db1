"""QoS profiles of the skintrace graph, in one place (imports rclpy)."""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# --- QoS of the skintrace graph ------------------------------------------------
# Temperatures use sensor-data QoS (best effort). Everything else is reliable.
# Publishers of commands keep a transient-local history of 1000 samples: a reader
# that matches late (a recorder whose discovery with this publisher finished after
# the loop started) still gets every command, the way rosbag2 records
# transient-local topics, and so does per-sample state; /clock keeps 1: its current
# value is what a late reader (`ros2 topic echo --once`, which adopts the
# publisher's durability) receives; a complete record of
# them needs the reader matched before the plant's first sample (the plant waits
# for its temperature subscribers, the recorder's among them, and the recorder
# subscribes to the temperature last). Readers that want every sample keep a deep
# history of their own (skintrace_bringup.graph.STATE_READER_QOS). Subscribers
# in the loop use volatile QoS, so a restarted node never acts on stale history.



def reliable(depth, latched):
    """A reliable KEEP_LAST profile of ``depth``, transient-local if ``latched``, else volatile."""
    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      history=HistoryPolicy.KEEP_LAST,
                      durability=(DurabilityPolicy.TRANSIENT_LOCAL if latched
                                  else DurabilityPolicy.VOLATILE))


#: Subscriptions to commands: reliable, volatile.
COMMAND_QOS = reliable(10, latched=False)
#: Publishers of per-sample state (PlantState, ControllerState): reliable,
#: transient-local, depth 1000, as the commands: a slow reader (the recorder, a
#: monitor) loses nothing while it is less than 1000 samples behind. (Depth 1, then
#: 3, lost /pipe/state samples from the bag once lockstep ran faster than the
#: recorder took them, and under a CPU hog.) A late `ros2 topic echo --once` then
#: prints the oldest retained sample; `--qos-durability volatile` prints the next.
STATE_QOS = reliable(1000, latched=True)
#: Publishers of commands (HeatingPower, FrequencyCommand): reliable,
#: transient-local, depth 1000.
COMMAND_PUB_QOS = reliable(1000, latched=True)
#: Subscriptions of the controller (to FrequencyCommand) and the commander (to
#: HeatingPower): reliable, transient-local, depth 10. A subscription that
#: matches late, or after a restart, receives the latest few commands; stale
#: ones are then ignored by their stamps. (Depth 1 lost a request when two
#: arrived between two takes.)
LATEST_QOS = reliable(10, latched=True)
#: The controller's subscription to the converter's reports (/heating/applied):
#: reliable, transient-local, depth 64: a controller (re)started beside a running
#: converter receives the last 64 intervals it applied, the history its dead-time
#: compensation is filled from (d + 1 of them at least; the plants here have
#: d <= 10).
HISTORY_QOS = reliable(64, latched=True)
#: /clock: reliable, transient-local, depth 1: its current value is the sim time
#: now, which a late reader (a node starting with use_sim_time, `ros2 topic echo
#: --once /clock`) receives on matching.
CLOCK_QOS = reliable(1, latched=True)
