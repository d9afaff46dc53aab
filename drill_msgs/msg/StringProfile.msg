# The distributed string along its length, from the top drive (index 0) down to the bit: one
# entry per finite-volume cell of the torsional wave model, at the cell's centre.

std_msgs/Header header

# [m] measured depth of each cell's centre below the top drive.
float64[] measured_depth
# [rad/s] angular speed of each cell.
float64[] angular_speed
# [N m] torque each cell transmits to the string below it, with the sign a driller reads at
# surface (positive while the top drive turns the string forward).
float64[] torque
# Whether each cell is held by static wall friction (stuck) at this instant.
bool[] stuck
