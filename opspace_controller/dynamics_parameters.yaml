# dynamics_coefficients node parameters (force_graph.params.load_schema): one declaration each; the
# cross-check (task_axes) is in opspace_controller/dynamics_node.py.  robot's choices are
# opspace_controller.coeff_msg.ROBOTS (test/unit/opspace_controller/test_parameters_yaml.py holds them equal).
robot: {type: str, default: puma560, choices: [puma560, planar_2link, planar_3link],
        description: "robot data (robot_models)"}
control_frame: {type: str, default: tool0,
                description: "frame of J and Lambda: tool0, ft_sensor or a model frame"}
task_axes: {type: list, default: [0, 1, 2, 3, 4, 5],
            description: "rows of the 6-D Jacobian in the task (0-2 linear, 3-5 angular)"}
mode: {type: str, default: realtime, choices: [realtime, lockstep],
       description: "own timer, or one message per 1/rate grid crossing of the joint_states stamps"}
rate: {type: float, default: 100.0, unit: Hz, range: [1.0, 1000.0],
       description: "coefficient rate (COSMOS: 100 Hz)"}
singularity_threshold: {type: float, default: 0.02, unit: m/rad, range: [0.0, 10.0],
                        description: "s0 of eq. (70) on sigma_min(J)"}
tool: {type: bool, default: true,
       description: "PUMA: the tool's inertia in A, tool0 at its tip (robot_models ToolParams)"}
armature: {type: bool, default: false, description: "rotor inertia J_m N^2 in A (rigid arm driven open loop)"}
diagnostics_period: {type: float, default: 1.0, unit: s, range: [0.01, 60.0],
                     description: "/diagnostics period"}
