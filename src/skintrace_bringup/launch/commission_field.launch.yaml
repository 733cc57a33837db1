# The commissioning experiment over the field boundary (`./skintrace commission --field
# PROFILE`): the simulated field device (device:=true; a real converter and input module
# otherwise, at host:port), temperature_bridge (the sample clock; /clock at R x wall time
# with sim_clock:=true), converter_bridge, the exciter in the controller's and the
# commander's place, and the bag recorder. One parameter file (`config`, node_name:
# ros__parameters: layout) for every node, as field.launch.yaml takes: the device's pipe
# model (pipe_plant), both bridges, the exciter, the recorder; the command writes it as
# experiment_field.yaml. It runs the same under
# `ros2 launch skintrace_bringup commission_field.launch.yaml config:=... port:=...`:
# temperature_bridge waits for the exciter's, the converter bridge's and the recorder's
# temperature subscriptions, and the run ends when the experiment ends (the exciter: done
# or aborted) or temperature_bridge reaches duration_s (both on_exit: shutdown).
# `./skintrace commission --field` starts temperature_bridge paused and releases it itself.
launch:
- arg: {name: config, description: "parameter file of every node (node_name: ros__parameters:)"}
- arg: {name: duration_s, default: "1500.0", description: "sim time limit of the experiment [s]"}
- arg: {name: real_time_factor, default: "1.0",
        description: "sim s per wall s: the device's model and the bridges' sampling"}
- arg: {name: start_paused, default: "false",
        description: "temperature_bridge waits for paused:=false (the runner sets it once the graph is discovered)"}
- arg: {name: sim_clock, default: "true", description: "temperature_bridge publishes /clock (R x wall time)"}
- arg: {name: device, default: "true", description: "start the simulated field device"}
- arg: {name: host, default: "127.0.0.1", description: "Modbus TCP server of the converter and the input module"}
- arg: {name: port, default: "15020", description: "its TCP port"}
- arg: {name: profile, default: "generic", description: "register profile (name or file)"}
- arg: {name: device_args, default: "",
        description: "more arguments of the simulated device (e.g. --sensor-noise-c 0.1)"}
- arg: {name: record, default: "true", description: "run the bag recorder"}
- arg: {name: record_dir, default: "runs/commission_bag", description: "bag directory"}

# The first sample waits for its readers: the exciter and the converter bridge, and the
# recorder when one runs (so the bag is complete from sample 0).
- let: {name: temperature_readers, value: "2"}
- group:
    if: "$(var record)"
    scoped: false
    children:
    - let: {name: temperature_readers, value: "3"}

- node:
    pkg: skintrace_bringup
    exec: field_device
    name: field_device
    if: "$(var device)"
    output: log
    args: >-
      --port $(var port) --profile $(var profile) --real-time-factor $(var real_time_factor)
      --config $(var config) --device-args=$(var device_args)

- node:
    pkg: skintrace_field
    exec: temperature_bridge
    name: temperature_bridge
    output: log
    on_exit: shutdown
    param:
    - {from: "$(var config)"}
    - {name: host, value: "$(var host)", type: str}
    - {name: port, value: "$(var port)", type: int}
    - {name: profile, value: "$(var profile)", type: str}
    - {name: real_time_factor, value: "$(var real_time_factor)", type: float}
    - {name: publish_clock, value: "$(var sim_clock)", type: bool}
    - {name: paused, value: "$(var start_paused)", type: bool}
    - {name: min_temperature_subscribers, value: "$(var temperature_readers)", type: int}
    - {name: duration_s, value: "$(var duration_s)", type: float}

- node:
    pkg: skintrace_field
    exec: converter_bridge
    name: converter_bridge
    output: log
    param:
    - {from: "$(var config)"}
    - {name: host, value: "$(var host)", type: str}
    - {name: port, value: "$(var port)", type: int}
    - {name: profile, value: "$(var profile)", type: str}
    - {name: real_time_factor, value: "$(var real_time_factor)", type: float}

- node:
    pkg: skintrace_control
    exec: exciter
    name: exciter
    on_exit: shutdown
    param:
    - {from: "$(var config)"}

- node:
    pkg: skintrace_bringup
    exec: bag_recorder
    name: bag_recorder
    if: "$(var record)"
    param:
    - {from: "$(var config)"}
    - {name: output_dir, value: "$(var record_dir)"}
    # the experiment's topics: no PlantState in the field (no ground truth); the power
    # the drive delivered is its measured power on heating/applied
    - {name: topics, value: ['/clock', 'pipe/temperature', 'heating/frequency', 'heating/applied']}
    # the temperature subscribed last, once the others have a matched publisher (as in
    # commission.launch.yaml): the first sample then waits until the recorder has matched
    # the exciter's commands and the bridge's reports
    - {name: subscribe_last, value: pipe/temperature}
