# What a change the early warning raised is: each one-parameter cause weighed on the data since the
# change's estimated onset, with the calibrated band as the healthy reference (docs/design.md,
# "Diagnosis"). Published transient-local on ~/diagnosis once node.diagnosis.min_samples measurements
# followed the onset of a change raised, then every node.diagnosis.update_interval while it lasts; a
# late joiner gets the latest.

std_msgs/Header header
string channel                      # channel of the change (see Prediction.channel)
builtin_interfaces/Time onset       # the change's estimated start
builtin_interfaces/Time last_sample # the last measurement the diagnosis used
uint32 samples                      # measurements since the onset
uint32 reference_samples            # healthy measurements before it
float64 speed_min                   # lowest speed seen since the onset [rad/s]
float64 speed_max                   # highest [rad/s]
DiagnosisHypothesis[] hypotheses    # every cause weighed, most probable first
bool explained                      # the most probable one explains the data since the onset
float64 chi2                        # its chi-squared after the onset [-]
float64 chi2_dof                    # the degrees of freedom [-]
float64 chi2_limit                  # the limit at node.diagnosis.fit_level [-]
float64 interval                    # coverage of the sizes' intervals [-]
string summary                      # one line for an operator
uint64 surrogate_id                 # surrogate of the band
uint64 calibration_id               # calibration of the band; 0 for the prior band
