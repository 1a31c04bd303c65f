"""Robot models for force_graph, built as Pinocchio models.

Shared by ``sim_plant`` (the simulated robot) and the dynamics-coefficient
node.  Every builder returns a :class:`RobotModel`: the Pinocchio model plus
the per-joint drive data (gear ratio, motor inertia, motor friction) that the
rigid-body model does not hold.

Builders
--------
- :func:`puma560` -- PUMA 560, standard DH, Armstrong/Khatib/Burdick 1986
  parameters as tabulated by Corke & Armstrong-Helouvry 1994.
- :func:`planar_2link`, :func:`planar_3link` -- planar arms for the
  redundancy and singularity experiments (Khatib 1987 sections VII-VIII).
- :func:`load_urdf` -- any robot from a URDF file.
"""
from force_graph.models.robot_model import RobotModel, DriveData
from force_graph.models.dh import DHLink, build_dh_model
from force_graph.models.puma560 import puma560, PUMA560_LINKS
from force_graph.models.planar import planar_2link, planar_3link
from force_graph.models.urdf import load_urdf

__all__ = [
    "RobotModel", "DriveData", "DHLink", "build_dh_model", "puma560",
    "PUMA560_LINKS", "planar_2link", "planar_3link", "load_urdf",
]
