# Internal state of the heating controller at one sample (for analysis and tuning).
# header.stamp is the stamp of the temperature sample processed.
std_msgs/Header header       # stamp: sim time of the temperature sample [s, ns]; frame_id: circuit

string controller_type       # "ladrc" or "pid"
string mode                  # "run", "safe_hold", "safe_zero", "tripped", "init", "wait_link" (start/restart: the path to the converter is not yet matched both ways; no sample is acted on)
float64 setpoint_c           # temperature setpoint [degC]
float64 measurement_c        # temperature measurement used [degC] (NaN if rejected)
float64 predicted_c          # dead-time-compensated (predicted) output fed to the observer [degC]

# Extended state observer (LADRC). z[0..order-1]: output and its derivatives
# [degC, degC/s]; the last entry is the total disturbance f_hat [degC/s^order].
float64[] observer_states    # z: output [degC], its derivatives [degC/s^i], last = f_hat [degC/s^order]
float64 total_disturbance    # estimated total disturbance f_hat [degC/s^order]

# Control law terms; power = (u0 - f_hat) / b0 for LADRC, kp/ki/kd terms for PID [W]
float64 proportional_term_w  # proportional part of the law (LADRC: k_p (r - z1) / b0; PID: kp e) [W]
float64 integral_term_w      # integral part (PID); 0 for LADRC [W]
float64 derivative_term_w    # derivative part (LADRC order 2: -k_d z2 / b0; PID: on measurement) [W]
float64 disturbance_term_w   # -f_hat / b0 for LADRC [W]
float64 power_w              # power requested after limits [W]
float64 applied_power_w      # power actually applied (recomputed from the frequency) [W]

# Alarm flags (self-clearing unless noted)
bool alarm_low_temperature    # measurement below the low alarm limit [-]
bool alarm_high_temperature   # measurement above the high alarm limit [-]
bool alarm_sensor_failure     # NaN/inf, out-of-range, stale or out-of-order samples [-]
bool trip_over_temperature   # latched: frequency held at 0 until ResetTrip is called

# Why the controller is in its present mode, and the latched trip (added fields)
string mode_reason            # cause of the last mode change, e.g. "stale: no valid sample for 40 s" [-]
float64 trip_temperature_c    # the valid measurement that latched the trip [degC]; NaN while no trip is latched
string trip_cause             # what latched the trip, e.g. "over-temperature 112.5 >= 110 degC"; "" while none
float64 low_alarm_limit_c     # low alarm limit in force (setpoint-relative or absolute) [degC]
float64 high_alarm_limit_c    # high alarm limit in force (setpoint-relative or absolute) [degC]

# Start/restart protocol and converter feedback (/heating/applied)
bool link_ready              # the commander is matched both ways and the return path (the converter's reports, or the commander's echo without a converter) is matched here [-]
bool converter_feedback      # applied_power_w is the converter's measured value (/heating/applied), not the commander's echo [-]
float64 converter_power_w    # newest power the converter reported applied [W] (NaN before any report)
