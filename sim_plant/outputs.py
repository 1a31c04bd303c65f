"""The plant's readings of one period as ROS messages (sim_plant node), stamped with plant time t_k."""
from __future__ import annotations

from types import SimpleNamespace

from force_graph import qos
from force_graph.clock import ns_to_stamp


COUNTERS = ("steps", "overruns", "dropped_periods", "lockstep_timeouts", "stale_command_periods",
            "late_command_periods", "rejected_stamp", "saturated_commands")
"""/diagnostics counters of the sim_plant node, listed from the start."""


def clock_msg(msg, t_ns: int):
    """rosgraph_msgs/Clock = t_k."""
    ns_to_stamp(t_ns, msg.clock)
    return msg


def state_publishers(node, arm: bool, lockstep: bool = False) -> SimpleNamespace:
    """The plant's state writers (sim/wrench and sim/contact for the arm only).

    In lockstep they are transient local (the last 10 samples kept): the plant starts the moment its
    readers are matched on *its* side, and a reader that has not yet matched the writer on its own side
    would drop sample 0 -- a recorder (rosbag2's adaptive QoS asks for transient local when every
    publisher offers it) then still gets it.  Volatile readers (the controllers) see no difference."""
    q = qos.DEFAULT.replace(durability=qos.TRANSIENT_LOCAL) if lockstep else qos.DEFAULT
    return SimpleNamespace(
        js=node.create_publisher("sensor_msgs/msg/JointState", "joint_states", q),
        raw=node.create_publisher("force_graph_msgs/msg/TorqueSensorVoltages", "joint_torque_sensors/raw", q),
        wrench=node.create_publisher("geometry_msgs/msg/WrenchStamped", "sim/wrench", q) if arm else None,
        contact=node.create_publisher("force_graph_msgs/msg/ContactState", "sim/contact", q) if arm else None)


def report(d, mode: str, sim_s: float, wall_s: float, busy_s: float, joints, limit_hits, timer=None) -> None:
    """/diagnostics values: real-time factor (plant time / wall time since stepping began), step load,
    joint-stop hits per joint, realtime: the period tick's lateness (p99 and max over its last 4096
    ticks [s]), and the status (refused commands, zero-volt periods)."""
    d.values.update(mode=mode, sim_time=f"{sim_s:.6f}",
                    real_time_factor=f"{sim_s / wall_s:.4f}" if wall_s > 0 else "0",
                    step_load=f"{busy_s / wall_s:.4f}" if wall_s > 0 else "0",
                    **{f"limit_hits.{n}": str(int(h)) for n, h in zip(joints.names, limit_hits)})
    if timer is not None:
        s = timer.stats.summary()
        d.values.update(tick_late_p99_s=f"{s['jitter_p99_s']:.3e}", tick_late_max_s=f"{s['jitter_max_s']:.3e}")
    bad, timeouts = joints.rejected(), d.counters["lockstep_timeouts"] + d.counters["stale_command_periods"]
    d.status(1 if bad or timeouts else 0, f"{bad} rejected commands, {timeouts} zero-volt periods"
             if bad or timeouts else "ok")


def state_messages(pubs, names: list[str], out, stamp_ns: int, tip_position=None) -> list:
    """[(publisher, message)] for one period: /joint_states (encoder angle [rad], speed [rad/s],
    torque-sensor torque [N m]), /joint_torque_sensors/raw (V_s [V]) and, for the arm, /sim/wrench
    (true wrist wrench, frame ft_sensor, tool weight included) and /sim/contact (frame world)."""
    js = pubs.js.msg_type(name=list(names), position=out.position.tolist(), velocity=out.velocity.tolist(),
                          effort=out.torque_measured.tolist())
    raw = pubs.raw.msg_type(name=list(names), voltage=out.torque_sensor_voltage.tolist())
    msgs = [(pubs.js, js), (pubs.raw, raw)]
    if pubs.wrench is not None:
        w = pubs.wrench.msg_type()
        w.header.frame_id = "ft_sensor"
        (w.wrench.force.x, w.wrench.force.y, w.wrench.force.z) = out.wrench_force.tolist()
        (w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z) = out.wrench_torque.tolist()
        c = pubs.contact.msg_type(in_contact=bool(out.in_contact), penetration=float(out.penetration),
                                  normal_force=float(out.normal_force))
        c.header.frame_id = "world"
        if out.in_contact:
            c.surface, c.normal.z = "plane", 1.0
            (c.point.x, c.point.y, c.point.z) = tip_position.tolist()
        msgs += [(pubs.wrench, w), (pubs.contact, c)]
    for _, m in msgs:
        ns_to_stamp(stamp_ns, m.header.stamp)
    return msgs
