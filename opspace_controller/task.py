"""Task specification: the selection matrices Omega and Omega~ (Khatib 1987 eqs. (1)-(4)).

Omega = diag(S_f^T Sigma_f S_f, S_tau^T Sigma_tau S_tau) selects the motion-controlled directions
and Omega~ = diag(S_f^T (I - Sigma_f) S_f, S_tau^T (I - Sigma_tau) S_tau) the force-controlled ones,
both in base_link axes; S_f, S_tau rotate base_link into the task frame (rows = task axes).
Pure: numpy in, numpy out.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

ORTHONORMAL_TOL = 1e-6
"""Largest |S S^T - I| accepted for a selection rotation [-]."""


def _eye() -> np.ndarray:
    return np.eye(3)


@dataclass
class TaskGains:
    """Gains of the unified law, per task axis (3 linear, 3 angular), task frame."""

    kp: np.ndarray = field(default_factory=lambda: np.array([400.0] * 3 + [400.0] * 3))
    """Motion stiffness of the unit-mass system [1/s^2] (eq. 31)."""
    kv: np.ndarray = field(default_factory=lambda: np.array([40.0] * 3 + [40.0] * 3))
    """Motion damping of the unit-mass system [1/s] (eqs. 31-32)."""
    kf_p: np.ndarray = field(default_factory=lambda: np.full(6, 1.0))
    """Proportional force gain [-] (force error -> command wrench)."""
    kf_i: np.ndarray = field(default_factory=lambda: np.full(6, 30.0))
    """Integral force gain [1/s]."""
    kv_f: np.ndarray = field(default_factory=lambda: np.full(6, 60.0))
    """Velocity damping in force-controlled directions, F*_s = -kv_f xd [1/s] (eq. 46)."""

    def check(self) -> "TaskGains":
        """Validated copy: six finite, non-negative values each (ValueError naming the gain)."""
        out = {}
        for k in ("kp", "kv", "kf_p", "kf_i", "kv_f"):
            v = np.asarray(getattr(self, k), dtype=float).reshape(-1)
            if v.size != 6 or not np.all(np.isfinite(v)) or np.any(v < 0):
                raise ValueError(f"gain {k} must be 6 finite values >= 0, got {getattr(self, k)!r}")
            out[k] = v
        return TaskGains(**out)

    def blend(self, other: "TaskGains", a: float) -> "TaskGains":
        """(1 - a) self + a other."""
        return TaskGains(**{k: (1 - a) * getattr(self, k) + a * getattr(other, k)
                            for k in ("kp", "kv", "kf_p", "kf_i", "kv_f")})


@dataclass
class TaskSelection:
    """S_f, Sigma_f, S_tau, Sigma_tau (eqs. 1-4); sigma True = motion-controlled axis."""

    S_f: np.ndarray = field(default_factory=_eye)
    sigma_f: np.ndarray = field(default_factory=lambda: np.ones(3, dtype=bool))
    S_tau: np.ndarray = field(default_factory=_eye)
    sigma_tau: np.ndarray = field(default_factory=lambda: np.ones(3, dtype=bool))

    def check(self) -> "TaskSelection":
        """Validated copy: S rotations orthonormal (ValueError otherwise)."""
        out = []
        for name, S in (("s_f", self.S_f), ("s_tau", self.S_tau)):
            S = np.asarray(S, dtype=float).reshape(3, 3)
            if not np.all(np.isfinite(S)) or np.abs(S @ S.T - np.eye(3)).max() > ORTHONORMAL_TOL:
                raise ValueError(f"{name} is not orthonormal")
            out.append(S)
        return TaskSelection(out[0], np.asarray(self.sigma_f, dtype=bool).reshape(3), out[1],
                             np.asarray(self.sigma_tau, dtype=bool).reshape(3))

    def S(self) -> np.ndarray:
        """6x6 block rotation base_link -> task frame."""
        out = np.zeros((6, 6))
        out[:3, :3], out[3:, 3:] = self.S_f, self.S_tau
        return out

    def omegas(self) -> tuple[np.ndarray, np.ndarray]:
        """(Omega, Omega~), 6x6 in base_link axes (Khatib 1987 eqs. (1)-(4))."""
        S = self.S()
        sig = np.concatenate([self.sigma_f, self.sigma_tau]).astype(float)
        # Omega = S^T Sigma S
        Omega = S.T @ np.diag(sig) @ S
        # Omega~ = S^T (I - Sigma) S
        Omega_t = S.T @ np.diag(1.0 - sig) @ S
        return Omega, Omega_t

    @classmethod
    def from_msg(cls, msg) -> "TaskSelection":
        """From a force_graph_msgs/TaskSpec (validated)."""
        return cls(np.reshape(np.asarray(msg.s_f, dtype=float), (3, 3)), np.asarray(msg.sigma_f, dtype=bool),
                   np.reshape(np.asarray(msg.s_tau, dtype=float), (3, 3)),
                   np.asarray(msg.sigma_tau, dtype=bool)).check()


def gains_from_msg(msg) -> TaskGains:
    """TaskGains from a force_graph_msgs/TaskSpec (validated: finite, >= 0)."""
    return TaskGains(kp=msg.kp, kv=msg.kv, kf_p=msg.kf_p, kf_i=msg.kf_i, kv_f=msg.kv_f).check()


def rotation_error(R: np.ndarray, R_d: np.ndarray) -> np.ndarray:
    """Instantaneous angular rotation error delta phi [rad], base axes, from unit quaternions
    (Khatib 1987 sec. V): the rotation vector of R R_d^T, i.e. x_r - x_rd for small errors."""
    import pinocchio as pin

    # column-major: eigenpy 3.13's Quaternion(3x3) leaks 80 B per call on a C-order array (issue 17.7)
    qa = pin.Quaternion(np.asfortranarray(R, dtype=float))
    qd = pin.Quaternion(np.asfortranarray(R_d, dtype=float))
    qe = qa * qd.conjugate()                     # error quaternion R R_d^T
    w, v = float(qe.w), np.array(qe.vec(), dtype=float)
    if w < 0.0:                                  # shortest rotation
        w, v = -w, -v
    nv = float(np.linalg.norm(v))
    if nv < 1e-12:
        return 2.0 * v
    return 2.0 * np.arctan2(nv, w) * v / nv
