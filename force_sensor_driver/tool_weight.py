"""End-effector weight compensation (Volpe & Khosla 1993, sec. 6.2, eqs 28-33, Fig 10).

The end effector (everything beyond the gauges) has effective mass m_e with
its centre of mass l_e along the approach vector a (unit, the sensor z axis
in Paul's n-o-a convention). Its weight loads the sensor with a force of
m_e g and a torque that depends on the angle between a and "down".

Figures (checked): m_e = 0.57 kg, l_e = 4.1 cm give m_e g = 0.57 * 9.80665
= 5.59 N (paper: 5.6 N) and a maximum torque l_e m_e g = 0.229 N*m (paper:
0.22 N*m, i.e. 4 % lower: read as truncation of 0.229; eq. 28 is kept as
written).

Sign convention: the sensor reports the wrench the distal side (tool and
whatever touches it) exerts on the sensor, at the sensor origin. Then the
tool's weight contributes F = m_e g_vec and tau = l_e a x F.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Standard gravity, m/s^2.
G0 = 9.80665
#: REP-103 world frame: z up, so gravity points along -z, m/s^2.
GRAVITY_WORLD = np.array([0.0, 0.0, -G0])


@dataclass(frozen=True)
class ToolWeightConfig:
    """The end effector beyond the gauges (Fig 10)."""

    mass_kg: float = 0.57
    """Effective mass m_e, kg (sec. 6.2)."""
    length_m: float = 0.041
    """Distance l_e from sensor origin to the centre of mass along a, m (sec. 6.2)."""
    approach_axis_sensor: tuple[float, float, float] = (0.0, 0.0, 1.0)
    """Approach vector a in the sensor frame (unit after normalising), -."""

    def __post_init__(self) -> None:
        if not np.isfinite(self.mass_kg) or self.mass_kg < 0.0:
            raise ValueError(f"mass_kg must be finite and >= 0, got {self.mass_kg}")
        if not np.isfinite(self.length_m) or self.length_m < 0.0:
            raise ValueError(f"length_m must be finite and >= 0, got {self.length_m}")
        a = np.asarray(self.approach_axis_sensor, dtype=float)
        if a.shape != (3,) or not np.all(np.isfinite(a)) or np.linalg.norm(a) == 0.0:
            raise ValueError(f"approach_axis_sensor must be a finite non-zero 3-vector, got {a}")
        object.__setattr__(self, "approach_axis_sensor",
                           tuple(float(x) for x in a / np.linalg.norm(a)))


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b for 3-vectors (np.cross is ~15x slower on one pair)."""
    return np.array([a[1] * b[2] - a[2] * b[1],
                     a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def _rotation(r, name: str) -> np.ndarray:
    m = np.asarray(r, dtype=float)
    if m.shape != (3, 3):
        raise ValueError(f"{name} must be 3x3, got {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ValueError(f"{name} contains NaN/inf")
    return m


def tool_weight_wrench(r_world_sensor, tool: ToolWeightConfig = ToolWeightConfig(),
                       gravity_world=GRAVITY_WORLD) -> np.ndarray:
    """Wrench (6,) the tool's weight puts on the sensor, sensor frame, N and N*m.

    Vector form of eqs 28-33: F_s = m_e R^T g_w, tau_s = l_e a_s x F_s, with R
    the sensor orientation in the world (columns: sensor axes in world).
    """
    r = _rotation(r_world_sensor, "r_world_sensor")
    f = tool.mass_kg * (r.T @ np.asarray(gravity_world, dtype=float))
    tau = tool.length_m * cross3(np.asarray(tool.approach_axis_sensor), f)
    return np.concatenate((f, tau))


def bias_torque_eq28_33(approach_world, tool: ToolWeightConfig = ToolWeightConfig(),
                        g: float = G0) -> np.ndarray:
    """End-effector bias torque (tau_x, tau_y, 0) in the world frame, N*m, eqs 28-33.

    |tau| = l_e m_e g sin(theta)       (28)
    tau_x = |tau| sin(phi)             (29)
    tau_y = -|tau| cos(phi)            (30)
    sin(theta) = sqrt(a_x^2 + a_y^2)   (31)
    sin(phi) = a_y / sqrt(a_x^2 + a_y^2)  (32; the extracted text drops a_y
        and repeats (31); re-derived from (33) and sin^2 + cos^2 = 1)
    cos(phi) = a_x / sqrt(a_x^2 + a_y^2)  (33)

    The paper's sign is the torque the sensor must supply to hold the tool
    (gravity along -z): it equals minus the world-frame torque part of
    :func:`tool_weight_wrench`. For a vertical approach (sin theta = 0) the
    torque is zero and phi is undefined.
    """
    a = np.asarray(approach_world, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"approach_world must be a finite 3-vector, got {a}")
    a = a / np.linalg.norm(a)
    s_theta = float(np.hypot(a[0], a[1]))              # (31)
    tau = tool.length_m * tool.mass_kg * g * s_theta   # (28)
    if s_theta == 0.0:
        return np.zeros(3)
    s_phi, c_phi = a[1] / s_theta, a[0] / s_theta      # (32), (33)
    return np.array([tau * s_phi, -tau * c_phi, 0.0])  # (29), (30)
