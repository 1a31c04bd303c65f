"""Example 1 (docs/testing.md): a torque step on the PUMA.  sim_plant and torque_servo run as their
own processes in lockstep; the test publishes one joint-torque command and asserts the base joint
turned while gravity compensation held the others."""
import numpy as np
import pinocchio as pin

from robot_models import puma560
from robot_models import PUMA560_JOINTS

JOINTS = list(PUMA560_JOINTS)
Q0 = [0.0, 0.7854, -3.1416, 0.0, -0.7854, 0.0]     # [rad]
STEP = 5.0                                         # base joint torque step [N m]


def test_a_torque_step_turns_the_base_joint(graph, probe):
    graph.start("torque_servo", params={"mode": "lockstep", "robot": "puma560", "joints": JOINTS,
                                        "lockstep_command_wait": 0.0,      # hold the latest command
                                        "command_timeout": 1000.0})        # for 1000 periods (2 s)
    graph.start("sim_plant", params={"mode": "lockstep", "q0": Q0})        # steps once a controller is matched
    robot = puma560()
    tau = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), np.array(Q0))
    tau[0] += STEP
    probe.publish("/joint_torque_command", {"name": JOINTS, "torque": tau.tolist()},
                  type="force_graph_msgs/msg/JointTorqueCommand")
    probe.subscribe("/joint_states")
    probe.run_for(0.5)                                                     # plant time [s]
    q = np.array(probe.messages("/joint_states")[-1].position)
    assert q[0] > 0.05, q                   # 5 N m on the base joint: it turns the positive way
    assert np.max(np.abs(q[1:] - Q0[1:])) < 0.1, q                          # the rest is held
