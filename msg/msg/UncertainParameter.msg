# Update of one uncertain parameter (mesh stiffness, bearing stiffness or bearing damping), each on
# its own transient-local topic. The parameter is uniform on [s*k0*(1 - deviation), s*k0*(1 + deviation)]
# where k0 is the configured nominal value (one number for the mesh, 16 coefficients for the bearings)
# and s the scale below: a scale is the one number that applies to all coefficients alike.

std_msgs/Header header
float64 scale               # multiplies the configured nominal; 1 = as configured, > 0 [-]
float64 deviation           # deviation coefficient xi of the interval, 0 < xi < 1 [-]
