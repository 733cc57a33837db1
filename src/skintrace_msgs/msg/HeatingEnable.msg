# One beat of the heating-enable lease from the temperature limiter to the converter. The
# converter heats only while the newest beat says enable and is fresh (no more than its
# missed-beat limit of sample periods old): a limiter that stops beating stops the heating.
std_msgs/Header header            # stamp: sim time t_k of the limiter sample the beat answers [s, ns]; frame_id: circuit
bool enable                       # heating allowed over [t_k, t_k + h) [-]
uint64 sequence                   # beat counter of this limiter process [-]
string reason                     # 'armed', or why the enable is off
