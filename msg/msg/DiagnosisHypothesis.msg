# One cause of a change, weighed (see Diagnosis.msg).

string name          # bearing_damping, bearing_stiffness, mesh_stiffness, excitation, sensor_gain, sensor_drift, sensor_flat
string label         # what an operator reads
float64 probability  # posterior probability among the causes weighed (equal priors) [-]
float64 size         # the change it would be: relative change of its parameter (posterior median) [-]
float64 size_lower   # lower end of its interval (Diagnosis.interval) [-]
float64 size_upper   # upper end [-]
bool in_set          # the data cannot tell it from the best fitting cause
