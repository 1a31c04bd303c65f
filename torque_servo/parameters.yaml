# torque_servo node parameters (force_graph.params.load_schema): one declaration each.
mode: {type: str, default: realtime, choices: [realtime, lockstep],
       description: "realtime: one answer per sensor sample as it arrives, watchdogs on the node's clock; lockstep: one answer per sample once its inputs are in (sim_plant lockstep)"}
rate: {type: float, default: 500.0, unit: Hz, range: [10.0, 10000.0],
       description: "control rate, the plant's sample rate; compensators are designed for it"}
preset: {type: str, default: redesigned, choices: [eq23_printed, redesigned],
         description: "eq (23) as printed (500 Hz only), or our pole-placement redesign (500 Hz, 1 kHz, 2 kHz)"}
computation_delay: {type: float, default: 0.0004, unit: s, range: [0.0, 0.1],
                    description: "computation delay designed for; whole periods are also applied as a FIFO (paper: 0.4 ms)"}
transport_delay: {type: float, default: 0.0, unit: s, range: [0.0, 0.1],
                  description: "delay the graph adds between sensor sample and actuation, designed for but not applied (fgraph up realtime: half a period, the realtime plant applies a command on time or, on a deadline miss, 1 period late)"}
joints: {type: list, default: [joint3],
         description: "joint names in amplifier order (rig: joint3; PUMA: joint1..joint6, see robot)"}
robot: {type: str, default: rig, choices: [rig, puma560],
        description: "rig: every joint gets the joint-3 (Table II) design; puma560: per-joint designs (torque_servo.full_arm), joints joint1..joint6, preset redesigned, 500 Hz or 1 kHz"}
friction_compensation: {type: bool, default: true, description: "Coulomb friction compensation (redesign)"}
command_timeout: {type: float, default: 3.0, unit: periods, range: [1.0, 10000.0],
                  description: "age of the last valid command that trips the watchdog"}
sensor_timeout: {type: float, default: 0.0, unit: s, range: [0.0, 10.0],
                 description: "age of a stale torque sensor sample (0: 10 periods, at least 10 ms)"}
torque_limit: {type: list, default: [], unit: N.m, range: [0.0, 10000.0],
               description: "|commanded joint torque| clipped here, per joint ([]: none beyond the law's own clip); counted as clamped_torque"}
torque_rate_limit: {type: list, default: [], unit: N.m/s, range: [0.0, 10000000.0],
                    description: "change of the commanded joint torque between commands limited to this rate, per joint ([]: none); counted as clamped_torque_rate"}
ramp_time: {type: float, default: 0.05, unit: s, range: [0.001, 10.0],
            description: "ramp to zero torque, or blend from the last command into the safe hold"}
stale_command_action: {type: str, default: auto, choices: [auto, zero, gravity_hold],
                       description: "command stale: zero = ramp to 0 V; gravity_hold = blend to g(q) - D q_dot and hold until a fresh command (puma560 only); auto = gravity_hold for puma560, zero for rig"}
hold_damping: {type: list, default: [], unit: N m s/rad, range: [0.0, 10000.0],
               description: "safe hold's joint damping D per joint ([]: hold_damping_rate x diag M(q_home))"}
hold_damping_rate: {type: float, default: 20.0, unit: 1/s, range: [0.0, 1000.0],
                    description: "default hold damping: D = hold_damping_rate x diag M(q_home) of the robot data"}
hold_tool: {type: bool, default: true, description: "safe hold: g(q) includes the tool (robot_models ToolParams)"}
joint_state_timeout: {type: float, default: 0.0, unit: s, range: [0.0, 10.0],
                      description: "age of a stale joint state: the safe hold then ramps to 0 V (0: 10 periods, at least 10 ms)"}
arm_token: {type: str, default: "",
            description: "non-empty: start disarmed (0 V); only ~/arm_with_token with this token arms ('' = no token, armed at start)"}
lockstep_command_wait: {type: float, default: 0.5, unit: s, range: [0.0, 60.0],
                        description: "lockstep: wall time to wait for the command of a sample (0: never wait)"}
command_source: {type: str, default: "",
                 description: "only this writer drives the servo: a node name (/opspace_controller) or a writer GUID prefix; '' = the first writer"}
diagnostics_period: {type: float, default: 1.0, unit: s, range: [0.01, 60.0], description: "/diagnostics period"}
