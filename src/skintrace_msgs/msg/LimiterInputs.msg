# What the temperature limiter reads for one sample: its own temperature sensor (a second
# sensor on the pipe, not the controller's) and the converter's readings of the interval
# before. In the field the limiter reads these over its own connection.
std_msgs/Header header            # stamp: sim time t_k of the sample [s, ns]; frame_id: circuit
float64 temperature_c             # the limiter's own sensor at t_k [degC]
float64 leakage_ma                # earth leakage current over [t_k - h, t_k) [mA] (NaN when not measured)
float64 current_a                 # heater current over [t_k - h, t_k) [A] (NaN when not measured)
float64 voltage_v                 # heater voltage over [t_k - h, t_k) [V] (NaN when not measured)
bool output_on                    # the converter's output was on over [t_k - h, t_k) [-]
