# Torsion of the drill string between the top drive and the bit.

std_msgs/Header header

# [rad] twist angle theta_bit - theta_top (negative while the top drive leads the bit).
float64 twist_angle
# [N m] elastic string torque k * twist_angle.
float64 string_torque
