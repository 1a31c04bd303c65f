"""Robot data for force_graph: the one place for kinematics, inertias, drives and sensor gains.

Read by ``sim_plant`` (the simulated robot, which adds its own perturbations on top), the
torque servo's design, the dynamics-coefficient node and the controllers -- a controller reads
this package, never the simulator.  Every builder returns a :class:`RobotModel`: the Pinocchio model plus
the per-joint drive data (gear ratio, motor inertia, motor friction) that the
rigid-body model does not hold.

Builders
--------
- :func:`puma560` -- PUMA 560, standard DH, Armstrong/Khatib/Burdick 1986
  parameters as tabulated by Corke & Armstrong-Helouvry 1994.
- :func:`planar_2link`, :func:`planar_3link` -- planar arms for the
  redundancy and singularity experiments (Khatib 1987 sections VII-VIII).
- :func:`load_urdf` -- any robot from a URDF file.
- ``drives`` -- :class:`JointDrive` per joint (motor, amplifier, shaft, gear; Pfeffer Table II).
- ``sensors`` -- :class:`TorqueSensorParams` (joint torque sensor, Table II) and
  :func:`sized_torque_sensors` (one per joint, sized to its drive's peak torque).
- ``tool`` -- :class:`ToolParams` (m_e, l_e of Volpe & Khosla) and :func:`with_tool`.
- ``wrist_frames`` -- ``ft_sensor`` / ``tool0`` poses.
"""
from robot_models.robot_model import RobotModel, DriveData
from robot_models.dh import DHLink, build_dh_model
from robot_models.puma560 import (puma560, PUMA560_CONTACT_LOCKED, PUMA560_JOINTS, PUMA560_LINKS, PUMA560_QN,
                                  PUMA560_Q_TOOL_DOWN)
from robot_models.planar import planar_2link, planar_3link
from robot_models.urdf import load_urdf
from robot_models.drives import JointDrive, pfeffer_joint3, puma560_drives
from robot_models.sensors import FULL_SCALE_OF_PEAK, TorqueSensorParams, peak_torque, sized_torque_sensors
from robot_models.tool import ToolParams, with_tool

__all__ = [
    "RobotModel", "DriveData", "DHLink", "build_dh_model", "puma560",
    "PUMA560_CONTACT_LOCKED", "PUMA560_JOINTS", "PUMA560_LINKS", "PUMA560_QN", "PUMA560_Q_TOOL_DOWN",
    "planar_2link", "planar_3link", "load_urdf", "JointDrive",
    "pfeffer_joint3", "puma560_drives", "TorqueSensorParams", "FULL_SCALE_OF_PEAK", "peak_torque",
    "sized_torque_sensors", "ToolParams", "with_tool",
]
