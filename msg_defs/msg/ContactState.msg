# Ground-truth contact state of sim_plant's environment on /sim/contact.

std_msgs/Header header        # stamp: sim time [s]; frame_id: frame of normal and point (world)
bool in_contact               # tool tip touching a surface [-]
string surface                # name of the surface in contact ("" if none) [-]
float64 penetration           # penetration depth along the surface normal [m]
float64 normal_force          # normal contact force magnitude [N]
geometry_msgs/Vector3 normal  # outward surface normal, unit [-]
geometry_msgs/Point point     # contact point [m]
