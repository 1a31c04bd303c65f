"""Example node: publishes a WrenchStamped force command at a fixed rate.

    ros2 run force_graph wrench_talker --ros-args -p rate:=100.0 -p force_z:=-10.0
"""

from __future__ import annotations

from force_graph import qos
from force_graph.clock import ns_to_stamp
from force_graph.node import Node, main_wrapper


class WrenchTalker(Node):
    """Publishes a constant force command (geometry_msgs/WrenchStamped) on /opspace/force_command."""

    def __init__(self, args=None):
        super().__init__("wrench_talker", args=args)
        self.rate = self.declare_parameter("rate", 10.0, unit="Hz", range=(0.1, 10000.0),
                                           description="publish rate")
        self.force_z = self.declare_parameter("force_z", -10.0, unit="N", range=(-1000.0, 1000.0),
                                              description="commanded force along z")
        self.frame_id = self.declare_parameter("frame_id", "base_link", description="header frame")
        self.pub = self.create_publisher("geometry_msgs/msg/WrenchStamped", "/opspace/force_command", qos.DEFAULT)
        self.create_timer(1.0 / self.rate, self.tick)

    def tick(self) -> None:
        msg = self.pub.msg_type()
        ns_to_stamp(self.now_ns(), msg.header.stamp)
        msg.header.frame_id = self.frame_id
        msg.wrench.force.z = self.force_z
        self.pub.publish(msg)


def main(argv=None) -> int:
    return main_wrapper(lambda a: WrenchTalker(a), argv)


if __name__ == "__main__":
    raise SystemExit(main())
