"""dynamics_coefficients node: the low-rate level of Khatib's two-level architecture (1987 sec. IV).

In: joint_states (q [rad], qd [rad/s] by joint name).  Out: dynamics/coefficients -- J, A, Lambda
(eq. 18 / 51), Jbar (eq. 52), B~, C~ (eqs. 36-40), g, s(q) and the singular subspace (sec. VIII),
compute time.  A ControlLoop at ``rate``: realtime, a timer on the latest joint state; lockstep, the
samples crossing the 1/rate grid, stamped t_k (the servo applies the same rule to know which
coefficients to wait for).  Refused joint states are counted (rejected_*); near a singularity
(s(q) <= s0) Lambda acts in the well-conditioned subspace and /diagnostics says so (WARN).
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from force_graph.clock import ns_to_stamp, stamp_to_ns
from force_graph.control_loop import ControlLoop
from force_graph.joints import JointOrder
from force_graph.node import Node, main_wrapper
from force_graph.params import Check, load_schema
from force_graph.startup import announce
from opspace_controller.coeff_msg import fill_msg, make_dynamics

SCHEMA = load_schema(Path(__file__).with_name("dynamics_parameters.yaml"), checks=[
    Check("task_axes", lambda v: None if v.task_axes and len(set(v.task_axes)) == len(v.task_axes) and
          all(isinstance(a, int) and 0 <= a < 6 for a in v.task_axes) else "distinct integers 0..5")])


class DynamicsCoefficientsNode(Node):
    """Khatib 1987 dynamic coefficients (J, A, Lambda, Jbar, B~, C~, g) at a low rate."""

    def __init__(self, args=None):
        super().__init__("dynamics_coefficients", args=args)
        p = self.p = self.declare_parameters(SCHEMA)
        self.loop = ControlLoop(self, p.mode, self._compute, trigger="timer", rate=p.rate, repeat=True,
                                compute_times=True)
        self.law = make_dynamics(p.robot, p.control_frame, p.task_axes, p.singularity_threshold, p.tool, p.armature)
        self.names, self.order = self.law.joint_names, JointOrder(self.law.joint_names)
        self._singular = False
        self.pub = self.create_publisher("force_graph_msgs/msg/DynamicsCoefficients", "dynamics/coefficients")
        self.loop.input("sensor_msgs/msg/JointState", "joint_states", self._on_states, latest=True)  # no 500 Hz wake
        self.diagnostics.counters.update(dict.fromkeys(("rejected_nonfinite", "rejected_length", "rejected_names",
                                                        "singular_updates", "failed_updates"), 0))
        self.create_timer(p.diagnostics_period, self._report)
        self.diagnostics.start(p.diagnostics_period)
        self.loop.start()
        announce(self, f"mode {p.mode}, {p.rate:g} Hz, {p.robot}, control frame {p.control_frame}", "joint states")

    def _on_states(self, msg) -> None:
        bad, q = self.order.check(msg.name, msg.position)
        if bad is None:
            bad, qd = self.order.check(msg.name, msg.velocity) if len(msg.velocity) else (None, np.zeros(len(q)))
        if bad:
            self.diagnostics.count(f"rejected_{bad}")
            self.get_logger().warn(f"refused joint state ({bad})", throttle_s=1.0)
            return
        self.loop.sample(stamp_to_ns(msg.header.stamp), (q, qd, int(msg.sample_info.source_timestamp)))

    def _compute(self, stamp: int, _t: float, item) -> None:
        """Eqs. (18), (36)-(40), (51)-(52) at the joint state stamped ``stamp`` [ns]."""
        q, qd, src = item
        t0 = time.perf_counter()
        try:
            c = self.law(q, qd)
        except (ValueError, np.linalg.LinAlgError) as exc:
            self.diagnostics.count("failed_updates")
            self.get_logger().warn(f"coefficients not computed: {exc}", throttle_s=1.0)
            return
        dt = time.perf_counter() - t0
        msg = self.pub.msg_type()
        fill_msg(msg, c, self.names, self.p.control_frame, self.p.task_axes, self.p.singularity_threshold, dt)
        ns_to_stamp(stamp, msg.header.stamp)
        msg.header.frame_id = "base_link"
        self.pub.publish(msg)
        self.loop.compute_time(dt)
        self.loop.latency(src)
        if c.singular:
            self.diagnostics.count("singular_updates")
            if not self._singular:
                self.get_logger().warn(f"singular neighbourhood: s(q) = {c.s:.4g} <= s0; Lambda restricted to "
                                       f"rank {c.rank}", throttle_s=1.0)
        self._singular = c.singular
        self.diagnostics.set("singularity_measure", f"{c.s:.4g}")

    def _report(self) -> None:
        d, done = self.diagnostics, self.pub.published
        self.loop.report(done)
        d.set("published", done)
        bad = sum(d.counters[f"rejected_{k}"] for k in ("nonfinite", "length", "names"))
        d.status(1 if (self._singular or bad) else 0,
                 ("singular neighbourhood" if self._singular else "ok") + f", {bad} refused joint states")


def main(argv=None) -> int:
    return main_wrapper(lambda a: DynamicsCoefficientsNode(a), argv)


if __name__ == "__main__":
    raise SystemExit(main())
