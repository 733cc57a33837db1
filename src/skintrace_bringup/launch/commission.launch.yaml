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
