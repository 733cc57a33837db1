# The flow meter of the line: the oil flow over one sample interval [stamp, stamp + h),
# published by the plant with each temperature sample (the announced flow of an
# operating scenario, or the flow parameter), read by the controller in lockstep.
# header.stamp is the stamp of the temperature sample the interval begins at.
std_msgs/Header header            # stamp: sim time t_k of the sample [s, ns]; frame_id: line

float64 velocity_m_s              # mean oil velocity over the interval, 0 at a shutdown [m/s]
float64 mass_flow_kg_per_s        # oil mass flow rho A v (NaN when the plant has no line data) [kg/s]
