"""opspace_controller's outputs: JointTorqueCommand for torque_servo and ServoOutput ->
force_graph_msgs/OpspaceState, both stamped with the joint-state sample t_k they answer."""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from force_graph import qos
from force_graph.clock import ns_to_stamp
from opspace_controller.servo import PHASE_FAULT


def fill_state(m, o, f_ref: np.ndarray, c, w_age: float, strategy: int) -> None:
    """Fill an OpspaceState (header stamp set by the caller) from a servo step ``o``; c = (stamp_ns,
    Coefficients) used, or None; w_age: age of the wrench used [s]."""
    m.header.frame_id = "base_link"
    qx = pin.Quaternion(np.asfortranarray(o.R, dtype=float))  # C-order leaks 80 B / call (eigenpy 3.13)
    m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(a) for a in o.x)
    m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w = \
        (float(a) for a in qx.coeffs())
    for dst, v in ((m.twist.linear, o.xd[:3]), (m.twist.angular, o.xd[3:]), (m.wrench_measured.force, o.f[:3]),
                   (m.wrench_measured.torque, o.f[3:]), (m.force_error.force, o.f_err[:3]),
                   (m.force_error.torque, o.f_err[3:]), (m.force_command.force, f_ref[:3]),
                   (m.force_command.torque, f_ref[3:])):
        dst.x, dst.y, dst.z = (float(a) for a in v)
    m.phase, m.strategy = int(o.phase), int(strategy)
    m.coefficients_age = float("inf") if c is None else (m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
                                                          - c[0] * 1e-9)
    m.wrench_age, m.joint_torque = float(w_age), np.asarray(o.tau, dtype=float).tolist()
    m.singularity_measure = float(c[1].s) if c else 0.0
    m.holding, m.hold_reason = o.phase == PHASE_FAULT, o.hold_reason


class OpspaceOutputs:
    """joint_torque_command (gamma [N m], constrained flags) and opspace/state, stamped t_k [ns]."""

    def __init__(self, node, names):
        self.pub = node.create_publisher("force_graph_msgs/msg/JointTorqueCommand", "joint_torque_command",
                                         qos.COMMANDS)
        self.pub_state = node.create_publisher("force_graph_msgs/msg/OpspaceState", "opspace/state")
        self.names, self.held = list(names), None        # held: (s, tau, constrained) of the latest step

    def command(self, s: int, tau, cons) -> None:
        """Publish gamma ``tau`` [N m] stamped ``s`` [ns] with ``cons``, one constrained flag per joint."""
        self.held = (s, tau, cons)
        self._command(s, tau, cons)

    def hold(self, s: int) -> None:
        """The held command, stamped ``s`` (lockstep, between two grid points); none before a first step."""
        if self.held is not None:
            self._command(s, self.held[1], self.held[2])

    def _command(self, s: int, tau, cons) -> None:
        msg = self.pub.msg_type(name=self.names, torque=np.asarray(tau).tolist(),
                                constrained=[bool(c) for c in cons])
        ns_to_stamp(s, msg.header.stamp)
        self.pub.publish(msg)

    def state(self, s: int, o, f_ref, c, w_age: float, strategy: int) -> None:
        m = self.pub_state.msg_type()
        ns_to_stamp(s, m.header.stamp)
        fill_state(m, o, f_ref, c, w_age, strategy)
        self.pub_state.publish(m)


def status(d, servo) -> None:
    """/diagnostics: phase, contact-ceiling trips; WARN while holding or after refused inputs."""
    d.set("phase", servo.phase)
    d.set("contact_ceiling_trips", servo.ceiling_trips)
    bad = sum(v for k, v in d.counters.items() if k.startswith("rejected_"))
    hold = servo.phase == PHASE_FAULT
    d.status(1 if hold or bad else 0, ("holding" if hold else "ok") + f", {bad} refused inputs")
