# What a calibration learned about one unknown (see Calibration.msg). Values are factors on the
# configured nominal (excitation, stiffness and damping scales) or relative (noise), so [-].

string name                 # excitation, mesh_stiffness, bearing_stiffness, bearing_damping or noise
float64 mean                # posterior mean [-]
float64 std                 # posterior standard deviation [-]
float64 q05                 # 5 % point [-]
float64 q50                 # median [-]
float64 q95                 # 95 % point [-]
float64 prior_low           # lower end of the prior range [-]
float64 prior_high          # upper end of the prior range [-]
float64 width_ratio         # (q95 - q05) of the posterior over that of the prior: < 0.5 identified, > 0.9 not [-]
string identification       # identified, partly or not_identified
string edge                 # "", "lower" or "upper": the posterior presses against that side of its box
float64 rhat                # split R-hat of the chains (1 = converged) [-]
float64 ess                 # effective sample size [-]
