"""Safe hold of the arm when its torque commander is gone (force_graph issue 17, item 2).

Pure (numpy / Pinocchio in, numbers out; no DDS).  When the command watchdog trips and the joint
states are fresh, torque_servo blends from the last good command to

    gamma_hold = g(q) - D q_dot                                        [N m]

(link side, per joint): g(q) the gravity torque of the robot data (``robot_models.puma560`` plus
the tool, the model the servo is designed on -- never the simulator's), D = diag(d_j) a joint
damping [N m s/rad].  With a gravity model that matches the arm, the arm stays where it was and
any motion decays; a gravity-model error e_g [N m] leaves a drift of at most e_g / d_j [rad/s].

This is the torque every term of Khatib 1987 eq (47) reduces to when the operational-space force
and the task velocities are zero: Gamma = g(q) + (damping), i.e. a "hold" with no position
stiffness, so the hold never pulls the arm towards a remembered set point through an obstacle.

Default damping: d_j = rate x M_jj(q_home) [1/s x kg m^2 = N m s/rad], M the robot data's mass
matrix with the rotors (armature N^2 J_m) at q_home: the inertia a joint and its motor move with
the others locked, so each joint alone slows with a time constant of about 1 / rate.  (Without the
rotors the wrist's M_jj is ~0.002 kg m^2 and its damping would be nil against the servo's torque
error: the wrist drifted 0.06 rad in 1 s of hold on the graph.)
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from robot_models import PUMA560_QN, ToolParams, puma560, with_tool
from torque_servo.servo_law import validate_vector

HOLD_DAMPING_RATE = 20.0
"""Default 1 / (time constant) of the hold's damping [1/s]: d_j = HOLD_DAMPING_RATE * M_jj(q_home).
20 1/s (50 ms) is slow against the torque loop (tens of Hz) and fast against a falling arm."""


def puma560_hold_model(tool: bool = True) -> pin.Model:
    """Pinocchio model of the PUMA 560 (robot data, link side, no rotor inertia), with the tool's
    inertia (``robot_models.ToolParams``, Volpe & Khosla 1993 m_e, l_e) if ``tool``."""
    robot = puma560(with_motor_inertia=False)
    return with_tool(robot, robot.ee_frame, ToolParams())[0] if tool else robot.model


def default_damping(model: pin.Model, q=None, rate: float = HOLD_DAMPING_RATE) -> np.ndarray:
    """d_j = rate * M_jj(q) [N m s/rad] (q: the PUMA's q_home by default; M includes the model's
    armature, pin.crba adds it to the diagonal)."""
    if not (np.isfinite(rate) and rate >= 0):
        raise ValueError(f"hold damping rate must be finite and >= 0 [1/s], got {rate!r}")
    q = PUMA560_QN if q is None else validate_vector(q, model.nq, "q")
    m = pin.crba(model, model.createData(), np.asarray(q, dtype=float))
    return rate * np.diag(m).copy()


class GravityHold:
    """gamma_hold(q, q_dot) = g(q) - D q_dot [N m] for a Pinocchio model (one joint per DOF)."""

    def __init__(self, model: pin.Model, damping) -> None:
        if model.nq != model.nv:
            raise ValueError(f"GravityHold needs nq == nv, got {model.nq} and {model.nv}")
        self.model, self._data, self.n = model, model.createData(), model.nv
        d = validate_vector(damping, self.n, "damping")
        if np.any(d < 0):
            raise ValueError(f"damping [N m s/rad] must be >= 0, got {d.tolist()}")
        self.damping = d
        """d_j [N m s/rad] per joint."""

    @classmethod
    def puma560(cls, tool: bool = True, damping=None, rate: float = HOLD_DAMPING_RATE) -> "GravityHold":
        """The PUMA's hold; ``damping`` None (or empty): ``default_damping`` at ``rate``."""
        model = puma560_hold_model(tool)
        if damping is None or len(damping) == 0:
            rotors = puma560(with_motor_inertia=True)
            damping = default_damping(with_tool(rotors, rotors.ee_frame, ToolParams())[0] if tool else rotors.model,
                                      rate=rate)
        return cls(model, damping)

    def gravity(self, q) -> np.ndarray:
        """g(q) [N m]: the joint torques that hold the arm still at q (pin.computeGeneralizedGravity)."""
        q = validate_vector(q, self.n, "q")
        return pin.computeGeneralizedGravity(self.model, self._data, q).copy()

    def __call__(self, q, qd) -> np.ndarray:
        """gamma_hold = g(q) - D q_dot [N m]; q [rad], q_dot [rad/s] link side."""
        qd = validate_vector(qd, self.n, "q_dot")
        return self.gravity(q) - self.damping * qd
