# A block of raw samples from one vibration sensor, evenly spaced in time: what a proximity probe or
# an accelerometer delivers (docs/design.md §Order tracking). Published on `vibration/waveform`, one
# message per block (e.g. 100 ms); the node tracks the configured orders in it. SI units (REP 103).

uint8 QUANTITY_DISPLACEMENT = 0   # samples in [m] (proximity probe)
uint8 QUANTITY_VELOCITY = 1       # samples in [m/s] (velocity pickup)
uint8 QUANTITY_ACCELERATION = 2   # samples in [m/s^2] (accelerometer)

uint8 DIRECTION_X = 0
uint8 DIRECTION_Y = 1

std_msgs/Header header      # stamp: time of the first sample; frame_id: free (e.g. the sensor's frame)
string sensor               # name of the sensor in the node's configuration (tracking.sensors)
uint32 node                 # finite-element node index of the sensor location, as configured
uint8 direction             # DIRECTION_X or DIRECTION_Y
uint8 quantity              # one of QUANTITY_*
float64 sample_rate         # samples per second, > 0 [Hz]
float64[] samples           # the samples, oldest first [m | m/s | m/s^2]
