# A stamped shaft speed: the time it was measured, and the speed (the node's `speed_type:
# stamped`). Predictions made from it carry this stamp.

std_msgs/Header header
float64 speed               # shaft speed, in the node's speed_unit (rad/s by default, REP 103)
