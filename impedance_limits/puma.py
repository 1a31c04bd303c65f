"""The PUMA 560's numbers for the Lawrence analysis, read from ``robot_models`` (never sim_plant).

Joint-side quantities of a geared DC drive (motor side tau_o,m, beta_o,m, I_m, f_m; gear N):
stall torque N tau_o,m [N m], back-EMF N^2 beta_o,m [N m s/rad] (the motor turns N times faster
and its torque is multiplied by N), rotor inertia N^2 I_m [kg m^2], viscous f_l + N^2 f_m
[N m s/rad].  The arm at a configuration q gives M_o = M(q) + diag(N^2 I_m) (eq (4-8)) and the
6 x 6 Jacobian of the tool tip (``tool_tip``, axes of base_link) for the Cartesian map (4-2).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from impedance_limits.describing import Actuator, MassSpringDamper
from robot_models import (
    PUMA560_QN,
    JointDrive,
    ToolParams,
    puma560,
    puma560_drives,
    with_tool,
)

def joint_actuator(drive: JointDrive, gear_ratio: float | None = None) -> Actuator:
    """Joint-side eq (2-2) limit of a drive: tau_o = N tau_o,m, beta_o = N^2 beta_o,m."""
    n = drive.gear_ratio if gear_ratio is None else float(gear_ratio)
    if not np.isfinite(n) or n <= 0:
        raise ValueError(f"gear ratio must be finite and > 0, got {gear_ratio!r}")
    return Actuator(tau_o=n * drive.stall_torque, beta_o=n ** 2 * drive.back_emf)


def joint_open_loop(drive: JointDrive, link_inertia: float,
                    gear_ratio: float | None = None) -> MassSpringDamper:
    """Z_m of one joint (others locked), rigid transmission: m = I_l + N^2 I_m,
    b = f_l + N^2 f_m, eq (4-9)."""
    n = drive.gear_ratio if gear_ratio is None else float(gear_ratio)
    if not np.isfinite(link_inertia) or link_inertia < 0:
        raise ValueError(f"link inertia must be finite and >= 0, got {link_inertia!r}")
    return MassSpringDamper(m=link_inertia + n ** 2 * drive.motor_inertia,
                            b=drive.link_viscous + n ** 2 * drive.motor_viscous)


def amplifier_torque(drive: JointDrive, gear_ratio: float | None = None) -> float:
    """Joint torque [N m] at the amplifier's input clip: N k_m g_a U_max (Pfeffer eq (17)).
    A second, pure-torque saturation in series with eq (2-2); not in Lawrence's model."""
    n = drive.gear_ratio if gear_ratio is None else float(gear_ratio)
    return n * drive.torque_constant * drive.amp_gain * drive.amp_limit


@dataclass
class PumaAt:
    """The linearised PUMA at one configuration (eq (4-8)); all SI, joint order joint1..6."""

    q: np.ndarray
    """Configuration theta_o [rad]."""
    M_o: np.ndarray
    """Joint-space inertia incl. rotors [kg m^2] (6 x 6)."""
    B_m: np.ndarray
    """Diagonal viscous damping f_l + N^2 f_m [N m s/rad] (6 x 6)."""
    B_o: np.ndarray
    """Back-EMF constants N^2 beta_o,m [N m s/rad] (length 6)."""
    T_o: np.ndarray
    """Stall torques N tau_o,m [N m] (length 6)."""
    J: np.ndarray
    """Tool-tip Jacobian (linear; angular) in base_link axes (6 x 6)."""
    tip_position: np.ndarray
    """Tool-tip position in base_link [m]."""

    def Zm(self, omega: float) -> np.ndarray:
        """Z_m(jw) = -w^2 M_o + jw B_m, eq (4-9)."""
        return -omega ** 2 * self.M_o + 1j * omega * self.B_m


def puma_at(q=None, drives: list[JointDrive] | None = None,
            tool: ToolParams | None = None) -> PumaAt:
    """Linearised PUMA 560 (Corke/Armstrong inertias, the tool of Volpe & Khosla) at q."""
    q = np.array(PUMA560_QN if q is None else q, dtype=float).reshape(-1)
    if q.size != 6 or not np.all(np.isfinite(q)):
        raise ValueError(f"q must be 6 finite joint angles [rad], got {q!r}")
    drives = puma560_drives() if drives is None else list(drives)
    if len(drives) != 6:
        raise ValueError(f"need 6 drives, got {len(drives)}")
    robot = puma560(with_motor_inertia=False)
    model, _, tip = with_tool(robot, robot.ee_frame, ToolParams() if tool is None else tool)
    data = model.createData()
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    n = np.array([d.gear_ratio for d in drives])
    M_o = M + np.diag(n ** 2 * np.array([d.motor_inertia for d in drives]))
    B_m = np.diag([d.link_viscous + d.gear_ratio ** 2 * d.motor_viscous for d in drives])
    J = pin.computeFrameJacobian(model, data, q, tip, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    pin.framesForwardKinematics(model, data, q)
    return PumaAt(q=q, M_o=M_o, B_m=B_m,
                  B_o=np.array([d.gear_ratio ** 2 * d.back_emf for d in drives]),
                  T_o=np.array([d.gear_ratio * d.stall_torque for d in drives]),
                  J=np.array(J), tip_position=data.oMf[tip].translation.copy())


def cartesian_pd_gains(k: float, b: float, rot_scale: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """6 x 6 Cartesian stiffness K_x and damping B_x of an impedance law at the tool tip:
    k [N/m], b [N s/m] on the three translations, k r^2 [N m/rad], b r^2 on the rotations."""
    s = np.array([1.0, 1.0, 1.0, rot_scale ** 2, rot_scale ** 2, rot_scale ** 2])
    return np.diag(k * s), np.diag(b * s)


def cartesian_law_joint_impedance(arm: PumaAt, K_x, B_x, omega: float) -> tuple[np.ndarray, np.ndarray]:
    """(C, Z_c) in joint space of the Cartesian PD law tau = J^T(-K_x dx - B_x dx'), about q:
    C = -J^T (K_x + jw B_x) J (eq (4-4) linearised), Z_c = Z_m - C (eq (4-5))."""
    C = -arm.J.T @ (np.asarray(K_x) + 1j * omega * np.asarray(B_x)) @ arm.J
    return C, arm.Zm(omega) - C


def cartesian_axis(arm: PumaAt, K_x, B_x, axis: int, omega, amplitudes) -> dict:
    """Lawrence sec. 4 along one base_link axis (0, 1, 2 = x, y, z) of the tool tip, for a tip
    force d sin(w t) along it under the Cartesian PD law (K_x, B_x):

    - Z_c: linear directional impedance 1/(e^T Z_x^-1 e), Z_x = J^-T Z_c J^-1 (eq (4-2));
    - Y: the same with Z_m + jw B_o (the large-amplitude extreme of eq (4-7));
    - d_max [N], joint_limiting: multi-joint keep-linear bound and the joint that clips first;
    - Z[i_amp, i_w]: d / x_axis with x = J theta, theta of eq (4-7) (``joint_response``);
    - l[i_amp, i_w, joint]: the diagonal of L(Lambda).
    """
    from impedance_limits.describing import check_omega
    from impedance_limits.multijoint import (
        cartesian_impedance,
        directional_impedance,
        joint_response,
        keep_linear_bound,
    )
    w = check_omega(omega)
    amps = np.atleast_1d(np.asarray(amplitudes, dtype=float))
    if axis not in (0, 1, 2):
        raise ValueError(f"axis must be 0, 1 or 2 (x, y, z of base_link), got {axis!r}")
    if amps.size == 0 or not np.all(np.isfinite(amps)) or np.any(amps <= 0):
        raise ValueError("disturbance amplitudes must be a non-empty list of finite numbers > 0")
    e = np.zeros(6)
    e[axis] = 1.0
    u = arm.J.T @ e
    out = {"omega": w, "amplitudes": amps, "Z_c": np.empty(w.size, complex),
           "Y": np.empty(w.size, complex), "d_max": np.empty(w.size),
           "joint_limiting": np.empty(w.size, int),
           "Z": np.empty((amps.size, w.size), complex), "l": np.empty((amps.size, w.size, 6))}
    for j, wj in enumerate(w):
        _, Zc = cartesian_law_joint_impedance(arm, K_x, B_x, wj)
        Zm = arm.Zm(wj)
        out["Z_c"][j] = directional_impedance(cartesian_impedance(Zc, arm.J), e)
        out["Y"][j] = directional_impedance(
            cartesian_impedance(Zm + 1j * wj * np.diag(arm.B_o), arm.J), e)
        out["d_max"][j], out["joint_limiting"][j] = keep_linear_bound(Zm, Zc, arm.B_o, arm.T_o, wj, u)
        for i, d in enumerate(amps):
            r = joint_response(Zm, Zc, arm.B_o, arm.T_o, wj, u * d)
            out["Z"][i, j] = d / (arm.J @ r["theta"])[axis]
            out["l"][i, j] = np.diag(r["L"])
    return out
