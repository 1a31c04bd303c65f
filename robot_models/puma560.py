"""PUMA 560 as a Pinocchio model.

Kinematic and inertial parameters: Armstrong, Khatib & Burdick 1986, "The
explicit dynamic model and inertial parameters of the PUMA 560 arm", as
tabulated in standard DH form by Corke & Armstrong-Helouvry 1994, "A search
for consensus among model parameters reported for the PUMA 560 robot" (the
set Peter Corke's Robotics Toolbox ships).  Motor inertia J_m, gear ratio G,
viscous B and Coulomb Tc friction (motor side) come from the same table.

Link 1 is tabulated with zero mass but Iyy = 0.35 kg m^2 (its inertia about
the vertical axis lumped); d1 = 0.67183 m places frame 0 on the floor.
"""
from __future__ import annotations

import numpy as np

from robot_models.dh import DHLink, build_dh_model
from robot_models.robot_model import DriveData, RobotModel

_D = np.deg2rad

PUMA560_LINKS = [
    DHLink(d=0.67183, a=0.0, alpha=np.pi / 2, mass=0.0, com=(0, 0, 0),
           inertia=(0.0, 0.35, 0.0, 0, 0, 0), qlim=(_D(-160), _D(160))),
    DHLink(d=0.0, a=0.4318, alpha=0.0, mass=17.4, com=(-0.3638, 0.006, 0.2275),
           inertia=(0.13, 0.524, 0.539, 0, 0, 0), qlim=(_D(-45), _D(225))),
    DHLink(d=0.15005, a=0.0203, alpha=-np.pi / 2, mass=4.8,
           com=(-0.0203, -0.0141, 0.070),
           inertia=(0.066, 0.086, 0.0125, 0, 0, 0), qlim=(_D(-225), _D(45))),
    DHLink(d=0.4318, a=0.0, alpha=np.pi / 2, mass=0.82, com=(0, 0.019, 0),
           inertia=(1.8e-3, 1.3e-3, 1.8e-3, 0, 0, 0), qlim=(_D(-110), _D(170))),
    DHLink(d=0.0, a=0.0, alpha=-np.pi / 2, mass=0.34, com=(0, 0, 0),
           inertia=(0.3e-3, 0.4e-3, 0.3e-3, 0, 0, 0), qlim=(_D(-100), _D(100))),
    DHLink(d=0.0, a=0.0, alpha=0.0, mass=0.09, com=(0, 0, 0.032),
           inertia=(0.15e-3, 0.15e-3, 0.04e-3, 0, 0, 0), qlim=(_D(-266), _D(266))),
]
"""Standard-DH links of the PUMA 560 (Corke & Armstrong-Helouvry 1994)."""

PUMA560_DRIVE = DriveData(
    gear_ratio=np.array([-62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686]),
    motor_inertia=np.array([200e-6, 200e-6, 200e-6, 33e-6, 33e-6, 33e-6]),
    motor_viscous=np.array([1.48e-3, 0.817e-3, 1.38e-3, 71.2e-6, 82.6e-6, 36.7e-6]),
    coulomb_pos=np.array([0.395, 0.126, 0.132, 11.2e-3, 9.26e-3, 3.96e-3]),
    coulomb_neg=np.array([-0.435, -0.071, -0.105, -16.9e-3, -14.5e-3, -10.5e-3]),
)
"""Motor-side drive data of the PUMA 560 (Corke & Armstrong-Helouvry 1994)."""

#: Nominal configuration ("qn" in Corke's toolbox): arm stretched forward,
#: elbow up, wrist bent 45 deg -- away from the three PUMA singularities.
PUMA560_QN = np.array([0.0, np.pi / 4, -np.pi, 0.0, np.pi / 4, 0.0])
#: Joint names of the model (``build_dh_model``: DH joints 1..6), in amplifier order.
PUMA560_JOINTS = tuple(f"joint{i}" for i in range(1, len(PUMA560_LINKS) + 1))
#: Start posture of the force-control graph [rad]: qn with the wrist bent the other way, so the
#: tool (tool0 z) points straight down at the contact plane.
PUMA560_Q_TOOL_DOWN = np.array([0.0, np.pi / 4, -np.pi, 0.0, -np.pi / 4, 0.0])
#: Joints a tool-tip contact locks: wrist joints 4 and 5, whose axes cross the tool, so their link
#: turns only by moving the tip sideways.  While the tip sticks (friction below its sliding speed,
#: mu F_n / v_eps = 150 N s/m at 10 N) that adds ~(0.16 m)^2 x 150 = 3.8 N m s/rad of link damping
#: to a link of 1e-4..3e-3 kg m^2 and 0.3 N m s/rad: the free-link design is unstable on eq (19)
#: from 3 x its link damping on; the locked-link design (eq 21) is stable on the whole range.  Joint 6
#: turns about the tool axis; joints 1-3 move the arm (a slide).  opspace_controller sets their
#: JointTorqueCommand.constrained flags in contact when ``constrained_in_contact`` (issue 31).
PUMA560_CONTACT_LOCKED = ("joint4", "joint5")


def puma560(with_motor_inertia: bool = True) -> RobotModel:
    """The PUMA 560 (6 revolute joints) as a :class:`RobotModel`.

    with_motor_inertia: put J_m G^2 into ``model.armature`` so that
    ``pin.crba`` equals the toolbox's ``inertia()`` (which always includes
    it).  A flexible-joint simulation sets this False and models the rotors
    as separate bodies.  End-effector frame ``ee`` is DH frame 6 (flange).
    """
    model = build_dh_model(PUMA560_LINKS, name="puma560", ee_frame="ee")
    drive = DriveData(**{k: v.copy() for k, v in vars(PUMA560_DRIVE).items()})
    if with_motor_inertia:
        model.armature = drive.armature()
    return RobotModel("puma560", model, drive, "ee", PUMA560_QN.copy(), PUMA560_CONTACT_LOCKED)
