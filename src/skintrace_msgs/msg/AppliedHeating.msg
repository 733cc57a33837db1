# What the converter (the plant node plays it) actually applied over one sample
# interval [stamp, stamp + h): the authority on the heating power, after its own
# frequency limit and command watchdog. The controller's observer, anti-windup
# and every restart start from this measured value, not from a command echo.
# header.stamp is the stamp of the temperature sample the interval begins at.
std_msgs/Header header            # stamp: sim time t_k of the sample the interval belongs to [s, ns]; frame_id: circuit

uint64 step                       # sample index k of the interval [-]
float64 sample_period_s           # length h of the interval [s]
float64 frequency_hz              # supply frequency applied over the interval [Hz]
float64 power_w                   # heating power applied, P(f) from the converter's nonlinearity [W]
float64 commanded_frequency_hz    # frequency of the command it applied (NaN when none arrived) [Hz]
uint64 command_stamp_ns           # header stamp of that command [ns] (0 when none arrived)
bool command_received             # a FrequencyCommand for this interval (lockstep) or a fresh one (realtime) was applied [-]
bool limited                      # the converter's own frequency limit clipped the command [-]
bool watchdog                     # the converter's own command watchdog acted: 0 Hz because commands stopped [-]
# The converter's electrical readings over the interval, and the limiter's enable it applied
float64 current_a                 # heater current measured over the interval [A] (NaN when not measured)
float64 voltage_v                 # heater voltage measured over the interval [V] (NaN when not measured)
float64 leakage_ma                # earth leakage current measured over the interval [mA] (NaN when not measured)
bool output_on                    # the converter's output was switched on over the interval [-]
bool enable_required              # the converter heats only under a limiter's enable lease [-]
bool enabled                      # the enable lease allowed heating over the interval [-]
string enable_reason              # why not, when not enabled ('enabled' otherwise)
