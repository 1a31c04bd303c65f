"""Input checks of opspace_controller (pure): wrenches and poses by frame (joint vectors by name:
force_graph.joints.JointOrder).

Each function returns ``(reason, value)``: reason is None when the input is usable, else the short
key counted in /diagnostics as ``rejected_<reason>`` (nonfinite, length, names, frame, quaternion).
"""
from __future__ import annotations

import numpy as np

FRAMES = ("base_link", "tool0", "ft_sensor")
"""Frames a wrench / force command may be given in ('' is read as base_link)."""


def wrench_vector(w) -> np.ndarray:
    """geometry_msgs/Wrench -> (fx fy fz tx ty tz)."""
    return np.array([w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z], dtype=float)


def wrench_to_base(frame: str, w6: np.ndarray, R_s: np.ndarray, p_s: np.ndarray, p_tip: np.ndarray,
                   R_tip: np.ndarray):
    """A wrench given in ``frame`` as (force, torque about that frame's origin) -> base axes, torque
    about the tool tip (the control point ``tool0``).  ft_sensor: sensor axes, about the sensor origin;
    tool0: tool axes (= sensor axes), about the tip; base_link / '': base axes, about the base origin
    (the force_sensor_driver conventions)."""
    w6 = np.asarray(w6, dtype=float)
    if w6.shape != (6,) or not np.all(np.isfinite(w6)):
        return "nonfinite", None
    f, t = w6[:3], w6[3:]
    if frame == "ft_sensor":
        f_b, t_b, origin = R_s @ f, R_s @ t, p_s
    elif frame == "tool0":
        f_b, t_b, origin = R_tip @ f, R_tip @ t, p_tip
    elif frame in ("base_link", ""):
        f_b, t_b, origin = f, t, np.zeros(3)
    else:
        return "frame", None
    # shift the moment to the tool tip: t_tip = t_o + (o - p_tip) x f
    t_tip = t_b + np.cross(origin - p_tip, f_b)
    return None, np.concatenate([f_b, t_tip])


def pose_from_msg(pose, frame: str):
    """geometry_msgs/Pose in base_link ('' accepted) -> (p [m], R); unit quaternion required."""
    if frame not in ("base_link", ""):
        return "frame", None
    p = np.array([pose.position.x, pose.position.y, pose.position.z], dtype=float)
    qv = np.array([pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w], dtype=float)
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(qv))):
        return "nonfinite", None
    if abs(np.linalg.norm(qv) - 1.0) > 1e-3:
        return "quaternion", None
    import pinocchio as pin

    R = pin.Quaternion(qv[3], qv[0], qv[1], qv[2]).normalized().toRotationMatrix()
    return None, (p, R)
