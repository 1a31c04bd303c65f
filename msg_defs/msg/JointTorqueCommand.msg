# Desired joint torques for the joint-torque inner loop (torque_servo).
# Published by opspace_controller on /joint_torque_command.

std_msgs/Header header        # stamp: time the command was computed [s]
string[] name                 # joint names, same order as torque [-]
float64[] torque              # desired link-side joint torque gamma_d [N.m]
bool[] constrained            # per joint: true selects the constrained-link compensator, false the free one (Pfeffer et al. 1989 eq. (23)) [-]
