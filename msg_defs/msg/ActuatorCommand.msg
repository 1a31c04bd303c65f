# Amplifier command per joint: the voltage U of Pfeffer, Khatib & Hake 1989
# eq. (17), motor torque gamma_m = k_m * g_a * U. Published by torque_servo on
# /actuator_command, consumed by sim_plant (or a real amplifier driver).

std_msgs/Header header        # stamp: time of the sensor sample the command responds to [s]
string[] name                 # joint names, same order as voltage [-]
float64[] voltage             # amplifier input voltage U per joint [V]
uint64 sequence               # command counter of the publisher, +1 per control period [-]
