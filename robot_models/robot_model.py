"""A Pinocchio model plus the drive data of each joint.

The rigid-body part (M, g, b, J, FK, ABA) is Pinocchio's; this module only
bundles it with the motor-side quantities a PUMA-style drive adds.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin


@dataclass
class DriveData:
    """Per-joint drive (motor + gearbox) data, all arrays of length nv.

    Motor-side quantities follow Corke & Armstrong-Helouvry 1994 (the
    Robotics Toolbox convention): friction is referred to the motor shaft.
    """

    gear_ratio: np.ndarray
    """N [-], motor angle / link angle. Sign kept as tabulated (a negative
    ratio means the motor turns the opposite way); only N^2 enters inertia."""
    motor_inertia: np.ndarray
    """J_m [kg m^2], rotor inertia at the motor shaft."""
    motor_viscous: np.ndarray
    """B [N m s/rad], viscous friction at the motor shaft."""
    coulomb_pos: np.ndarray
    """Tc+ [N m], Coulomb friction at the motor shaft for positive speed."""
    coulomb_neg: np.ndarray
    """Tc- [N m], Coulomb friction at the motor shaft for negative speed
    (a negative number, as tabulated)."""

    @classmethod
    def none(cls, nv: int) -> "DriveData":
        """Direct drive: unit gear ratio, no rotor inertia, no friction."""
        z = np.zeros(nv)
        return cls(np.ones(nv), z.copy(), z.copy(), z.copy(), z.copy())

    def armature(self) -> np.ndarray:
        """Reflected rotor inertia J_m N^2 [kg m^2] (Pinocchio ``armature``)."""
        return self.motor_inertia * self.gear_ratio ** 2


@dataclass
class RobotModel:
    """A robot: Pinocchio model, drive data and named frames.

    ``model.armature`` holds J_m N^2 when ``with_motor_inertia`` was asked of
    the builder, so ``pin.crba`` then returns the full joint-space inertia of
    the rigid (geared) robot.
    """

    name: str
    """Human-readable robot name."""
    model: pin.Model
    """Pinocchio model (gravity set to -9.81 m/s^2 along world z)."""
    drive: DriveData
    """Per-joint gear ratio, motor inertia and motor friction."""
    ee_frame: str
    """Name of the end-effector (last DH / flange) frame in ``model``."""
    q_home: np.ndarray = field(default=None)
    """A nominal, non-singular configuration [rad]."""
    contact_locked_joints: tuple = ()
    """Joints whose torque loop runs the locked-link (constrained) compensator while the tool is in
    contact (Pfeffer et al. 1989 eq. (23)); the others keep the free-link one."""

    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def nv(self) -> int:
        return self.model.nv

    def ee_frame_id(self) -> int:
        """Pinocchio frame index of ``ee_frame``."""
        return self.model.getFrameId(self.ee_frame)

    def with_armature(self, on: bool = True) -> "RobotModel":
        """Copy whose ``model.armature`` is J_m N^2 (on) or zero (off)."""
        m = self.model.copy()
        m.armature = self.drive.armature() if on else np.zeros(m.nv)
        return replace(self, model=m, q_home=None if self.q_home is None else self.q_home.copy())
