# Raw joint torque sensor outputs V_s = g_s * gamma (Pfeffer et al. 1989 eq. (18)),
# published by sim_plant on /joint_torque_sensors/raw.

std_msgs/Header header        # stamp: sample time [s]
string[] name                 # joint names [-]
float64[] voltage             # sensor output voltage per joint after ADC quantisation [V]
