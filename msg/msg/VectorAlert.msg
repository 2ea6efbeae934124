# The vector test of one tracked order with a keyphasor: its amplitude and phase together against a
# baseline learned on the model's shape (the measured vector divided by the model's response at the
# block's speed is a constant while the machine is healthy), a two-sided CUSUM on each component.
# Published transient-local on ~/<channel>/vector_alert at start, at each change and when the
# decision changes. See docs/design.md, "Detection", "The vector test".

uint8 AMPLITUDE_NONE = 0
uint8 AMPLITUDE_UP = 1          # the vector grew against its baseline
uint8 AMPLITUDE_DOWN = 2        # it shrank
uint8 PHASE_NONE = 0
uint8 PHASE_LEAD = 1            # its phase grew (x = A cos(order * theta + phi): phi up)
uint8 PHASE_LAG = 2             # its phase fell

uint8 DECISION_EVALUATED = 0
uint8 DECISION_LEARNING = 1     # learning the baseline on a new band: no alert yet
uint8 DECISION_NO_PHASE = 2     # no block with a phase yet (no keyphasor), or no shape
uint8 DECISION_DISABLED = 3     # node.detection.enabled is false

std_msgs/Header header
string channel                  # the channel (tracking.channels[].name)
float64 order                   # its order [-]
uint8 decision                  # one of DECISION_*
uint8 amplitude_state           # one of AMPLITUDE_*
uint8 phase_state               # one of PHASE_*
builtin_interfaces/Time raised_at # when the earliest change in force was alerted (zero if none)
builtin_interfaces/Time onset     # the earliest estimated start of a change in force (zero if none)
float64 amplitude_change        # relative change of the amplitude in force; NaN if none [-]
float64 phase_change            # change of the phase in force; NaN if none [rad]
float64 reference_speed         # speed the baseline is drawn at (median of the learned); NaN while learning [rad/s]
float64 baseline_amplitude      # the healthy vector there; NaN while learning [m | m/s | m/s^2, see OrderTrack.quantity]
float64 baseline_phase          # [rad]
float64 acceptance_lower        # acceptance region of one measurement there, at node.detection.coverage [m | m/s | m/s^2]
float64 acceptance_upper        # [m | m/s | m/s^2]
float64 acceptance_half_angle   # its half-width in phase [rad]
float64 amplitude_noise         # the learned noise sigma of ln(amplitude) [-]
float64 phase_noise             # and of the phase [rad]
float64 statistic_up            # CUSUM statistics of the four directions [-]
float64 statistic_down          # [-]
float64 statistic_lead          # [-]
float64 statistic_lag           # [-]
float64 threshold               # their threshold: each component at twice false_alarm_interval [-]
float64 false_alarm_interval    # mean operating time between false alerts of the pair [s]
uint64 surrogate_id             # surrogate of the band the shape is from
