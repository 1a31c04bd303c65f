"""torque_servo's safety limits on gamma_d, real process: a command beyond torque_limit is clipped and a
step beyond torque_rate_limit is slowed, both counted by reason in /diagnostics."""
from force_graph.clock import ns_to_stamp
from force_graph.node import Node


def test_commands_beyond_the_limits_are_clamped_and_counted(graph, domain_id):
    graph.start("torque_servo", params={"joints": ["joint3"], "torque_limit": [1.0], "torque_rate_limit": [1.0],
                                        "diagnostics_period": 0.1})
    with Node("limits_probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        latest = {}
        probe.create_subscription("diagnostic_msgs/msg/DiagnosticArray", "/diagnostics", lambda m: latest.update(
            {kv.key: kv.value for s in m.status if "torque_servo" in s.name for kv in s.values}))
        pub = probe.create_publisher("force_graph_msgs/msg/JointTorqueCommand", "/joint_torque_command")
        probe.spin(until=lambda: pub.matched_count > 0 and "clamped_torque" in latest, timeout=30)
        assert latest["clamped_torque"] == "0" and latest["clamped_torque_rate"] == "0", latest
        for k, tau in enumerate((5.0, -5.0)):           # 5 N m: beyond 1 N m; then a 2 N m step (2 s at 1 N m/s)
            m = pub.msg_type(name=["joint3"], torque=[tau], constrained=[False])
            ns_to_stamp(k * 1_000_000, m.header.stamp)
            pub.publish(m)
        probe.spin(until=lambda: latest.get("clamped_torque") == "2" and latest.get("clamped_torque_rate") == "1",
                   timeout=30)
    assert latest["clamped_torque"] == "2" and latest["clamped_torque_rate"] == "1", latest
