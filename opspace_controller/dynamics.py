"""Dynamic coefficients of the operational-space formulation (Khatib 1987 secs. III, IV, VI, VIII).

The low-rate level of the two-level architecture: from (q, qd) compute J(q) at the control frame,
A(q), Lambda(q), the dynamically consistent inverse Jbar(q), the Coriolis / centrifugal
coefficient matrices B~(q), C~(q) and g(q).  The servo level then evaluates
b~ = B~[qd qd] + C~[qd^2] with its own, current qd (eq. 39).

Every rigid-body quantity is Pinocchio's: ``crba`` (A), ``computeMinverse`` (A^-1),
``computeGeneralizedGravity`` (g), ``getFrameJacobian`` (J), ``computeCoriolisMatrix`` (the
Christoffel coefficients of b, eq. 36) and ``getFrameJacobianTimeVariation`` (those of h = Jdot qd,
eq. 38).  Nothing here is hand-derived.

Pure: numpy in, numpy out, no DDS.  Frames: Jacobians are expressed at the control frame's origin
with base_link axes (Pinocchio LOCAL_WORLD_ALIGNED): rows 0-2 linear [m/rad], rows 3-5 angular.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from robot_models import RobotModel, ToolParams, with_tool

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def pair_index(n: int) -> list[tuple[int, int]]:
    """Index pairs (j, k), j < k, in the order of [qd qd] (Khatib 1987 eq. (37))."""
    return [(j, k) for j in range(n) for k in range(j + 1, n)]


def qdqd(qd: np.ndarray) -> np.ndarray:
    """[qd qd] = (qd1 qd2, qd1 qd3, ..., qd_{n-1} qd_n) (Khatib 1987 eq. (37)), length n(n-1)/2."""
    qd = np.asarray(qd, dtype=float)
    j, k = np.triu_indices(qd.size, 1)
    return qd[j] * qd[k]


def qd2(qd: np.ndarray) -> np.ndarray:
    """[qd^2] = (qd1^2, ..., qd_n^2) (Khatib 1987 eq. (37))."""
    qd = np.asarray(qd, dtype=float)
    return qd * qd


def velocity_term(Btilde: np.ndarray, Ctilde: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """b~(q, qd) = B~(q)[qd qd] + C~(q)[qd^2] [N m] (Khatib 1987 eq. (39))."""
    return Btilde @ qdqd(qd) + Ctilde @ qd2(qd)


@dataclass
class Coefficients:
    """One evaluation of the dynamic coefficients at (q, qd); SI units, base_link axes."""

    q: np.ndarray
    """Joint positions the coefficients were computed at [rad]."""
    qd: np.ndarray
    """Joint velocities the coefficients were computed at [rad/s] (not used by B~, C~)."""
    J: np.ndarray
    """Task Jacobian, m x n (rows: selected axes of the 6-D LWA frame Jacobian)."""
    A: np.ndarray
    """Joint-space kinetic energy matrix, n x n [kg m^2]."""
    Lambda: np.ndarray
    """Operational-space kinetic energy matrix, m x m (eq. 18 / 51); restricted to the
    well-conditioned subspace near a singularity (sec. VIII)."""
    Jbar: np.ndarray
    """Dynamically consistent inverse A^-1 J^T Lambda, n x m (eq. 52)."""
    B: np.ndarray
    """Joint-space Coriolis coefficients, n x n(n-1)/2 (eq. 36)."""
    C: np.ndarray
    """Joint-space centrifugal coefficients, n x n (eq. 36)."""
    Btilde: np.ndarray
    """B~ = B - J^T Lambda H1, n x n(n-1)/2 (eq. 40)."""
    Ctilde: np.ndarray
    """C~ = C - J^T Lambda H2, n x n (eq. 40)."""
    g: np.ndarray
    """Joint gravity torque [N m]."""
    s: float
    """Singularity measure s(q): smallest singular value of J (sec. VIII, eq. 70) [m/rad or -]."""
    singular: bool
    """s(q) <= s0: Lambda and Jbar hold only the well-conditioned subspace."""
    rank: int
    """Dimension of the subspace Lambda acts in (m away from singularities)."""
    U_singular: np.ndarray
    """m x (m - rank): the singular directions (left singular vectors of J), base_link axes."""
    V_singular: np.ndarray
    """n x (m - rank): the matching right singular vectors (joint-space directions)."""
    cond: float
    """Condition number of J (sigma_max / sigma_min) [-]."""


class DynamicsCoefficientsLaw:
    """The coefficient level: ``law(q, qd) -> Coefficients`` (Khatib 1987 eqs. (18), (36)-(40), (51)-(52)).

    robot: the robot data (``robot_models``); frame: control frame, ``tool0`` (the tool tip), ``ft_sensor``
    (the sensor / flange) or any model frame; axes: which of the 6 rows (vx vy vz wx wy wz) form the task
    (m = len(axes)); tool: the tool beyond the sensor (its inertia enters A, its tip is ``tool0``);
    s0: singular neighbourhood threshold on s(q) (eq. 70); armature: include rotor inertia J_m N^2 in A
    (a rigid, geared arm driven open loop) or not (link side: a joint-torque servo handles the rotors).
    """

    def __init__(self, robot: RobotModel, frame: str = "tool0", axes=(0, 1, 2, 3, 4, 5),
                 tool: ToolParams | None = ToolParams(), s0: float = 0.02, armature: bool = False):
        sensor = robot.ee_frame
        if tool is not None:
            model, self.sensor_id, tip_id = with_tool(robot, sensor, tool)
        else:
            model = robot.model.copy()
            self.sensor_id = model.getFrameId(sensor)
            tip_id = self.sensor_id
        model.armature = robot.drive.armature() if armature else np.zeros(model.nv)
        names = {"tool0": tip_id, "ft_sensor": self.sensor_id}
        if frame in names:
            self.frame_id = names[frame]
        elif model.existFrame(frame):
            self.frame_id = model.getFrameId(frame)
        else:
            raise ValueError(f"unknown control frame {frame!r} (tool0, ft_sensor or a frame of {robot.name})")
        axes = tuple(int(a) for a in axes)
        if not axes or len(set(axes)) != len(axes) or not all(0 <= a < 6 for a in axes):
            raise ValueError(f"axes must be distinct indices in 0..5, got {axes}")
        if not (np.isfinite(s0) and s0 >= 0.0):
            raise ValueError(f"s0 must be finite and >= 0, got {s0}")
        if len(axes) > model.nv:
            raise ValueError(f"task dimension {len(axes)} exceeds the {model.nv} joints")
        self.model, self.data = model, model.createData()
        self.frame, self.axes, self.s0 = frame, axes, float(s0)
        self.n, self.m = model.nv, len(axes)
        self.joint_names = [model.names[i] for i in range(1, model.njoints)]
        self.contact_locked = np.array([x in robot.contact_locked_joints for x in self.joint_names])
        """Per joint: the robot data asks for the locked-link torque compensator in contact."""
        self.pairs = pair_index(self.n)
        self._pairs_j = np.array([j for j, _ in self.pairs], dtype=int)
        self._pairs_k = np.array([k for _, k in self.pairs], dtype=int)
        self._rows = list(self.axes)
        self._lower = np.tril_indices(self.n, -1)

    # ------------------------------------------------------------------ pieces
    def _check(self, x, name: str) -> np.ndarray:
        a = np.asarray(x, dtype=float).reshape(-1)
        if a.size != self.n or not np.all(np.isfinite(a)):
            raise ValueError(f"{name} must be {self.n} finite values, got {x!r}")
        return a

    def jacobian(self, q) -> np.ndarray:
        """J(q): m x n task rows of the control frame's LWA Jacobian."""
        q = self._check(q, "q")
        J6 = pin.computeFrameJacobian(self.model, self.data, q, self.frame_id, LWA)
        return J6 if self.m == 6 else J6[self._rows]

    def quadratic_coefficients(self, q):
        """(B, C, H1, H2): b = B[qd qd] + C[qd^2] (eq. 36) and h = Jdot qd = H1[qd qd] + H2[qd^2] (eq. 38).

        b(q, qd) = C_pin(q, qd) qd with Pinocchio's Coriolis matrix linear in qd, so with
        Gamma_j = C_pin(q, e_j): b = sum_jk qd_j qd_k Gamma_j[:, k], hence C[:, j] = Gamma_j[:, j] and
        B[:, (j,k)] = Gamma_j[:, k] + Gamma_k[:, j].  Likewise Jdot(q, qd) = sum_j qd_j T_j with
        T_j = Jdot(q, e_j) (Pinocchio's frame Jacobian time variation) gives H1, H2."""
        q = self._check(q, "q")
        n, rows = self.n, self._rows
        G = np.empty((n, n, n))                  # G[j] = C_pin(q, e_j)
        T = np.empty((n, self.m, n))             # T[j] = Jdot(q, e_j), task rows
        e = np.zeros(n)
        for j in range(n):
            e[:] = 0.0
            e[j] = 1.0
            G[j] = pin.computeCoriolisMatrix(self.model, self.data, q, e)
            pin.computeJointJacobiansTimeVariation(self.model, self.data, q, e)
            pin.updateFramePlacements(self.model, self.data)
            T[j] = pin.getFrameJacobianTimeVariation(self.model, self.data, self.frame_id, LWA)[rows]
        d = np.arange(n)
        # C[:, j] = G_j[:, j];  B[:, (j,k)] = G_j[:, k] + G_k[:, j]   (and the same for H2, H1)
        C, H2 = G[d, :, d].T, T[d, :, d].T
        jj, kk = self._pairs_j, self._pairs_k
        B = (G[jj, :, kk] + G[kk, :, jj]).T if jj.size else np.zeros((n, 0))
        H1 = (T[jj, :, kk] + T[kk, :, jj]).T if jj.size else np.zeros((self.m, 0))
        return B, C, H1, H2

    # ------------------------------------------------------------------ the law
    def __call__(self, q, qd=None) -> Coefficients:
        """All coefficients at q [rad] (qd [rad/s] is only recorded)."""
        q = self._check(q, "q")
        qd = np.zeros(self.n) if qd is None else self._check(qd, "qd")
        model, data = self.model, self.data
        # A(q): joint-space kinetic energy matrix (CRBA fills the upper triangle)
        A = pin.crba(model, data, q).copy()
        A[self._lower] = A.T[self._lower]
        # A^-1 from Pinocchio (ABA-based), upper triangle mirrored
        Ainv = pin.computeMinverse(model, data, q).copy()
        Ainv[self._lower] = Ainv.T[self._lower]
        # g(q): gravity torque
        g = pin.computeGeneralizedGravity(model, data, q).copy()
        # J(q) at the control frame, task rows
        J = self.jacobian(q)
        # s(q) = sigma_min(J) (sec. VIII, eq. 70): the singular neighbourhood is s <= s0
        U, sig, Vt = np.linalg.svd(J)
        s = float(sig[-1])
        sig_full = sig
        keep = sig > self.s0
        rank = int(np.count_nonzero(keep))
        singular = rank < self.m
        if singular:
            # treat the arm as redundant in the well-conditioned subspace U_r (sec. VIII):
            # J_r = U_r^T J, Lambda_r = (J_r A^-1 J_r^T)^-1, Lambda = U_r Lambda_r U_r^T
            Ur = U[:, keep]
            Jr = Ur.T @ J
            Lr = np.linalg.inv(Jr @ Ainv @ Jr.T) if rank else np.zeros((0, 0))
            Lambda = Ur @ Lr @ Ur.T
        else:
            # Lambda(q) = (J A^-1 J^T)^-1 (eq. 18; eq. 51 for n > m)
            Lambda = np.linalg.inv(J @ Ainv @ J.T)
        Lambda = 0.5 * (Lambda + Lambda.T)
        # Jbar = A^-1 J^T Lambda: dynamically consistent inverse (eq. 52)
        Jbar = Ainv @ J.T @ Lambda
        # B, C (eq. 36) and H1, H2 (eq. 38)
        B, C, H1, H2 = self.quadratic_coefficients(q)
        # B~ = B - J^T Lambda H1, C~ = C - J^T Lambda H2 (eq. 40)
        JtL = J.T @ Lambda
        Btilde, Ctilde = B - JtL @ H1, C - JtL @ H2
        cond = float(sig_full[0] / sig_full[-1]) if sig_full[-1] > 0 else float("inf")
        return Coefficients(q=q, qd=qd, J=J, A=A, Lambda=Lambda, Jbar=Jbar, B=B, C=C, Btilde=Btilde,
                            Ctilde=Ctilde, g=g, s=s, singular=singular, rank=rank,
                            U_singular=U[:, ~keep].copy(), V_singular=Vt[:self.m][~keep].T.copy(), cond=cond)

    def b_joint(self, q, qd) -> np.ndarray:
        """Pinocchio's joint-space velocity term b(q, qd) = nle - g [N m] (for checks)."""
        q, qd = self._check(q, "q"), self._check(qd, "qd")
        return pin.nonLinearEffects(self.model, self.data, q, qd) - pin.computeGeneralizedGravity(
            self.model, self.data, q)

    def h(self, q, qd) -> np.ndarray:
        """h(q, qd) = Jdot qd (eq. 49) from Pinocchio, task rows."""
        q, qd = self._check(q, "q"), self._check(qd, "qd")
        pin.computeJointJacobiansTimeVariation(self.model, self.data, q, qd)
        pin.updateFramePlacements(self.model, self.data)
        return pin.getFrameJacobianTimeVariation(self.model, self.data, self.frame_id, LWA)[list(self.axes)] @ qd
