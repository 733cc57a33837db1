# Internal state of the heating controller at one sample (for analysis and tuning).
# header.stamp is the stamp of the temperature sample processed.
# The controller's states (ControllerState.mode; skintrace_control.controller_states)
string MODE_WAIT_LINK="wait_link"        # no path to the converter matched both ways: no sample is acted on
string MODE_WAIT_HISTORY="wait_history"  # first start held: the converter's reports lag the sample
string MODE_INIT="init"                  # link ready, no sample acted on yet: 0 W
string MODE_RUN="run"                    # normal control: the controller's request is sent
string MODE_BRIDGING="bridging"          # a heater gap inside the dead time: the power before the gap is held
string MODE_SAFE_HOLD="safe_hold"        # sensor failed (bad, stale or stuck): the last good power
string MODE_SAFE_ZERO="safe_zero"        # sensor failed (bad, stale or stuck): 0 W
string MODE_TRIPPED="tripped"            # over-temperature trip latched: 0 W until reset

std_msgs/Header header       # stamp: sim time of the temperature sample [s, ns]; frame_id: circuit

string controller_type       # "ladrc" or "pid"
string mode                  # the controller's state, one of the MODE_* constants above (docs/safety.md: states and transitions)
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
float64 applied_power_w      # newest power known applied: the converter's report (/heating/applied) when it has one, else the commander's echo (expected_power_w of the frequency it sent), else the request taken as applied after applied_power_timeout_s [W]

# Alarm flags (self-clearing unless noted)
bool alarm_low_temperature    # measurement below the low alarm limit [-]
bool alarm_high_temperature   # measurement above the high alarm limit [-]
bool alarm_sensor_failure     # NaN/inf or out-of-range sample, stale data, or a stuck (flatline) or noise-flatline sensor; an out-of-order sample alone does not raise it [-]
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

# Operating mode (shutdown and restart); `mode` above keeps its meaning (the supervision's)
string operating_mode         # 'maintain', 'shutdown_hold' or 'preheat' [-]
float64 effective_setpoint_c  # what the mode has the controller hold (maintain: the setpoint; shutdown_hold: protection + margin + offset; preheat: the ramp) [degC]
float64 coldest_c             # the coldest sensed point, the measurement the controller acts on [degC]
float64 no_touch_time_s       # predicted time until the coldest point reaches the protection temperature with no flow and no heating [s]; NaN when never
bool preheat_ready            # preheat has brought the coldest point to the restart temperature [-]
float64 flow_velocity_m_s     # newest flow from /pipe/flow [m/s]; NaN before any

# The independent temperature limiter as the controller sees it (limiter/state); the
# controller can neither reset it nor change its limit
string limiter_mode           # 'waiting', 'armed' or 'tripped'; '' before its first state [-]
bool limiter_tripped          # the limiter's trip is latched: the converter applies 0 W [-]
string limiter_cause          # the latched limiter trip's cause ('' when none), e.g. over_limit [-]
string[] limiter_alarms       # the limiter's active alarms: ground_fault, current_while_off, resistance_drift [-]
