# The paper scenario over the field boundary, as a ROS 2 YAML launch description: the
# simulated field device (a frequency converter and a temperature input module behind
# one Modbus TCP server on 127.0.0.1, driven by the plant model at real_time_factor),
# converter_bridge and temperature_bridge (its Modbus TCP clients), the controller,
# the commander, the independent temperature limiter (its own process and its own Modbus
# TCP connection: its own input register, its enable lease in the drive's limiter_enable)
# and the recorder. It runs the same under
# `ros2 launch skintrace_bringup field.launch.yaml` and under
# `./skintrace up --launch field.launch.yaml --real-time-factor R`.
#
# Time: temperature_bridge samples every h / R wall seconds and, with sim_clock:=true,
# publishes /clock = k h: the circuit's sim time at the factor R (the controller and the
# commander count in it). On a real pipe: device:=false, host/port of the converter,
# real_time_factor:=1, sim_clock:=false and a parameter file without use_sim_time
# (docs/field.md).
# The run ends when temperature_bridge reaches duration_s (on_exit: shutdown).
launch:
- arg: {name: config, default: "$(find-pkg-share skintrace_bringup)/config/field.yaml",
        description: "parameter file (node_name: ros__parameters: layout)"}
- arg: {name: duration_s, default: "2000.0", description: "sim time to run [s] (0: until stopped)"}
- arg: {name: real_time_factor, default: "1.0",
        description: "sim s per wall s: the device's model and the bridges' sampling"}
- arg: {name: mode, default: "realtime",
        description: "accepted for up's flags: a field circuit always runs on its sample clock"}
- arg: {name: start_paused, default: "false",
        description: "temperature_bridge waits for paused:=false (the runner sets it once the graph is discovered)"}
- arg: {name: sim_clock, default: "true", description: "temperature_bridge publishes /clock (R x wall time)"}
- arg: {name: device, default: "true", description: "start the simulated field device"}
- arg: {name: host, default: "127.0.0.1", description: "Modbus TCP server of the converter and the input module"}
- arg: {name: port, default: "15020", description: "its TCP port"}
- arg: {name: profile, default: "generic", description: "register profile (name or file)"}
# (a substitution is one argument under ros2 launch, however many words it holds: the
# device splits device_args itself)
- arg: {name: device_args, default: "",
        description: "more arguments of the simulated device (e.g. --fault drop@500:30)"}
- arg: {name: limiter, default: "true",
        description: "run the independent temperature limiter over its own Modbus connection; the simulated drive then heats only under its enable lease"}
- arg: {name: limiter_config, default: "$(find-pkg-share skintrace_bringup)/config/limiter.yaml",
        description: "the limiter's parameter file (its settings are read-only)"}
- arg: {name: record, default: "false", description: "run the bag recorder"}
- arg: {name: record_dir, default: "runs/bag", description: "bag directory (record:=true)"}
- arg: {name: rt_priority, default: "0", description: "SCHED_FIFO priority of the loop's nodes (0: normal)"}
- arg: {name: foxglove, default: "false", description: "run the live Foxglove WebSocket view"}
- arg: {name: foxglove_port, default: "8765", description: "its port on 127.0.0.1"}

# The first sample waits for its readers: the controller and the converter bridge, and the
# recorder when one runs (so the bag is complete from sample 0).
- let: {name: temperature_readers, value: "2"}
- group:
    if: "$(var record)"
    scoped: false
    children:
    - let: {name: temperature_readers, value: "3"}

# With the limiter the simulated drive's run enable is its heartbeat (the profile's
# limiter_enable register, limiter_lease_timeout_s); without it the register is not enforced
- let: {name: limiter_lease, value: "off"}
- group:
    if: "$(var limiter)"
    scoped: false
    children:
    - let: {name: limiter_lease, value: "on"}

- node:
    pkg: skintrace_bringup
    exec: field_device
    name: field_device
    if: "$(var device)"
    output: log
    args: >-
      --port $(var port) --profile $(var profile) --real-time-factor $(var real_time_factor)
      --config $(var config) --limiter-lease $(var limiter_lease) --device-args=$(var device_args)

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
    - {name: realtime_priority, value: "$(var rt_priority)", type: int}

- node:
    pkg: skintrace_field
    exec: converter_bridge
    name: converter_bridge
    output: log
    respawn: "true"
    respawn_delay: 1.0
    param:
    - {from: "$(var config)"}
    - {name: host, value: "$(var host)", type: str}
    - {name: port, value: "$(var port)", type: int}
    - {name: profile, value: "$(var profile)", type: str}
    - {name: real_time_factor, value: "$(var real_time_factor)", type: float}
    - {name: realtime_priority, value: "$(var rt_priority)", type: int}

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
    # a field circuit runs on its sample clock: answers can be late, and the commander's
    # echo alone is never taken as the applied power (converter_feedback auto waits for
    # the converter's reports)
    - {name: time_mode, value: realtime}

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

# the independent limiter: its own process, its own connection to the device (not the
# bridges'), its own sample clock (io_period_s of wall time); respawned like the
# controller, it comes back latched when its configuration sets state_file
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
    - {name: io, value: modbus}
    - {name: host, value: "$(var host)", type: str}
    - {name: port, value: "$(var port)", type: int}
    - {name: profile, value: "$(var profile)", type: str}
    - {name: real_time_factor, value: "$(var real_time_factor)", type: float}
    # its link back soon after an outage: the lease has taken the heat off meanwhile,
    # and a silence of stale_timeout_s would latch a sensor_stale trip
    - {name: backoff_max_s, value: 0.5}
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
