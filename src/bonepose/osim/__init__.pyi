from __future__ import annotations

from bonepose.osim.kinematics import BodyPoses as BodyPoses
from bonepose.osim.kinematics import forward as forward
from bonepose.osim.kinematics import marker_positions as marker_positions
from bonepose.osim.model import OsimModel as OsimModel
from bonepose.osim.model import read_osim as read_osim

__all__ = ["BodyPoses", "OsimModel", "forward", "marker_positions", "read_osim"]
