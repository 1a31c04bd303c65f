"""force_sensor_driver node: emulated Lord 15-50 stream + sgtoft() (Volpe & Khosla 1993, sec. 5.5, 6.2).

In:  /sim/wrench (true wrench at the sensor, frame ft_sensor), /joint_states (sensor pose), ~/tare.
Out: /ft_sensor/gauges (every set), /ft_sensor/wrench (SI, valid kept sets, stamp = acquisition,
frame ``output_frame``), /diagnostics.  Which true wrench a set samples and when it is delivered:
``acquisition`` (deterministic under ``use_sim_time``, start-up tare on pre-roll sets); the driver's
work and the tare rules: ``stage``.  Bad input (no / stale / NaN / wrong-frame wrench, overload,
duplicates, no orientation yet) is flagged and counted, never published as a wrench.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from force_graph import qos
from force_graph.clock import ns_to_stamp, stamp_to_ns
from force_graph.node import Node, main_wrapper
from force_graph.params import load_schema
from force_graph.services import add_trigger
from force_graph.startup import announce
from force_sensor_driver.acquisition import PoseGate
from force_sensor_driver.stage import build, wrench_msg
from robot_models import puma560
from robot_models.wrist_frames import WristFrames

SCHEMA = load_schema(Path(__file__).with_name("parameters.yaml"))
WRENCH_DEPTH = 100  # reader depth of /sim/wrench: a busy spin must not lose a stamp (sim time)
MAX_WAKE_GAP = 0.02  # realtime: longest sleep between deliveries [s] (8 set periods)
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
        self.in_frame = p.sensor_frame_id
        self.pose, self.cpu_ns, self.cpu_sets = None, 0, 0              # pose: (R, p) of ft_sensor in base_link
        self.gate = PoseGate(self.need_pose) if self.clock.sim else None   # sim time: poses by stamp
        if not self.need_pose:
            self.driver.tare()
        for key in ("tare_requests", "tare_ignored_busy", "tare_refused_contact"):
            self.diagnostics.count(key, 0)
        self.gauges_pub = self.create_publisher("force_graph_msgs/msg/StrainGauges", "/ft_sensor/gauges",
                                                qos.SENSOR_DATA)
        self.wrench_pub = self.create_publisher("geometry_msgs/msg/WrenchStamped", "/ft_sensor/wrench",
                                                qos.SENSOR_DATA)
        # sim time: each true wrench as it comes (a deferred set may wait for it); realtime: taken when
        # the node wakes for a delivery, each keyed by its DDS source time
        self.wrenches = self.create_input("geometry_msgs/msg/WrenchStamped", "/sim/wrench", self.on_wrench,
                                          qos.DEFAULT.replace(depth=WRENCH_DEPTH), polled=not self.clock.sim,
                                          history=True)
        # system time: the newest joint state is taken when sets are delivered (no decode and no
        # forward kinematics per 500 Hz state); sim time: every state, poses by stamp
        self.states = self.create_input("sensor_msgs/msg/JointState", "/joint_states", self.on_joint_state,
                                        polled=not self.clock.sim)
        self.create_subscription("std_msgs/msg/Empty", "~/tare", lambda _msg: self.request_tare())
        add_trigger(self, "~/tare", self.request_tare)            # std_srvs/Trigger, same rules as the topic
        self.loop = self.create_timer(p.poll_period, self.tick)   # realtime: then at each delivery
        self.create_timer(p.diagnostics_period, self.update_status)
        self.diagnostics.start(p.diagnostics_period)
        self.diagnostics.values.update(set_rate_hz=str(cfg.set_rate_hz), output_frame=p.output_frame,
                                       delivered_hz=str(self.decimator.delivered_hz(cfg.set_rate_hz)),
                                       filter_lag_s=str(self.driver.lag_s))
        announce(self, f"preset {p.preset}, {cfg.set_rate_hz:g} sets/s, decimation {p.decimation}, "
                 f"output frame {p.output_frame}", "/sim/wrench (the true wrench) and /joint_states (orientation)")

    def on_wrench(self, msg) -> None:
        f, t = msg.wrench.force, msg.wrench.torque
        w = np.array([f.x, f.y, f.z, t.x, t.y, t.z])
        bad = ("unknown_frame" if msg.header.frame_id != self.in_frame
               else "nan_input" if not np.all(np.isfinite(w)) else None)
        if bad:
            self.diagnostics.count(f"{bad}_msgs")
            self.get_logger().warn(f"/sim/wrench rejected: {bad} (frame_id {msg.header.frame_id!r})", throttle_s=2.0)
        key = stamp_to_ns(msg.header.stamp) if self.acq.sim else int(msg.sample_info.source_timestamp)
        if self.acq.true_wrench(key, self.now_ns(), w, bad) and self.acq.sim:
            self.tick()                                   # a deferred set may be waiting for exactly this wrench

    def on_joint_state(self, msg) -> None:
        try:  # names (any order) or, without names, the model's joint order
            q = ([msg.position[list(msg.name).index(n)] for n in self.wrist.joint_names] if msg.name
                 else msg.position)
            pose = self.wrist.sensor_pose(q)
        except (ValueError, IndexError) as exc:
            self.diagnostics.count("bad_joint_state")
            self.get_logger().warn(f"/joint_states rejected: {exc}", throttle_s=2.0)
            return
        if self.gate is not None:                  # sim time: by stamp, so every run uses the same poses
            self.gate.poses.add(stamp_to_ns(msg.header.stamp), pose)
            self.tick()
            return
        if self.pose is None:
            self.driver.tare()  # start-up tare: first moment the tool-weight orientation is known
        self.pose = pose

    def request_tare(self) -> tuple[bool, str]:
        """Tare request (topic or Trigger service): see ``DriverStage.tare_request``."""
        self.diagnostics.count("tare_requests")
        ok, why, key = self.stage.tare_request()
        if key:
            self.diagnostics.count(key)
            if key == "tare_refused_contact":
                self.get_logger().warn(f"tare refused: {why}", throttle_s=1.0)
        return ok, why

    def tick(self) -> None:
        c0 = time.thread_time_ns()
        self.wrenches.poll()                              # realtime: the true wrenches since the last look
        sets = self.acq.poll(self.now_ns())
        if self.gate is not None:                  # sim time: each set with the pose of its stamp
            sets = self.gate.sets(sets)
            for gset, bad, stamp_ns, pose, first in sets:
                self.pose = pose if self.need_pose else self.pose
                if first:
                    self.driver.tare()             # start-up tare at the first set with a known orientation
                self.deliver(gset, bad, stamp_ns)
        else:
            if sets or self.pose is None:
                self.states.poll()
            for gset, bad, stamp_ns in sets:
                self.deliver(gset, bad, stamp_ns)
            due = self.acq.next_delivery_ns()             # wake when the next set's 8th transfer is in
            if due is not None:                           # (a clock step never parks the sensor for long)
                self.loop.next_in(min((due - self.now_ns()) * 1e-9, MAX_WAKE_GAP))
        if sets:
            self.cpu_ns += time.thread_time_ns() - c0
            self.cpu_sets += len(sets)

    def deliver(self, gset, bad: str | None, stamp_ns: int) -> None:
        r = self.stage.process(gset, bad, self.pose)
        for key in r.counts:
            self.diagnostics.count(key)
        msg = self.gauges_pub.msg_type(sequence=gset.seq % 2**32, flags=r.flags, gauges=r.gauges,
                                       transfer_offset=r.transfer_offset)
        ns_to_stamp(stamp_ns, msg.header.stamp)
        msg.header.frame_id = self.in_frame
        self.gauges_pub.publish(msg)
        if r.wrench is not None:
            self.wrench_pub.publish(wrench_msg(self.wrench_pub.msg_type(), stamp_ns, self.stage.out_frame, r.wrench))

    def update_status(self) -> None:
        d, bad = self.diagnostics, self.acq.bad
        d.values.update(sets=str(self.driver.counters["sets"]), taring=str(self.driver.taring),
                        cpu_per_set_us=f"{self.cpu_ns / max(self.cpu_sets, 1) * 1e-3:.2f}")
        if bad or (self.need_pose and self.pose is None):
            d.status(1, f"no valid true wrench ({bad})" if bad else "no joint state yet")
        else:
            d.status(0, "taring" if self.driver.taring else "ok")


def main(argv=None) -> int:
    return main_wrapper(lambda a: ForceSensorDriver(a), argv)


if __name__ == "__main__":
    raise SystemExit(main())
