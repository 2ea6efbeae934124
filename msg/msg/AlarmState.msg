# State of the vibration alarm. Published transient-local on ~/alarm whenever it changes and at ~1 Hz.

uint8 STATE_NORMAL = 0      # no exceedance
uint8 STATE_PENDING = 1     # exceeding, waiting for the on-delay
uint8 STATE_ACTIVE = 2      # alarm raised, condition present
uint8 STATE_CLEARING = 3    # below the clear level, waiting for the off-delay (still raised)
uint8 STATE_LATCHED = 4     # condition cleared, latch held until acknowledged (still raised)

uint8 DECISION_EVALUATED = 0
uint8 DECISION_OUT_OF_RANGE = 1   # speed outside the surrogate's range: no alarm decision
uint8 DECISION_NO_MEASUREMENT = 2 # no usable measurement yet
uint8 DECISION_NOT_ARMED = 3      # not armed: uncalibrated prior band, configured disarmed
uint8 DECISION_STALE = 4          # the speed input is stale: delays restarted, a raised alarm held

std_msgs/Header header
uint8 state                 # one of STATE_*
bool asserted               # the alarm output: ACTIVE, CLEARING or LATCHED
bool latched                # a latch is held until acknowledged
uint8 decision              # one of DECISION_*
float64 measured            # last measured amplitude; NaN if none [m]
float64 lower               # lower bound of the band at the current speed [m]
float64 upper               # upper bound of the band at the current speed [m]
float64 threshold           # alarm threshold; NaN without a decision [m]
float64 residual            # measured - threshold; NaN without a decision [m]
float64 shaft_speed         # speed of the band [rad/s]
uint64 surrogate_id         # surrogate that made the band
uint64 calibration_id       # calibration of the band; 0 for the uncalibrated prior band
string channel              # channel of this alarm (see Prediction.channel)
float64 order               # its order [-]
