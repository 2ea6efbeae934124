# One tracked order of one sensor over one block of revolutions: the measured vector (amplitude and,
# with a keyphasor, phase) that the channel's band is compared with (docs/design.md §Order tracking).
# Published on ~/<channel>/tracked for every block.

std_msgs/Header header      # stamp: the block's centre (in the waveform's clock)
string channel              # the channel (tracking.channels[].name)
string sensor               # its sensor
float64 order               # order of the pinion speed [-]
uint8 quantity              # Waveform.QUANTITY_*
float64 shaft_speed         # mean pinion speed over the block [rad/s]
float64 amplitude           # 0-to-peak amplitude at the order [m | m/s | m/s^2, see quantity]
bool has_phase              # phase is measured (a keyphasor is the angle reference)
float64 phase               # phi of x = A cos(order * theta + phi), theta = 0 at a keyphasor pulse; NaN without [rad]
float64 block_start         # first instant of the block, seconds in the waveform's clock [s]
float64 block_end           # last instant of the block [s]
