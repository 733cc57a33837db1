# A generic register list for a frequency converter and a temperature input module
# that share one Modbus TCP unit (the simulated field device serves it). Addresses
# are 0-based, as on the wire. Engineering value = (raw - offset) / scale.
name: generic
description: generic register list (one unit for the drive and the input module)
unit_id: 1
word_order: big
comm_loss_timeout_s: 0.5
comm_loss_action: stop
# the drive's lease on the limiter's enable (registers.limiter_enable): 0 written, or no
# change of the heartbeat for this long (wall), and the drive coasts
limiter_lease_timeout_s: 2.0

registers:
  # holding registers: written by the converter bridge
  frequency_reference: {address: 0, table: holding, type: uint16, scale: 10.0, unit: Hz}
  control_word: {address: 1, table: holding, type: uint16}
  keep_alive: {address: 2, table: holding, type: uint16}
  # the independent limiter's enable lease: a heartbeat only the limiter writes, over
  # its own connection (0 = off). A convention of this profile: on a real drive it is a
  # fieldbus data word mapped to the drive's run-enable (or OFF2) source, not a
  # certified vendor map, and it does not replace the certified hardware cut-out
  # (docs/safety.md)
  limiter_enable: {address: 20, table: holding, type: uint16}
  # input registers: the drive's actual values
  actual_frequency: {address: 0, table: input, type: uint16, scale: 10.0, unit: Hz}
  output_power: {address: 1, table: input, type: float32, word_order: little, scale: 1.0,
                 unit: W, min: -1000.0, max: 1000000.0}
  output_current: {address: 3, table: input, type: uint16, scale: 10.0, unit: A}
  status_word: {address: 4, table: input, type: uint16}
  fault_code: {address: 5, table: input, type: uint16}
  earth_leakage: {address: 6, table: input, type: uint16, scale: 10.0, unit: mA}
  # the input module: RTD inputs in 0.1 degC, status 4 bits per input
  temperature: {address: 10, table: input, type: int16, scale: 10.0, unit: degC,
                min: -60.0, max: 250.0}
  temperature_2: {address: 11, table: input, type: int16, scale: 10.0, unit: degC,
                  min: -60.0, max: 250.0}
  temperature_3: {address: 12, table: input, type: int16, scale: 10.0, unit: degC,
                  min: -60.0, max: 250.0}
  temperature_status: {address: 13, table: input, type: uint16}
  # the limiter's own sensor (a second RTD on the pipe, its own input channel) and its
  # status bits (the layout of temperature_status.bits); no min/max here: the limiter
  # applies its own plausibility range and open-circuit rule
  limiter_temperature: {address: 20, table: input, type: int16, scale: 10.0, unit: degC}
  limiter_temperature_status: {address: 21, table: input, type: uint16}

control_word:
  bits: {switch_on: 0, off2: 1, fault_reset: 2}
  sequences:
    start: [2, 3]            # enable (off2 released), then on: the rising edge starts
    stop: [2]                # on cleared: ramp to 0 Hz, stay enabled
    coast: [0]               # enable cleared: output off at once
    fault_reset: [2, 6, 2]   # reset bit 0 -> 1 -> 0: the rising edge resets

status_word:
  bits: {ready: 0, running: 1, fault: 2, comm_loss: 3, alarm: 4}

temperature_status:
  stride: 4
  bits: {open_circuit: 0, short_circuit: 1, out_of_range: 2}
