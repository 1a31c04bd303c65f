"""torque_servo's ports beyond its inputs: the actuator-command writer (disarmed: exactly 0 V, the law
reset) and the arming services (torque_servo.arming)."""
from __future__ import annotations

import numpy as np

from force_graph import qos
from force_graph.clock import ns_to_stamp
from force_graph.services import add_arm_with_token, add_set_bool
from torque_servo.arming import ArmGate


def arm_gate(node, token: str, on_change) -> ArmGate:
    """``~/arm`` (std_srvs/SetBool) and ``~/arm_with_token`` (force_graph_msgs/srv/Arm) on an ArmGate."""
    gate = ArmGate(token, node.diagnostics, node.get_logger().warn, on_change)
    add_set_bool(node, "~/arm", gate.set_bool)
    add_arm_with_token(node, "~/arm_with_token", gate.with_token)
    return gate


class ActuatorOutput:
    """actuator_command: U [V] per joint, stamped with the sensor sample it answers, numbered."""

    def __init__(self, node, names, arming: ArmGate, loop):
        self.pub = node.create_publisher("force_graph_msgs/msg/ActuatorCommand", "actuator_command", qos.COMMANDS)
        self.names, self.arming, self.loop, self.seq = list(names), arming, loop, 0

    def publish(self, stamp: int, u: np.ndarray, src: int | None) -> None:
        u = u if self.arming.armed else np.zeros_like(u)
        msg = self.pub.msg_type(name=self.names, voltage=u.tolist(), sequence=self.seq)
        ns_to_stamp(stamp, msg.header.stamp)
        self.pub.publish(msg)
        self.seq += 1
        self.loop.latency(src)
