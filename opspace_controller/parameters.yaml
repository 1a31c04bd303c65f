# opspace_controller node parameters (force_graph.params.load_schema): one declaration each; the
# cross-checks (task_axes, force_axes, workspace) are in opspace_controller/schema.py.  robot's choices are
# opspace_controller.coeff_msg.ROBOTS, strategy's force_law.STRATEGIES, explicit_force_law's EXPLICIT_FORCE_LAWS
# and the defaults of kp .. kv_f TaskGains() (test/unit/opspace_controller/test_parameters_yaml.py holds them equal).
robot: {type: str, default: puma560, choices: [puma560, planar_2link, planar_3link],
        description: "robot data (robot_models)"}
control_frame: {type: str, default: tool0, description: "control frame: tool0, ft_sensor or a model frame"}
task_axes: {type: list, default: [0, 1, 2, 3, 4, 5],
            description: "task rows: all six, [0, 1, 2] (position only) or [0, 1] (planar)"}
mode: {type: str, default: realtime, choices: [realtime, lockstep],
       description: "own timer, or one command per joint_states sample (sim_plant lockstep), the law run every 1/rate"}
rate: {type: float, default: 200.0, unit: Hz, range: [10.0, 5000.0],
       description: "servo rate (COSMOS: 200 Hz)"}
coefficients_rate: {type: float, default: 100.0, unit: Hz, range: [1.0, 1000.0],
                    description: "lockstep: the rate of dynamics_coefficients, whose message of the current grid point is waited for"}
lockstep_wait: {type: float, default: 2.0, unit: s, range: [0.0, 60.0],
                description: "lockstep: wall time to wait for coefficients / wrench of a sample before going on with the latest (counted)"}
lockstep_wrench_delay: {type: float, default: 0.006, unit: s, range: [0.0, 0.1],
                        description: "lockstep: use the latest wrench acquired <= t_k - this, once one acquired later has arrived (deterministic)"}
force_axes: {type: list, default: [], items: int,
             description: "base_link axes (0-2 force, 3-5 moment) force-controlled until a TaskSpec arrives ([]: pure motion)"}
lockstep_wrench_from: {type: float, default: 0.2, unit: s, range: [0.0, 60.0],
                       description: "lockstep: plant time from which wrenches are used and waited for (before: none, e.g. the sensor driver's start-up tare)"}
control: {type: str, default: active, choices: [active, hold], dynamic: true,
          description: "hold: gravity compensation with damping only"}
velocity_samples: {type: int, default: 3, range: [1, 50],
                   description: "n of Volpe & Khosla eq. (27) velocity averaging"}
use_task: {type: bool, default: true, dynamic: true, description: "torque term J^T F (eq. 47)"}
use_nullspace: {type: bool, default: true, dynamic: true,
                description: "torque term [I - J^T Jbar^T] Gamma_s (eq. 63)"}
use_coriolis: {type: bool, default: true, dynamic: true,
               description: "torque term B~[qdqd] + C~[qd^2] (eq. 39)"}
use_gravity: {type: bool, default: true, dynamic: true, description: "torque term g(q)"}
decoupling: {type: str, default: full, choices: [full, motion],
             description: "full eq. (47), or inertial decoupling of the motion part only"}
v_max: {type: float, default: 0.25, unit: m/s, range: [0.0, 10.0],
        description: "V_max of eqs. (32)-(33); 0: eq. (31)"}
k_vq: {type: float, default: 10.0, unit: 1/s, range: [0.0, 10000.0],
       description: "null-space damping k_vq (eq. 64)"}
k_pq: {type: float, default: 0.0, unit: 1/s^2, range: [0.0, 100000.0],
       description: "null-space posture stiffness (toward q_posture)"}
q_posture: {type: list, default: [], unit: rad, range: [-7.0, 7.0], description: "posture target ([]: none)"}
tau_max: {type: list, default: [], unit: N.m, range: [0.0, 10000.0],
          description: "joint torque limits ([]: none)"}
tau_rate_max: {type: list, default: [], unit: N.m/s, range: [0.0, 10000000.0],
               description: "joint torque rate limits ([]: none)"}
f_max: {type: float, default: 100.0, unit: N, range: [0.0, 10000.0],
        description: "limit on |commanded force| (0: none)"}
m_max: {type: float, default: 10.0, unit: N.m, range: [0.0, 10000.0],
        description: "limit on |commanded moment| (0: none)"}
contact_force_max: {type: float, default: 150.0, unit: N, range: [0.0, 10000.0],
                    description: "contact-force ceiling: above it a controlled retreat (every axis motion-controlled, retreat_distance off the surface) until a new TaskSpec (0: none)"}
retreat_distance: {type: float, default: 0.02, unit: m, range: [0.0, 0.5],
                   description: "how far the ceiling retreat backs off"}
force_rate_max: {type: float, default: 0.0, unit: N/s, range: [0.0, 10000000.0],
                 description: "force reference rate limit (0: none)"}
workspace_lo: {type: list, default: [-2.0, -2.0, -2.0], unit: m, range: [-10.0, 10.0], length: 3,
               description: "goal box, low corner"}
workspace_hi: {type: list, default: [2.0, 2.0, 2.0], unit: m, range: [-10.0, 10.0], length: 3,
               description: "goal box, high corner"}
blend_time: {type: float, default: 0.1, unit: s, range: [0.0, 10.0], dynamic: true,
             description: "blend of new commands / task"}
coefficients_max_age: {type: float, default: 0.05, unit: s, range: [0.0001, 10.0],
                       description: "older coefficients -> hold"}
wrench_max_age: {type: float, default: 0.05, unit: s, range: [0.0001, 10.0],
                 description: "older wrench -> hold (force tasks)"}
hold_damping: {type: float, default: 20.0, unit: 1/s, range: [0.0, 10000.0],
               description: "hold: damping diag(A) * this"}
contact_force: {type: float, default: 2.0, unit: N, range: [0.0, 1000.0],
                description: "first contact above this force"}
impact_time: {type: float, default: 0.05, unit: s, range: [0.0, 5.0],
              description: "eq. (48) impact transition (0: none)"}
kv_impact: {type: float, default: 60.0, unit: 1/s, range: [0.0, 10000.0],
            description: "damping during the impact transition"}
approach_speed: {type: float, default: 0.0, unit: m/s, range: [0.0, 1.0],
                 description: "free motion along the force command"}
i_limit: {type: float, default: 50.0, unit: N, range: [0.0, 10000.0],
          description: "clamp of the force integral"}
strategy: {type: int, default: 0, choices: [0, 1, 2, 3, 4], dynamic: true,
           description: "TaskSpec STRATEGY_* in use until a TaskSpec sets it: 0 hybrid (PI), 1 explicit force, 2 impedance, 3 position, 4 impact control"}
explicit_force_law: {type: str, default: integral, dynamic: true,
                     choices: [integral, proportional, proportional_integral, pd_unfiltered, pd_filtered,
                               second_order_lowpass],
                     description: "the law of strategy 1 (Volpe & Khosla 1993 eqs (1)-(6))"}
kf_d: {type: float, default: 0.01, unit: s, range: [0.0, 10.0], dynamic: true,
       description: "derivative force gain K_fd, eqs (4)-(5)"}
force_filter: {type: float, default: 10.0, unit: rad/s, range: [0.1, 10000.0], dynamic: true,
               description: "force low-pass pole a, eqs (5)-(6)"}
impact_kf_p: {type: float, default: -0.5, range: [-0.99, -0.01], dynamic: true,
              description: "impact control: negative P gain (sec. 6.5)"}
impact_control_time: {type: float, default: 0.15, unit: s, range: [0.001, 5.0], dynamic: true,
                      description: "impact control: impact phase (Fig 15: 0.15 s)"}
impact_blend_time: {type: float, default: 0.15, unit: s, range: [0.0, 5.0], dynamic: true,
                    description: "impact control: blend to integral control (Fig 15: 0.15 s)"}
switch_rate: {type: float, default: 150.0, unit: Hz, range: [1.0, 10000.0],
              description: "hybrid switch evaluation rate (sec. 6.4: 150 Hz), for TaskSpecs with switch_on_force / switch_off_force"}
singular_posture: {type: float, default: 1.0, range: [-1.0, 1.0], choices: [-1.0, 1.0],
                   description: "sign of s(q) to leave a singularity with"}
singularity_threshold: {type: float, default: 0.02, unit: m/rad, range: [0.0, 10.0],
                        description: "s0 (as dynamics_coefficients)"}
tool_tip_offset: {type: float, default: 0.1, unit: m, range: [0.0, 1.0],
                  description: "ft_sensor origin -> tool0 along z"}
scheduled_commands: {type: bool, default: false,
                     description: "force, pose and task-spec commands stamped later than the latest joint state are applied at their stamp (deterministic experiments and replays); else at once"}
constrained_in_contact: {type: bool, default: true,
                         description: "in the force phase (after the impact) set JointTorqueCommand.constrained on the joints a tip contact locks (robot data: the PUMA's joints 4 and 5), which then run their locked-link torque compensator (for the PUMA's wrist: feed-forward only); false: every joint keeps its free-link loop, which chatters against the tip's stick friction"}
kp: {type: list, default: [400.0, 400.0, 400.0, 400.0, 400.0, 400.0], unit: 1/s^2, range: [0.0, 1000000.0],
     length: 6, dynamic: true, description: "motion stiffness (until a TaskSpec sets it)"}
kv: {type: list, default: [40.0, 40.0, 40.0, 40.0, 40.0, 40.0], unit: 1/s, range: [0.0, 1000000.0],
     length: 6, dynamic: true, description: "motion damping (until a TaskSpec sets it)"}
kf_p: {type: list, default: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0], unit: "-", range: [0.0, 1000000.0],
       length: 6, dynamic: true, description: "force P gain (until a TaskSpec sets it)"}
kf_i: {type: list, default: [30.0, 30.0, 30.0, 30.0, 30.0, 30.0], unit: 1/s, range: [0.0, 1000000.0],
       length: 6, dynamic: true, description: "force I gain (until a TaskSpec sets it)"}
kv_f: {type: list, default: [60.0, 60.0, 60.0, 60.0, 60.0, 60.0], unit: 1/s, range: [0.0, 1000000.0],
       length: 6, dynamic: true, description: "damping in force directions (until a TaskSpec sets it)"}
diagnostics_period: {type: float, default: 1.0, unit: s, range: [0.01, 60.0],
                     description: "/diagnostics period"}
