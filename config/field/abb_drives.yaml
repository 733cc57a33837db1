# A register profile that follows the conventions of the ABB Drives communication
# profile: the control word and its start sequence (0x0476 ready to switch on,
# 0x0477 ready to operate, 0x047F operation), a fault reset on the rising edge of
# bit 7, status bits 0 ready to switch on, 1 ready to operate, 2 operation enabled,
# 3 tripped, 4 OFF2 inactive, 5 OFF3 inactive, 6 switch-on inhibited, 7 alarm,
# 8 at setpoint, 9 remote; the reference as 20000 = 100 % of the drive's own
# frequency scaling parameter; the control word, the reference, the status word and
# the first actual value at the start of the holding registers, drive parameters at
# 100 x group + index - 1. It is NOT a certified vendor register map: the parameter
# addresses below are illustrative; take every address and scaling of a real drive
# from its manual and the drive's own parameter settings.
#
# The temperature inputs are a 4-20 mA transmitter module (raw value in uA:
# 4000 uA = -50 degC, 20000 uA = 150 degC, so 80 uA per K and 8000 uA at 0 degC),
# served here by the same unit as the drive.
name: abb_drives
description: ABB Drives profile conventions (not a certified vendor map)
unit_id: 1
word_order: big
comm_loss_timeout_s: 0.5   # the drive's fieldbus comm-loss timeout (a drive parameter)
comm_loss_action: stop
limiter_lease_timeout_s: 2.0   # the drive's lease on the limiter's enable (wall s)

reference:
  full_scale: 20000        # REF1 20000 = 100 % of the scaling parameter
  scaling_hz: 300.0        # the drive's frequency scaling parameter; >= f_max_hz

registers:
  control_word: {address: 0, table: holding, type: uint16}
  frequency_reference: {address: 1, table: holding, type: uint16, scale: 66.6666667,
                        unit: Hz}
  status_word: {address: 3, table: holding, type: uint16}
  actual_frequency: {address: 4, table: holding, type: int16, scale: 66.6666667, unit: Hz}
  output_current: {address: 106, table: holding, type: uint16, scale: 10.0, unit: A}
  output_power: {address: 112, table: holding, type: int32, scale: 1.0, unit: W}
  fault_code: {address: 400, table: holding, type: uint16}
  # the independent limiter's enable lease (a heartbeat only the limiter writes over its
  # own connection, 0 = off): a convention of this profile, to be mapped on a real drive
  # to a fieldbus data word that is the drive's run-enable (or OFF2) source, with the
  # drive's own supervision of that word as the lease; not a certified vendor map, and
  # no replacement for the certified hardware cut-out (docs/safety.md)
  limiter_enable: {address: 10, table: holding, type: uint16}
  # the input module
  temperature: {address: 0, table: input, type: uint16, scale: 80.0, offset: 8000.0,
                unit: degC, min: -50.0, max: 150.0}
  temperature_2: {address: 1, table: input, type: uint16, scale: 80.0, offset: 8000.0,
                  unit: degC, min: -50.0, max: 150.0}
  temperature_3: {address: 2, table: input, type: uint16, scale: 80.0, offset: 8000.0,
                  unit: degC, min: -50.0, max: 150.0}
  temperature_status: {address: 3, table: input, type: uint16}
  earth_leakage: {address: 4, table: input, type: uint16, scale: 10.0, unit: mA}
  # the limiter's own sensor: a second 4-20 mA channel (same span as the inputs above)
  # and its status bits; the limiter applies its own plausibility range
  limiter_temperature: {address: 5, table: input, type: uint16, scale: 80.0, offset: 8000.0,
                        unit: degC}
  limiter_temperature_status: {address: 6, table: input, type: uint16}

control_word:
  bits: {switch_on: 0, off2: 1, off3: 2, run: 3, ramp_out_zero: 4, ramp_hold: 5, ramp_in_zero: 6,
         fault_reset: 7, remote: 10}
  sequences:
    start: [0x0476, 0x0477, 0x047F]
    stop: [0x0476]                    # OFF1: ramp stop, ready to switch on again
    coast: [0x0474]                   # OFF2: coast stop
    fault_reset: [0x0476, 0x04F6, 0x0476]

status_word:
  bits: {ready: 0, ready_run: 1, running: 2, fault: 3, off2_inactive: 4, off3_inactive: 5,
         switch_on_inhibited: 6, alarm: 7, at_setpoint: 8, remote: 9}

temperature_status:
  stride: 4
  bits: {open_circuit: 0, short_circuit: 1, out_of_range: 2}
