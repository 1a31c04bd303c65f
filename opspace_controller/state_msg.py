"""ServoOutput -> force_graph_msgs/OpspaceState."""
from __future__ import annotations

import numpy as np
import pinocchio as pin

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
