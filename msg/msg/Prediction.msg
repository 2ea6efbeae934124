# The predicted band of vibration amplitude at the monitored point for one shaft-speed sample.
# Published on ~/prediction for every speed sample. SI units (REP 103).

uint8 DIRECTION_X = 0
uint8 DIRECTION_Y = 1

# How lower/upper were obtained.
uint8 BOUNDS_INTERVAL = 0   # min/max over the uncertain-parameter box (the paper's bounds)
uint8 BOUNDS_QUANTILE = 1   # quantiles of the output distribution

# Which band this is.
uint8 BAND_PRIOR = 0        # uncalibrated: the configured parameter boxes (a population of machines)
uint8 BAND_CALIBRATED = 1   # the posterior predictive band of this machine (see ~/calibration)

std_msgs/Header header      # stamp: the speed sample's stamp (or its arrival time if unstamped)
float64 shaft_speed         # shaft speed the band is for [rad/s]
uint32 monitored_node       # finite-element node index of the monitored point
uint8 direction             # DIRECTION_X or DIRECTION_Y
float64 mean                # mean amplitude [m | m/s | m/s^2, see quantity]
float64 std                 # standard deviation of the amplitude [m | m/s | m/s^2, see quantity]
float64 lower               # lower bound of the amplitude [m | m/s | m/s^2, see quantity]
float64 upper               # upper bound of the amplitude [m | m/s | m/s^2, see quantity]
float64 alarm_threshold     # upper * (1 + margin), capped by the absolute limit; NaN out of range [m | m/s | m/s^2, see quantity]
uint8 bounds_kind           # BOUNDS_INTERVAL or BOUNDS_QUANTILE
bool in_range               # false: speed outside the surrogate's range, band not trustworthy
uint64 surrogate_id         # which surrogate made this prediction (bumped at every rebuild)
uint8 band_source           # BAND_PRIOR or BAND_CALIBRATED
uint64 calibration_id       # the calibration the band comes from; 0 for the prior band
bool alarm_armed            # false: no alarm decision on this band (uncalibrated, configured disarmed)
# Which monitored channel (order, location, direction, quantity) the band is for.
string channel              # "measured" for the channel fed on vibration/measured, else tracking.channels[].name
float64 order               # order of the pinion speed the band is for: 1 = 1X, 46 = gear mesh [-]
uint8 quantity              # Waveform.QUANTITY_*: the mean/std/lower/upper above are then in [m | m/s | m/s^2]
# Where the next *measurement* should fall: the band of the amplitude (its spread and the model's
# error) and the measurement noise together, at measurement_coverage (docs/design.md, Detection).
# On a calibrated band the noise is the calibration's estimate, on the prior band node.detection.prior_noise.
float64 measurement_lower   # NaN without a band [m | m/s | m/s^2, see quantity]
float64 measurement_upper   # NaN without a band [m | m/s | m/s^2, see quantity]
float64 measurement_coverage # [-]
