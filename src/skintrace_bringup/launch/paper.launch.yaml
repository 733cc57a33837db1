# The paper scenario as a ROS 2 YAML launch description. Works with
# `ros2 launch skintrace_bringup paper.launch.yaml` on a full install, and with
# `./skintrace up --launch paper.launch.yaml` here (the project's runner reads
# this same file and starts every node as its own process).
launch:
- arg: {name: config, default: "$(find-pkg-share skintrace_bringup)/config/paper.yaml",
        description: "parameter file (node_name: ros__parameters: layout)"}
- arg: {name: duration_s, default: "2000.0", description: "sim time to run [s] (0: until stopped)"}
- arg: {name: mode, default: "lockstep", description: "lockstep or realtime"}
- arg: {name: real_time_factor, default: "1.0", description: "sim s per wall s (realtime mode)"}
- arg: {name: start_paused, default: "false",
        description: "plant waits for paused:=false (the runner sets it once the graph is discovered)"}
- arg: {name: record, default: "false", description: "run the bag recorder"}
- arg: {name: record_dir, default: "runs/bag", description: "bag directory (record:=true)"}
- arg: {name: rt_priority, default: "0",
        description: "SCHED_FIFO priority of the plant, controller and commander (0: normal; for realtime mode)"}
- arg: {name: foxglove, default: "false", description: "run the live Foxglove WebSocket view"}
- arg: {name: foxglove_port, default: "8765", description: "its port on 127.0.0.1"}

- node:
    pkg: skintrace_plant
    exec: pipe_plant
    name: pipe_plant
    param:
    - {from: "$(var config)"}
    - {name: duration_s, value: "$(var duration_s)"}
    - {name: mode, value: "$(var mode)"}
    - {name: real_time_factor, value: "$(var real_time_factor)"}
    - {name: paused, value: "$(var start_paused)"}
    - {name: realtime_priority, value: "$(var rt_priority)"}

- node:
    pkg: skintrace_control
    exec: ladrc_controller
    name: ladrc_controller
    param:
    - {from: "$(var config)"}
    - {name: realtime_priority, value: "$(var rt_priority)"}

- node:
    pkg: skintrace_control
    exec: frequency_commander
    name: frequency_commander
    param:
    - {from: "$(var config)"}
    - {name: realtime_priority, value: "$(var rt_priority)"}

- node:
    pkg: skintrace_bringup
    exec: bag_recorder
    name: bag_recorder
    if: "$(var record)"
    param:
    - {from: "$(var config)"}
    - {name: output_dir, value: "$(var record_dir)"}

- node:
    pkg: skintrace_bringup
    exec: foxglove_bridge
    name: foxglove_bridge
    if: "$(var foxglove)"
    param:
    - {name: port, value: "$(var foxglove_port)"}
