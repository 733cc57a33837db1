# The temperature limiter's state after each sample (what the controller and an operator see;
# neither can change it through this topic).
std_msgs/Header header            # stamp: sim time t_k of the sample decided [s, ns]; frame_id: circuit
string mode                       # 'waiting' (no valid reading yet), 'armed' or 'tripped' (latched)
bool enable                       # the enable it gives the converter for [t_k, t_k + h) [-]
string cause                      # the latched trip's cause ('' when not tripped)
bool test                         # the latched trip came from the ground-fault test button [-]
string[] alarms                   # active alarms: ground_fault, current_while_off, resistance_drift
float64 temperature_c             # its own sensor at t_k [degC]
float64 limit_c                   # its trip limit [degC]
float64 hysteresis_k              # a reset needs temperature_c < limit_c - hysteresis_k [K]
float64 leakage_ma                # earth leakage assessed [mA] (NaN when not measured)
float64 ground_fault_alarm_ma     # alarm level [mA]
float64 ground_fault_trip_ma      # trip level [mA]
float64 resistance_ohm            # heating element resistance trended from V / I [ohm] (NaN: none)
uint32 trips                      # trips since the limiter started [-]
uint32 reset_failures             # wrong reset credentials in a row since the last right one [-]
float64 reset_locked_s            # wall time left of the reset lockout [s] (0: not locked out)
