# `fgraph up --preset paper`: the rates of the papers (ROS 2 params-file layout, one block per node).
# Lord 15-50 at 416 Hz (Volpe & Khosla), torque servo 500 Hz (Pfeffer), opspace servo 200 Hz and
# dynamic coefficients 100 Hz (Khatib's COSMOS).  sim_plant: PUMA 560, flexible joints, a contact
# plane below the tool (its height is set by `fgraph up` from the robot data unless given here).
sim_plant:
  ros__parameters:
    robot: puma560
    control_period: 0.002
    contact.enabled: true
    contact.stiffness: 10000.0
force_sensor_driver:
  ros__parameters:
    preset: lord1993
    decimation: 300hz
    output_frame: ft_sensor
torque_servo:
  ros__parameters:
    robot: puma560
    rate: 500.0
    joints: [joint1, joint2, joint3, joint4, joint5, joint6]
    # its commands come at the opspace rate (200 Hz): the watchdog allows 3 of those periods (15 ms),
    # not 3 of its own (6 ms, 1 ms of jitter on a 5 ms command period)
    command_timeout: 7.5
    # arm_token: "<token>"   # starts the servo disarmed (0 V); `fgraph up` then arms it with this token
dynamics_coefficients:
  ros__parameters:
    rate: 100.0
opspace_controller:
  ros__parameters:
    # base z force-controlled (0 N until a force command): a force published on
    # /opspace/force_command presses the tool on the plane; x, y and orientation hold the pose
    force_axes: [2]
    rate: 200.0
    # lockstep: the 3-of-4 decimation leaves the newest wrench up to 6.3 ms old at a plant sample
    # (force_sensor_driver.acquisition.worst_wrench_lag_s); waiting for a fresher one would stall
    lockstep_wrench_delay: 0.010
