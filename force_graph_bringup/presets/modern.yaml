# `fgraph up --preset modern`: a modern force-controlled arm's rates (ROS 2 params-file layout):
# 1 kHz F/T sensor, torque servo and operational-space servo, 500 Hz dynamic coefficients.
sim_plant:
  ros__parameters:
    robot: puma560
    control_period: 0.001
    contact.enabled: true
    contact.stiffness: 10000.0
force_sensor_driver:
  ros__parameters:
    preset: modern
    set_rate: 1000.0
    output_frame: ft_sensor
torque_servo:
  ros__parameters:
    robot: puma560
    rate: 1000.0
    joints: [joint1, joint2, joint3, joint4, joint5, joint6]
    # arm_token: "<token>"   # starts the servo disarmed (0 V); `fgraph up` then arms it with this token
dynamics_coefficients:
  ros__parameters:
    rate: 500.0
opspace_controller:
  ros__parameters:
    # base z force-controlled (0 N until a force command): a force published on
    # /opspace/force_command presses the tool on the plane; x, y and orientation hold the pose
    force_axes: [2]
    rate: 1000.0
