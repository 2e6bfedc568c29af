from __future__ import annotations

from bonepose.osim.ik import IKResult as IKResult
from bonepose.osim.ik import IKTasks as IKTasks
from bonepose.osim.ik import solve_ik as solve_ik
from bonepose.osim.kinematics import BodyPoses as BodyPoses
from bonepose.osim.kinematics import forward as forward
from bonepose.osim.kinematics import marker_positions as marker_positions
from bonepose.osim.model import OsimModel as OsimModel
from bonepose.osim.model import read_osim as read_osim
from bonepose.osim.setup import IKSetup as IKSetup
from bonepose.osim.setup import read_ik_setup as read_ik_setup

__all__ = [
    "BodyPoses",
    "IKResult",
    "IKSetup",
    "IKTasks",
    "OsimModel",
    "forward",
    "marker_positions",
    "read_ik_setup",
    "read_osim",
    "solve_ik",
]
