"""The servo in the singular neighbourhood, Khatib 1987 sec. VIII (coefficients with rank < m).

Lambda and Jbar act in the well-conditioned subspace only; the motion along the singular direction
u is controlled through the signed measure s(q) (sigma_min(J), eq. (70)) with joint forces Gamma_0
of the task's null space:

    s-ddot* = k_p (s_t - s) - k_v s-dot,        s-dot = grad s . qd
    Gamma_0 = grad s * s-ddot* / (grad^T (A^-1 - Jbar J A^-1) grad),  applied as [I - J^T Jbar^T] Gamma_0

s_t = 0 (into the singularity) when the goal lies on the side the singularity moves the tool to,
else 1.5 posture s0 (out of the neighbourhood, with the posture sign +1 / -1).
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from opspace_controller.dynamics import Coefficients, DynamicsCoefficientsLaw


class SingularServo:
    """s(q) and the sec. VIII joint forces.  ``position(q)``: the control-frame position [m] at q."""

    def __init__(self, dyn: DynamicsCoefficientsLaw, position: Callable[[np.ndarray], np.ndarray]):
        self.dyn, self.position = dyn, position

    def signed_s(self, q: np.ndarray) -> float:
        """Signed singularity measure: sigma_min(J) times sign det(J J^T-consistent square part)."""
        J = self.dyn.jacobian(q)
        sig = np.linalg.svd(J, compute_uv=False)
        sign = np.sign(np.linalg.det(J)) if J.shape[0] == J.shape[1] else 1.0
        return float(sig[-1] * (sign if sign != 0 else 1.0))

    def torque(self, q: np.ndarray, qd: np.ndarray, J: np.ndarray, coeffs: Coefficients, e: np.ndarray,
               posture: float, k_s: tuple) -> np.ndarray:
        """Null-space joint forces [N m] moving s -> 0 when the goal lies in the direction the singularity
        moves the end-effector, s -> posture * s0 (leaving D_s) otherwise.  e = x - x_d (m), posture:
        sign of s to leave with, k_s: (stiffness [1/s^2], damping [1/s]) of the s(q) servo."""
        dyn = self.dyn
        u = coeffs.U_singular[:, 0]
        s = self.signed_s(q)
        # gradient of s(q) by central differences of the Pinocchio Jacobian
        h, n = 1e-6, dyn.n
        grad = np.array([(self.signed_s(q + h * np.eye(n)[i]) - self.signed_s(q - h * np.eye(n)[i])) / (2 * h)
                         for i in range(n)])
        gn2 = float(grad @ grad)
        if gn2 < 1e-12:
            return np.zeros(n)
        # which way along u does leaving the singularity with the chosen posture move the tool?
        post = 1.0 if posture >= 0 else -1.0
        step = 0.05 * post * grad / np.sqrt(gn2)
        x0 = self.position(q)
        x1 = self.position(q + step)
        d_out = float(u @ (x1 - x0)[:len(u)] if len(u) <= 3 else u[:3] @ (x1 - x0))
        e_u = -float(u @ e)                                   # u . (x_d - x)
        s_target = 1.5 * post * dyn.s0 if e_u * d_out > 0 and abs(e_u) > 1e-4 else 0.0
        kp, kv = k_s
        # s-ddot* = kp (s_t - s) - kv s-dot
        sdd = kp * (s_target - s) - kv * float(grad @ qd)
        # Gamma_0 = grad s * beta: qdd = N A^-1 Gamma_0 with N = I - Jbar J, so s-ddot = beta grad^T N A^-1 grad
        # (grad^T (A^-1 - Jbar J A^-1) grad >= 0: the A^-1-weighted part of grad s outside the task)
        Ainv_g = np.linalg.solve(coeffs.A, grad)
        den = float(grad @ Ainv_g - grad @ (coeffs.Jbar @ (J @ Ainv_g)))
        if den < 1e-9:
            return np.zeros(n)
        gamma0 = grad * (sdd / den)
        return gamma0 - J.T @ (coeffs.Jbar.T @ gamma0)
