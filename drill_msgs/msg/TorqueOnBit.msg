# Torque on bit (TOB): the reaction torque the rock exerts on the bit, and the
# contact state that produces it (thesis eqs. 3.6-3.7: Tf = mu * WOB * Rb * f(omega_bit)).

std_msgs/Header header

# [N m] friction torque on the bit; positive opposes forward (positive) rotation.
float64 torque_on_bit
# [N] effective weight on bit (axial load pressing the bit on the rock).
float64 weight_on_bit
# [-] bit-rock dry friction coefficient mu (0.09-0.4 in thesis Table 3.1).
float64 friction_coefficient
# [rad/s] bit angular velocity.
float64 bit_speed
# [N] the lab rig's brake, which stands in for the rock there: the normal force commanded
# (trigger_brake) and the one applied after WOB regulation eased it; 0 without a brake.
float64 brake_command
float64 brake_force
