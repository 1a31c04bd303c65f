"""robot_state_publisher: the PUMA 560 on /robot_description, /tf_static and /tf.

Consumes  joint_states         sensor_msgs/JointState   link angles [rad] by joint name
Produces  robot_description    std_msgs/String          URDF (latched: transient local, depth 1)
          tf_static            tf2_msgs/TFMessage       fixed joints: ft_sensor, tool0, tool, contact_surface
          tf                   tf2_msgs/TFMessage       revolute joints, at most ``publish_frequency``

The URDF is generated from ``robot_models`` at start (``robot_description.urdf``).  A
JointState with NaN/inf, mismatched lengths or unknown names is counted in /diagnostics
(rejected_nonfinite / rejected_length / rejected_names) and not published.
"""

from __future__ import annotations

import math
from pathlib import Path

from force_graph import qos
from force_graph.node import Node, main_wrapper
from force_graph.params import Check, load_schema
from force_graph.startup import announce
from robot_models import ToolParams

from robot_description.tf import TfTree, tf_message
from robot_description.urdf import Surface, describe, to_urdf

#: tf2_ros static broadcaster QoS: reliable, transient local, depth 1.
TF_STATIC = qos.LATCHED
#: tf2_ros broadcaster QoS: reliable, volatile, keep last 100.
TF = qos.QosProfile(depth=100)

SCHEMA = load_schema(Path(__file__).with_name("parameters.yaml"), checks=[
    Check("surface.normal", lambda v: None if math.hypot(*v.surface_normal) > 1e-6
          else "surface.normal must not be zero")])


class RobotStatePublisher(Node):
    """Publishes the PUMA 560 URDF and its TF tree from /joint_states."""

    def __init__(self, args=None):
        super().__init__("robot_state_publisher", args=args)
        p = self.declare_parameters(SCHEMA)
        tool = ToolParams(mass=p.tool_mass, com_offset=p.tool_com_offset, tip_offset=p.tool_tip_offset)
        surface = Surface(point=tuple(p.surface_point), normal=tuple(p.surface_normal)) if p.surface_enabled else None
        self.desc = describe(tool=tool, surface=surface)
        self.tree = TfTree(self.desc)
        self.urdf = to_urdf(self.desc)
        self.min_period_ns = int(1e9 / p.publish_frequency)
        self.add_on_set_parameters_callback(self._on_set)
        self.pub_desc = self.create_publisher("std_msgs/msg/String", "robot_description", qos.LATCHED)
        self.pub_static = self.create_publisher("tf2_msgs/msg/TFMessage", "/tf_static", TF_STATIC)
        self.pub_tf = self.create_publisher("tf2_msgs/msg/TFMessage", "/tf", TF)
        self.create_subscription("sensor_msgs/msg/JointState", "joint_states", self.on_joint_states, qos.DEFAULT)
        for key in ("rejected_nonfinite", "rejected_length", "rejected_names"):
            self.diagnostics.count(key, 0)
        self._last_ns = None
        self.pub_desc.publish(self.pub_desc.msg_type(data=self.urdf))
        self.pub_static.publish(tf_message(self.pub_tf.msg_type(), self.tree.static_transforms(), self.now_ns()))
        announce(self, f"URDF of {len(self.desc.joints)} joints on robot_description, /tf at most "
                 f"{p.publish_frequency:g} Hz", "joint states")

    def _on_set(self, params):
        for prm in params:
            if prm.name == "publish_frequency":
                self.min_period_ns = int(1e9 / prm.value)
        return None

    def on_joint_states(self, msg) -> None:
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        if self._last_ns is not None and 0 <= stamp - self._last_ns < self.min_period_ns:
            return
        try:
            transforms = self.tree.transforms(list(msg.name), list(msg.position))
        except ValueError as exc:
            text = str(exc)
            key = ("rejected_length" if "positions" in text else
                   "rejected_names" if "unknown joint" in text else "rejected_nonfinite")
            self.diagnostics.count(key)
            self.get_logger().warn(f"dropped /joint_states: {text}", throttle_s=1.0)
            return
        self._last_ns = stamp
        self.pub_tf.publish(tf_message(self.pub_tf.msg_type(), transforms, stamp))


def main(argv=None) -> int:
    return main_wrapper(lambda a: RobotStatePublisher(a), argv)


if __name__ == "__main__":
    raise SystemExit(main())
