"""Two nodes in one process: publish a WrenchStamped, receive it, print its age."""
from force_graph import qos
from force_graph.clock import ns_to_stamp, stamp_to_ns
from force_graph.node import Node

with Node("talker") as talker, Node("listener") as listener:   # domain: ROS_DOMAIN_ID
    got = []
    listener.create_subscription("geometry_msgs/msg/WrenchStamped", "/opspace/force_command", got.append, qos.DEFAULT)
    pub = talker.create_publisher("geometry_msgs/msg/WrenchStamped", "/opspace/force_command", qos.DEFAULT)
    talker.spin(until=lambda: pub.matched_count > 0, timeout=5)
    msg = pub.msg_type()
    msg.header.frame_id, msg.wrench.force.z = "base_link", -10.0
    ns_to_stamp(talker.now_ns(), msg.header.stamp)
    pub.publish(msg)
    listener.spin(until=lambda: got, timeout=5)
    age_ms = (listener.now_ns() - stamp_to_ns(got[0].header.stamp)) / 1e6
    print(f"received force z = {got[0].wrench.force.z} N in {got[0].header.frame_id}, {age_ms:.3f} ms after stamping")
