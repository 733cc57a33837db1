# The commissioning experiment (`./skintrace commission`): the plant (the stand-in
# for a real pipe), the exciter in the controller's and commander's place, and
# the bag recorder. The plant's parameters come from `plant_config`, the
# exciter's from `exciter_config` (both node_name: ros__parameters: files).
launch:
- arg: {name: plant_config, description: "parameter file of the pipe_plant"}
- arg: {name: exciter_config, description: "parameter file of the exciter"}
- arg: {name: duration_s, default: "1500.0", description: "sim time limit of the plant [s]"}
- arg: {name: start_paused, default: "true", description: "plant waits for paused:=false"}
- arg: {name: record, default: "true", description: "run the bag recorder"}
- arg: {name: record_dir, default: "runs/commission_bag", description: "bag directory"}

- node:
    pkg: skintrace_plant
    exec: pipe_plant
    name: pipe_plant
    param:
    - {from: "$(var plant_config)"}
    - {name: duration_s, value: "$(var duration_s)"}
    - {name: paused, value: "$(var start_paused)"}

- node:
    pkg: skintrace_control
    exec: exciter
    name: exciter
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
