# The paper scenario as a ROS 2 YAML launch description. It runs the same under
# `ros2 launch skintrace_bringup paper.launch.yaml` (launch_ros) and under
# `./skintrace up --launch paper.launch.yaml` (the project's reader and runner, which
# start every node as its own process and honour the same node attributes).
#
# Typed values: a literal written in quotes stays a string in launch_ros, so numbers
# and lists are written bare; a value produced by $(var ...) is read as YAML, and
# `type: float` makes `duration_s:=0` a double as the parameter wants.
# The run ends when the plant ends (on_exit: shutdown: duration_s reached, or an
# error); duration_s:=0 runs until stopped. The controller, the commander and the
# recorder are started again respawn_delay (wall) seconds after they die.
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
- arg: {name: limiter, default: "true",
        description: "run the independent temperature limiter; the converter then heats only under its enable lease"}
- arg: {name: limiter_config, default: "$(find-pkg-share skintrace_bringup)/config/limiter.yaml",
        description: "the limiter's parameter file (its settings are read-only)"}
- arg: {name: opcua, default: "false", description: "run the OPC UA gateway for the DCS (opcua_gateway)"}
- arg: {name: opcua_port, default: "4840", description: "its port on 127.0.0.1 (endpoint opc.tcp://127.0.0.1:PORT/skintrace)"}
- arg: {name: opcua_users, default: "",
        description: "its users file (./skintrace opcua user add); without one it refuses to start"}
- arg: {name: opcua_pki, default: "opcua_pki",
        description: "its PKI folder (own/, trusted/certs/, rejected/certs/)"}
- arg: {name: opcua_allow_anonymous, default: "false",
        description: "lab only: the OPC UA gateway also offers security None and anonymous login"}
- arg: {name: container, default: "false",
        description: "every node below in one node_container process (one executor per circuit; the runner's --container)"}

# The plant's first sample waits for the controller's temperature subscription, and for
# the recorder's when one runs (so the bag is complete from sample 0).
- let: {name: temperature_readers, value: "1"}
- group:
    if: "$(var record)"
    scoped: false
    children:
    - let: {name: temperature_readers, value: "2"}

# With the limiter the converter heats only under its enable lease (0 W after 3 missed beats)
- let: {name: enable_lease_beats, value: "0"}
- group:
    if: "$(var limiter)"
    scoped: false
    children:
    - let: {name: enable_lease_beats, value: "3"}

# container:=true: the same nodes, built by node_container (it reads this file with
# container:=false and the same arguments) in one process
- group:
    unless: "$(var container)"
    scoped: false
    children:
    - node:
        pkg: skintrace_plant
        exec: pipe_plant
        name: pipe_plant
        output: log
        on_exit: shutdown
        param:
        - {from: "$(var config)"}
        - {name: duration_s, value: "$(var duration_s)", type: float}
        - {name: mode, value: "$(var mode)"}
        - {name: real_time_factor, value: "$(var real_time_factor)", type: float}
        - {name: paused, value: "$(var start_paused)", type: bool}
        - {name: realtime_priority, value: "$(var rt_priority)", type: int}
        - {name: min_temperature_subscribers, value: "$(var temperature_readers)", type: int}
        - {name: enable_lease_beats, value: "$(var enable_lease_beats)", type: int}

    - node:
        pkg: skintrace_control
        exec: ladrc_controller
        name: ladrc_controller
        output: log
        respawn: "true"
        respawn_delay: 2.0
        param:
        - {from: "$(var config)"}
        - {name: realtime_priority, value: "$(var rt_priority)", type: int}
        # realtime: answers can be late, the commander's echo alone is refused (docs/safety.md R14)
        - {name: time_mode, value: "$(var mode)"}

    - node:
        pkg: skintrace_control
        exec: frequency_commander
        name: frequency_commander
        output: log
        respawn: "true"
        respawn_delay: 2.0
        param:
        - {from: "$(var config)"}
        - {name: realtime_priority, value: "$(var rt_priority)", type: int}

    # the independent limiter: its own process, its own input (limiter/inputs), its own path
    # to the converter (heating/enable); respawned like the controller, it comes back latched
    # when its configuration sets state_file
    - node:
        pkg: skintrace_protection
        exec: temperature_limiter
        name: temperature_limiter
        if: "$(var limiter)"
        output: log
        respawn: "true"
        respawn_delay: 2.0
        param:
        - {from: "$(var limiter_config)"}
        - {name: realtime_priority, value: "$(var rt_priority)", type: int}

    - node:
        pkg: skintrace_bringup
        exec: bag_recorder
        name: bag_recorder
        if: "$(var record)"
        output: log
        respawn: "true"
        respawn_delay: 2.0
        param:
        - {from: "$(var config)"}
        - {name: output_dir, value: "$(var record_dir)", type: str}
        # respawned after a kill: a new bag beside the first (record_dir.1, ...)
        - {name: if_exists, value: next}
        - {name: subscribe_last, value: pipe/temperature}

    - node:
        pkg: skintrace_bringup
        exec: foxglove_bridge
        name: foxglove_bridge
        if: "$(var foxglove)"
        output: log
        param:
        - {name: port, value: "$(var foxglove_port)", type: int}

    - node:
        pkg: skintrace_bringup
        exec: opcua_gateway
        name: opcua_gateway
        if: "$(var opcua)"
        output: log
        param:
        - {name: port, value: "$(var opcua_port)", type: int}
        - {name: users_file, value: "$(var opcua_users)", type: str}
        - {name: pki_dir, value: "$(var opcua_pki)", type: str}
        - {name: allow_anonymous, value: "$(var opcua_allow_anonymous)", type: bool}

- node:
    pkg: skintrace_bringup
    exec: node_container
    if: "$(var container)"
    output: log
    on_exit: shutdown
    args: >-
      --launch $(find-pkg-share skintrace_bringup)/launch/paper.launch.yaml
      --arg config:=$(var config) --arg duration_s:=$(var duration_s) --arg mode:=$(var mode)
      --arg real_time_factor:=$(var real_time_factor) --arg start_paused:=$(var start_paused)
      --arg record:=$(var record) --arg record_dir:=$(var record_dir)
      --arg rt_priority:=$(var rt_priority) --arg foxglove:=$(var foxglove)
      --arg foxglove_port:=$(var foxglove_port) --arg limiter:=$(var limiter)
      --arg limiter_config:=$(var limiter_config) --arg opcua:=$(var opcua)
      --arg opcua_port:=$(var opcua_port) --arg opcua_users:=$(var opcua_users)
      --arg opcua_pki:=$(var opcua_pki) --arg opcua_allow_anonymous:=$(var opcua_allow_anonymous)
