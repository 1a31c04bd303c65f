"""Transforms of a :class:`~robot_description.urdf.Description` tree (pure numpy, no DDS).

A revolute joint's transform parent -> child is ``origin * Rz(q)`` about its axis (URDF);
a fixed joint's is its origin, published once on ``/tf_static``.  Poses come as
``(parent, child, translation (3,) [m], quaternion (x, y, z, w))``, what
geometry_msgs/TransformStamped carries.
"""
from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from force_graph import msgs
from force_graph.clock import ns_to_stamp
from robot_description.urdf import Description

Transform = tuple[str, str, np.ndarray, np.ndarray]


def _axis_rotation(axis, angle: float) -> np.ndarray:
    return pin.AngleAxis(angle, np.asarray(axis, float) / np.linalg.norm(axis)).matrix()


def _pose(parent: str, child: str, x: pin.SE3) -> Transform:
    return parent, child, np.array(x.translation, float), np.array(pin.Quaternion(x.rotation).coeffs(), float)


class TfTree:
    """The moving and fixed transforms of one robot description."""

    def __init__(self, desc: Description):
        self.desc = desc
        self.revolute = [j for j in desc.joints if j.type == "revolute"]
        self.fixed = [j for j in desc.joints if j.type == "fixed"]
        self.joint_names = [j.name for j in self.revolute]
        self._index = {n: i for i, n in enumerate(self.joint_names)}

    def static_transforms(self) -> list[Transform]:
        return [_pose(j.parent, j.child, j.origin) for j in self.fixed]

    def transforms(self, names: list[str], positions) -> list[Transform]:
        """Transforms of the revolute joints named in ``names`` at ``positions`` [rad].

        Raises ValueError for a length mismatch, a non-finite angle or an unknown joint name
        (a joint of the tree missing from ``names`` is simply not published).
        """
        positions = list(positions)
        if len(names) != len(positions):
            raise ValueError(f"{len(names)} joint names but {len(positions)} positions")
        out = []
        for name, q in zip(names, positions):
            i = self._index.get(name)
            if i is None:
                raise ValueError(f"unknown joint '{name}' (known: {', '.join(self.joint_names)})")
            if not math.isfinite(q):
                raise ValueError(f"joint '{name}' position {q} is not finite")
            j = self.revolute[i]
            out.append(_pose(j.parent, j.child, j.origin * pin.SE3(_axis_rotation(j.axis, float(q)), np.zeros(3))))
        return out

    def world_pose(self, frame: str, q_by_name: dict[str, float]) -> pin.SE3:
        """Pose of ``frame`` in the tree's root (base_link), composing the transforms (for tests/tools)."""
        parent_of = {j.child: j for j in self.desc.joints}
        x = pin.SE3.Identity()
        while frame in parent_of:
            j = parent_of[frame]
            local = j.origin
            if j.type == "revolute":
                local = local * pin.SE3(_axis_rotation(j.axis, float(q_by_name[j.name])), np.zeros(3))
            x = local * x
            frame = j.parent
        return x


def tf_message(msg, transforms, stamp_ns: int):
    """Fill a tf2_msgs/TFMessage ``msg`` with ``transforms`` [(parent, child, xyz [m], quaternion
    (x, y, z, w))], each stamped ``stamp_ns`` [ns]."""
    ts_cls = msgs.get("geometry_msgs/msg/TransformStamped")
    for parent, child, xyz, quat in transforms:
        t = ts_cls()
        ns_to_stamp(stamp_ns, t.header.stamp)
        t.header.frame_id, t.child_frame_id = parent, child
        t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = map(float, xyz)
        (t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z,
         t.transform.rotation.w) = map(float, quat)
        msg.transforms.append(t)
    return msg
