# The commissioning experiment (`./skintrace commission`): the plant (the stand-in
# for a real pipe), the exciter in the controller's and commander's place, and
# the bag recorder. The plant's parameters come from `plant_config`, the
# exciter's from `exciter_config` (both node_name: ros__parameters: files; the
# command writes them as experiment_plant.yaml and experiment_exciter.yaml).
# It runs the same under `ros2 launch skintrace_bringup commission.launch.yaml
# plant_config:=... exciter_config:=...`: the plant waits for the exciter's (and the
# recorder's) temperature subscription, and the run ends when the experiment ends
# (the exciter: done or aborted) or the plant reaches duration_s (on_exit: shutdown).
# `./skintrace commission` starts the plant paused and releases it itself.
launch:
- arg: {name: plant_config, description: "parameter file of the pipe_plant"}
- arg: {name: exciter_config, description: "parameter file of the exciter"}
- arg: {name: duration_s, default: "1500.0", description: "sim time limit of the plant [s]"}
- arg: {name: start_paused, default: "false",
        description: "plant waits for paused:=false (the runner sets it once the graph is discovered)"}
- arg: {name: record, default: "true", description: "run the bag recorder"}
- arg: {name: record_dir, default: "runs/commission_bag", description: "bag directory"}

# The plant's first sample waits for the exciter's temperature subscription, and for
# the recorder's when one runs (so the bag is complete from sample 0).
- let: {name: temperature_readers, value: "1"}
- group:
    if: "$(var record)"
    scoped: false
    children:
    - let: {name: temperature_readers, value: "2"}

- node:
    pkg: skintrace_plant
    exec: pipe_plant
    name: pipe_plant
    on_exit: shutdown
    param:
    - {from: "$(var plant_config)"}
    - {name: duration_s, value: "$(var duration_s)", type: float}
    - {name: paused, value: "$(var start_paused)", type: bool}
    - {name: min_temperature_subscribers, value: "$(var temperature_readers)", type: int}

- node:
    pkg: skintrace_control
    exec: exciter
    name: exciter
    on_exit: shutdown
    param:
    - {from: "$(var exciter_config)"}

- node:
    pkg: skintrace_bringup
    exec: bag_recorder
    name: bag_recorder
    if: "$(var record)"
    param:
    - {from: "$(var plant_config)"}
    - {name: output_dir, value: "$(var record_dir)"}
    # the experiment's topics (no controller, no commander here) ...
    - {name: topics, value: ['/clock', 'pipe/temperature', 'pipe/state', 'heating/frequency', 'heating/applied']}
    # ... and the temperature subscribed only once the others have a matched publisher:
    # the plant (min_temperature_subscribers: exciter + recorder) then starts only when
    # the recorder has matched the exciter's commands. The graph monitor sees endpoints,
    # not matches: without this, a recorder that had not matched the exciter under load
    # recorded a bag without a single frequency command
    - {name: subscribe_last, value: pipe/temperature}
