# The early warning of one channel: a shift of the measurements against where they should fall,
# found by a two-sided sequential test (CUSUM) on the calibrated residual, long before the threshold
# alarm (~/alarm, the protection level) would rise. Published transient-local on ~/alert whenever it
# changes and at every diagnostics period. See docs/design.md, "Detection".

uint8 STATE_NONE = 0        # no change in force
uint8 STATE_UP = 1          # the measurements rose above their prediction
uint8 STATE_DOWN = 2        # the measurements fell below their prediction

uint8 DECISION_EVALUATED = 0
uint8 DECISION_LEARNING = 1       # learning the residuals' correlation on a new band: no alert yet
uint8 DECISION_NO_BAND = 2        # no band of the measurement (out of range, not armed, no speed)
uint8 DECISION_DISABLED = 3       # node.detection.enabled is false

std_msgs/Header header
uint8 state                 # one of STATE_*
uint8 decision              # one of DECISION_*
builtin_interfaces/Time raised_at # when the change in force was alerted (zero if none)
builtin_interfaces/Time onset     # its estimated start (zero if none)
float64 change              # relative change of the amplitude since the onset; NaN if none [-]
float64 shift               # the same in measurement-noise sigma; NaN if none [-]
float64 residual            # standardized residual of the last measurement [-]
float64 measured            # last measured amplitude; NaN if none [m]
float64 measurement_lower   # where the next measurement should fall [m]
float64 measurement_upper   # [m]
float64 statistic_up        # CUSUM statistic of a rise [-]
float64 statistic_down      # CUSUM statistic of a fall [-]
float64 threshold           # their threshold, from node.detection.false_alarm_interval [-]
float64 false_alarm_interval # mean operating time between false alerts it is set for [s]
uint64 surrogate_id         # surrogate of the band
uint64 calibration_id       # calibration of the band; 0 for the prior band
string channel              # channel of this alert (see Prediction.channel)
float64 order               # its order [-]
