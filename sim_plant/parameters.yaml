# sim_plant node parameters (force_graph.params.load_schema): one declaration each.
mode: {type: str, default: lockstep, choices: [lockstep, realtime],
       description: "lockstep: step when the command of the last sample arrives (sim time from 0, /clock); realtime: step with wall time (stamps on the system clock)"}
robot: {type: str, default: puma560, choices: [puma560, rig_free, rig_locked],
        description: "PUMA 560 arm, or Pfeffer's joint-3 bench with the link free / locked"}
control_period: {type: float, default: 0.002, unit: s, range: [0.0001, 1.0], description: "ZOH command period"}
rate_hz: {type: float, default: 5000.0, unit: Hz, range: [100.0, 1000000.0], description: "internal integration rate"}
rigid: {type: bool, default: false, description: "infinitely stiff shafts (PUMA only)"}
seed: {type: int, default: 0, range: [0, 2147483647], description: "sensor-noise seed (repeatable runs)"}
lockstep_timeout: {type: float, default: 2.0, unit: s, range: [0.001, 3600.0],
                   description: "lockstep: wall time to wait for a command, then zero volts"}
lockstep_start_readers: {type: int, default: 1, range: [1, 1000],
                         description: "lockstep: start once joint_states has this many matched readers (count a recorder in, so the bag holds sample 0)"}
lockstep_delay: {type: int, default: 0, unit: periods, range: [0, 100],
                 description: "lockstep: transport delay, the command answering t_k drives the amplifiers from t_(k+d) (0 V before); 0: from t_k"}
answer_wait: {type: float, default: 0.25, unit: periods, range: [0.0, 0.5],
              description: "realtime: when the answer to the newest state is not in at a period's tick, wait up to this share of a control period for it before stepping with the previous command (a deadline miss, counted as late_command_periods); 0: step at the tick"}
command_timeout: {type: float, default: 0.0, unit: s, range: [0.0, 10.0],
                  description: "realtime: age of a stale command on the shared system clock (0: 3 control periods); then zero volts (the amplifier watchdog)"}
command_source: {type: str, default: "",
                 description: "only this writer drives the amplifiers: a node name (/torque_servo) or a writer GUID prefix; '' = the first writer"}
publish_clock: {type: str, default: auto, choices: [auto, always, never],
                description: "publish /clock = plant time (auto: in lockstep only; realtime stamps are system time)"}
contact.enabled: {type: bool, default: false, description: "horizontal contact plane (PUMA only)"}
contact.height: {type: float, default: 0.0, unit: m, range: [-2.0, 2.0], description: "plane height z in world"}
contact.stiffness: {type: float, default: 10000.0, unit: N/m, range: [1.0, 10000000.0], description: "normal stiffness"}
contact.damping: {type: float, default: 30.0, unit: N s/m, range: [0.0, 100000.0], description: "normal damping"}
contact.friction: {type: float, default: 0.3, range: [0.0, 5.0], description: "Coulomb coefficient"}
q0: {type: list, default: [], unit: rad, range: [-7.0, 7.0], description: "initial link angles ([]: robot home)"}
preload_gravity: {type: bool, default: true,
                  description: "start with shafts twisted by g(q0) (equilibrium under gravity-compensating volts)"}
joint_limits: {type: bool, default: true, description: "joint stops at the robot data's ranges (PUMA 560); hits counted"}
mismatch.inertia: {type: float, default: 1.0, range: [0.1, 10.0],
                   description: "model mismatch: link inertia factor against the robot data the controllers use"}
mismatch.friction: {type: float, default: 1.0, range: [0.0, 10.0], description: "model mismatch: friction factor"}
mismatch.sensor_gain: {type: float, default: 1.0, range: [0.5, 2.0], description: "model mismatch: true torque sensor gain factor"}
mismatch.spread: {type: float, default: 0.0, range: [0.0, 0.9], description: "model mismatch: per-joint random spread of each factor"}
mismatch.seed: {type: int, default: 0, range: [0, 2147483647], description: "model mismatch: seed of the per-joint draws"}
diagnostics_period: {type: float, default: 1.0, unit: s, range: [0.01, 60.0], description: "/diagnostics period"}
