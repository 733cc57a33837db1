# What-if replay: recorded temperatures (and their sim time) from a bag drive a
# controller with another tuning; its power and frequency commands are recorded.
# The plant is not in the loop: the question is "what would this controller have
# commanded on these measurements". The run ends when the player has played the bag
# (on_exit: shutdown), under `ros2 launch` and under `./skintrace up` alike:
#   ./skintrace up --launch whatif.launch.yaml --arg bag:=runs/demo-.../bag \
#       --arg tuning:=fast --record runs/whatif
#   ros2 launch skintrace_bringup whatif.launch.yaml bag:=runs/demo-.../bag record:=true
# A multi-circuit run's bag: circuit:=circuit_2 replays that circuit's temperatures to a
# what-if controller in the circuit's namespace (without it, the player's error names
# the circuits the bag holds).
launch:
- arg: {name: bag, description: "bag directory to replay (required)"}
- arg: {name: circuit, default: "", description: "circuit (namespace) of a multi-circuit bag, e.g. circuit_2"}
- arg: {name: config, default: "$(find-pkg-share skintrace_bringup)/config/paper.yaml",
        description: "parameter file of the what-if controller and commander (node_name: ros__parameters: layout)"}
- arg: {name: controller_type, default: "ladrc", description: "ladrc, ladrc-paper or pid"}
# The default tuning is the demo's 'robust' (no plant model inside): a model-based tuning
# such as 'fast' (a Smith predictor) compares the replayed measurement with its model's
# response to its own power, which a replay never gives, and its requests swing between
# 0 W and the limit; ask for one explicitly (tuning:=fast) to see that.
- arg: {name: tuning, default: "robust", description: "LADRC tuning of the what-if controller (robust: the demo's; a model-based one answers a replay without its plant)"}
- arg: {name: rate, default: "20.0", description: "replay speed factor"}
- arg: {name: duration_s, default: "0.0", description: "unused here (kept for the runner)"}
- arg: {name: mode, default: "lockstep", description: "unused here (kept for the runner)"}
- arg: {name: real_time_factor, default: "1.0", description: "unused here (kept for the runner)"}
- arg: {name: start_paused, default: "false", description: "unused here (kept for the runner)"}
- arg: {name: record, default: "false", description: "record the what-if commands"}
- arg: {name: record_dir, default: "runs/whatif", description: "bag directory (record:=true)"}

# The player starts when the controller's temperature subscription has matched, and the
# recorder's when one runs.
- let: {name: temperature_readers, value: "1"}
- group:
    if: "$(var record)"
    scoped: false
    children:
    - let: {name: temperature_readers, value: "2"}

- node:
    pkg: skintrace_bringup
    exec: bag_player
    name: bag_player
    output: log
    on_exit: shutdown
    param:
    - {name: input_dir, value: "$(var bag)", type: str}
    - {name: topics, value: ['/pipe/temperature']}
    - {name: circuit, value: "$(var circuit)", type: str}
    - {name: rate, value: "$(var rate)", type: float}
    # each sample at its own sample time: a lockstep recording logs samples at the
    # recorder's clock when it took them, which can be samples off at 500 steps/s
    - {name: pace_by, value: header_stamp}
    - {name: min_subscribers, value: "$(var temperature_readers)", type: int}
    # a deadline, not a delay (the player starts as soon as they have matched)
    - {name: wait_for_subscribers_s, value: 120.0}
    # best-effort temperatures: a reader may not yet accept data from a writer that
    # already counts it as matched; like `ros2 bag play --delay`, wait a moment
    - {name: start_delay_s, value: 3.0}

- node:
    pkg: skintrace_control
    exec: ladrc_controller
    name: ladrc_controller
    namespace: "$(var circuit)"
    output: log
    param:
    - {from: "$(var config)"}
    - {name: controller_type, value: "$(var controller_type)"}
    - {name: tuning, value: "$(var tuning)"}
    - {name: applied_power_timeout_s, value: 0.5}

- node:
    pkg: skintrace_control
    exec: frequency_commander
    name: frequency_commander
    namespace: "$(var circuit)"
    output: log
    param:
    - {from: "$(var config)"}

- node:
    pkg: skintrace_bringup
    exec: bag_recorder
    name: bag_recorder
    namespace: "$(var circuit)"
    if: "$(var record)"
    output: log
    param:
    - {from: "$(var config)"}
    - {name: output_dir, value: "$(var record_dir)", type: str}
    # respawned after a kill: a new bag beside the first (record_dir.1, ...)
    - {name: if_exists, value: next}
    - {name: topics, value: ['pipe/temperature', 'heating/power', 'heating/frequency', 'ladrc_controller/state']}
