"""force_sensor_driver node: emulated Lord 15-50 stream + sgtoft() (Volpe & Khosla 1993, sec. 5.5, 6.2).

In: /sim/wrench (true wrench at the sensor), /joint_states (sensor pose: ``poses``), ~/tare.  Out:
/ft_sensor/gauges, /ft_sensor/wrench (``ports``).  Which true wrench a set samples and when it is
delivered: ``acquisition`` (deterministic under ``use_sim_time``); the driver's work and the tare
rules: ``stage``.  Bad input (no / stale / NaN / wrong-frame wrench, overload, duplicates, no
orientation yet) is flagged and counted, never published as a wrench.
"""
from __future__ import annotations

import time
from pathlib import Path


from force_graph import qos
from force_graph.clock import stamp_to_ns
from force_graph.joints import JointOrder
from force_graph.node import Node, main_wrapper
from force_graph.params import load_schema
from force_graph.startup import announce
from force_sensor_driver.poses import LatestPose, PoseByStamp
from force_sensor_driver.ports import SensorOutputs, add_tare, status, true_wrench
from force_sensor_driver.stage import build
from robot_models import puma560
from robot_models.wrist_frames import WristFrames

SCHEMA = load_schema(Path(__file__).with_name("parameters.yaml"))
WRENCH_DEPTH = 100  # reader depth of /sim/wrench: a busy spin must not lose a stamp (sim time)
SIM_DEFER_TIMEOUT = 0.5  # sim time: a set waits for its wrench while one arrived within this wall time [s]


class ForceSensorDriver(Node):
    """Emulated Lord 15-50 wrist F/T sensor and its sgtoft() driver (Volpe & Khosla 1993)."""

    def __init__(self, args=None):
        super().__init__("force_sensor_driver", args=args)
        p = self.declare_parameters(SCHEMA)
        self.prefer_executor_for(True)
        self.wrist = WristFrames(puma560(with_motor_inertia=False), tip_offset=p.tool_tip_offset)
        self.acq, self.stage, cfg = build(p, self.clock.sim, self.diagnostics, self.wrist.gravity,
                                          int(1e9 * SIM_DEFER_TIMEOUT))
        self.driver, self.decimator, self.need_pose = self.stage.driver, self.stage.decimator, self.stage.need_pose
        self.in_frame, self.cpu_ns, self.cpu_sets = p.sensor_frame_id, 0, 0
        self.joints = JointOrder(self.wrist.joint_names)
        if not self.need_pose:
            self.driver.tare()
        self.out = SensorOutputs(self, p.sensor_frame_id, self.stage.out_frame)
        self.wrenches = self.create_input("geometry_msgs/msg/WrenchStamped", "/sim/wrench", self.on_wrench,
                                          qos.DEFAULT.replace(depth=WRENCH_DEPTH), polled=not self.clock.sim,
                                          history=True)
        states = self.create_input("sensor_msgs/msg/JointState", "/joint_states", self.on_joint_state,
                                   polled=not self.clock.sim)
        self.poses = (PoseByStamp if self.clock.sim else LatestPose)(self.driver, self.need_pose, states)
        add_tare(self, self.stage)
        self.loop = self.create_timer(p.poll_period, self.tick)   # realtime: then at each delivery
        self.create_timer(p.diagnostics_period, self.update_status)
        self.diagnostics.start(p.diagnostics_period)
        self.diagnostics.values.update(set_rate_hz=str(cfg.set_rate_hz), output_frame=p.output_frame, filter_lag_s=str(
            self.driver.lag_s), delivered_hz=str(self.decimator.delivered_hz(cfg.set_rate_hz)))
        announce(self, f"preset {p.preset}, {cfg.set_rate_hz:g} sets/s, decimation {p.decimation}, "
                 f"output frame {p.output_frame}", "/sim/wrench (the true wrench) and /joint_states (orientation)")

    def on_wrench(self, msg) -> None:
        w, bad = true_wrench(msg, self.in_frame)
        if bad:
            self.diagnostics.count(f"{bad}_msgs")
            self.get_logger().warn(f"/sim/wrench rejected: {bad} (frame_id {msg.header.frame_id!r})", throttle_s=2.0)
        if self.acq.true_wrench(self.poses.wrench_key(msg), self.now_ns(), w, bad) and self.poses.by_stamp:
            self.tick()                                   # a deferred set may be waiting for exactly this wrench

    def on_joint_state(self, msg) -> None:
        bad, q = self.joints.select(msg.name, msg.position)   # names (any order, extra joints) or our order
        if bad:
            self.diagnostics.count("bad_joint_state")
            self.get_logger().warn(f"/joint_states rejected: {bad}", throttle_s=2.0)
        elif self.poses.add(stamp_to_ns(msg.header.stamp), self.wrist.sensor_pose(q)):
            self.tick()

    def tick(self) -> None:
        c0 = time.thread_time_ns()
        self.wrenches.poll()                              # system time: the true wrenches since the last look
        sets = self.poses.sets(self.acq.poll(self.now_ns()))
        for gset, bad, stamp_ns, pose in sets:
            self.out.publish(gset, self.stage.process(gset, bad, pose), stamp_ns)
        self.poses.wake(self.loop, self.acq.next_delivery_ns(), self.now_ns())   # the next set's 8th transfer
        if sets:
            self.cpu_ns += time.thread_time_ns() - c0
            self.cpu_sets += len(sets)

    def update_status(self) -> None:
        status(self.diagnostics, self.acq, self.driver, self.need_pose and self.poses.pose is None,
               self.cpu_ns / max(self.cpu_sets, 1) * 1e-3)

def main(argv=None) -> int:
    return main_wrapper(lambda a: ForceSensorDriver(a), argv)


if __name__ == "__main__":
    raise SystemExit(main())
