# Task specification of the unified motion/force law (Khatib 1987 eqs. (1)-(4)):
# Omega = S^T Sigma S selects motion-controlled directions, Omega~ = S^T (I - Sigma) S the
# force-controlled ones, for translation (S_f, Sigma_f) and rotation (S_tau, Sigma_tau).
# Published on /opspace/task_spec; latched (transient local) so late joiners get it.

uint8 STRATEGY_HYBRID = 0          # Khatib 1987 eq. (47) unified motion/force law
uint8 STRATEGY_EXPLICIT_FORCE = 1  # Volpe & Khosla 1993 eqs. (1)-(6)
uint8 STRATEGY_IMPEDANCE = 2       # Volpe & Khosla 1993 eqs. (7)-(22)
uint8 STRATEGY_POSITION = 3        # Volpe & Khosla 1993 eqs. (23)-(26) (implicit force via position)
uint8 STRATEGY_IMPACT = 4          # negative-gain P -> blend -> integral (Volpe & Khosla 1993 sec. 6.4)

std_msgs/Header header        # frame_id: frame S_f and S_tau are expressed in (e.g. base_link) [-]
float64[9] s_f                # S_f, rotation base -> task frame for translation, row-major [-]
bool[3] sigma_f               # diagonal of Sigma_f: true = motion-controlled axis, false = force-controlled [-]
float64[9] s_tau              # S_tau, rotation base -> task frame for rotation, row-major [-]
bool[3] sigma_tau             # diagonal of Sigma_tau: true = motion-controlled axis, false = moment-controlled [-]
uint8 strategy                # one of STRATEGY_* [-]
float64[6] kp                 # motion stiffness of the unit-mass system per task axis (3 lin, 3 ang) [1/s^2]
float64[6] kv                 # motion damping of the unit-mass system per task axis [1/s]
float64[6] kf_p               # proportional force gain per task axis [-]
float64[6] kf_i               # integral force gain per task axis [1/s]
float64[6] kv_f               # velocity damping in force-controlled directions [1/s]
float64 switch_on_force       # hybrid switching: enter force control above this contact force [N] (Volpe & Khosla: 2 N)
float64 switch_off_force      # hybrid switching: leave force control below this contact force [N] (Volpe & Khosla: 1 N)
