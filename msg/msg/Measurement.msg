# A stamped measured vibration amplitude at the monitored point: the quantity the node predicts.

std_msgs/Header header
float64 amplitude           # measured amplitude [m]
