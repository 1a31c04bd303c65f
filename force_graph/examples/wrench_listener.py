"""Example node: logs the force commands it receives and their age.

    ros2 run force_graph wrench_listener
"""

from __future__ import annotations

from force_graph import qos
from force_graph.clock import stamp_to_ns
from force_graph.node import Node, main_wrapper


class WrenchListener(Node):
    """Logs each force command received on /opspace/force_command with its age."""

    def __init__(self, args=None):
        super().__init__("wrench_listener", args=args)
        self.received = 0
        self.create_subscription("geometry_msgs/msg/WrenchStamped", "/opspace/force_command", self.on_wrench,
                                 qos.DEFAULT)

    def on_wrench(self, msg) -> None:
        self.received += 1
        age = (self.now_ns() - stamp_to_ns(msg.header.stamp)) / 1e9
        self.get_logger().info(f"force z = {msg.wrench.force.z:.3f} N in {msg.header.frame_id}, age {age * 1e3:.3f} ms")


def main(argv=None) -> int:
    return main_wrapper(lambda a: WrenchListener(a), argv)


if __name__ == "__main__":
    raise SystemExit(main())
