# The calibration of the model to this machine: where commissioning stands and, once calibrated,
# what was learned. Published on ~/calibration (reliable, transient-local) at every change.

uint8 STATE_UNCALIBRATED = 0  # the prior band serves; not learning
uint8 STATE_LEARNING = 1      # the prior band serves; gathering healthy samples
uint8 STATE_CALIBRATING = 2   # the data requirements are met; calibration runs in the background
uint8 STATE_CALIBRATED = 3    # the calibrated (posterior predictive) band serves

std_msgs/Header header
uint8 state                   # one of STATE_*
uint64 calibration_id         # calibration in force; 0 for none
uint64 surrogate_id           # surrogate serving now
string message                # what happened last (a refusal says why; nothing was applied then)
uint64 attempts               # calibrations asked for since start
uint64 refused                # of which refused
# The data: gathered so far while learning, or calibrated on.
uint64 samples                # paired (speed, measured) samples
uint64 samples_needed         # data requirement
float64 speed_low             # lowest bin speed [rad/s]
float64 speed_high            # highest bin speed [rad/s]
float64 span_needed           # data requirement on the speed span [rad/s]
# The fit of the calibration in force (NaN without one).
float64 noise                 # measurement noise estimated without the model (relative) [-]
float64 misfit                # residual noise over that noise: ~1 fits; above the limit, refused [-]
float64 model_error           # relative model error added to the band [-]
float64 max_rhat              # worst split R-hat [-]
float64 min_ess               # smallest effective sample size [-]
string regime                 # level_only, level_and_shape or nothing: what the data identified
string source                 # where the calibration's data came from
gearbox_monitor_msgs/PosteriorSummary[] unknowns
