"""Synthetic standard messages for tests and the throughput benchmark.

Values are deterministic functions of the sample index ``i`` so a reader can
check what it decodes against what was written.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

WRENCH = "geometry_msgs/msg/WrenchStamped"
JOINT_STATE = "sensor_msgs/msg/JointState"
#: Joint names of the sample JointState (a 7-axis arm).
JOINTS = tuple(f"joint_{k}" for k in range(1, 8))


def stamp(ts: "Typestore", t_ns: int) -> Any:
    """builtin_interfaces/msg/Time for ``t_ns`` [ns since epoch]."""
    sec, nsec = divmod(int(t_ns), 1_000_000_000)
    return ts.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec)


def wrench_stamped(ts: "Typestore", i: int, t_ns: int, frame: str = "ft_sensor") -> Any:
    """WrenchStamped sample ``i``: force [N] and torque [N m] ramps of ``i``."""
    t = ts.types
    vec = t["geometry_msgs/msg/Vector3"]
    return t[WRENCH](
        header=t["std_msgs/msg/Header"](stamp=stamp(ts, t_ns), frame_id=frame),
        wrench=t["geometry_msgs/msg/Wrench"](
            force=vec(x=float(i), y=-0.5 * i, z=1e-3 * i),
            torque=vec(x=0.01 * i, y=0.0, z=-float(i)),
        ),
    )


def joint_state(ts: "Typestore", i: int, t_ns: int) -> Any:
    """JointState sample ``i`` of a 7-joint arm: position [rad], velocity [rad/s], effort [N m]."""
    t = ts.types
    k = np.arange(len(JOINTS), dtype=np.float64)
    return t[JOINT_STATE](
        header=t["std_msgs/msg/Header"](stamp=stamp(ts, t_ns), frame_id=""),
        name=list(JOINTS),
        position=np.sin(1e-3 * i + k),
        velocity=np.cos(1e-3 * i + k),
        effort=0.1 * i + k,
    )
