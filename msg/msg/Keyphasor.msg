# Once-per-revolution reference pulses of the pinion shaft (a keyphasor or an optical tachometer):
# each pulse marks shaft angle 0. Published on `keyphasor` as the pulses come (one message may carry
# several). With pulses the node tracks amplitude and phase; without, amplitude only, from the speed.

std_msgs/Header header             # stamp: when the message was sent
builtin_interfaces/Time[] pulses   # pulse times since the previous message, ascending
