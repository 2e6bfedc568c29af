from __future__ import annotations

from bonepose.io.c3d import read_c3d as read_c3d
from bonepose.io.c3d import write_c3d as write_c3d
from bonepose.io.inputs import check_input_file as check_input_file
from bonepose.io.inputs import read_trial as read_trial
from bonepose.io.markermap import MarkerMap as MarkerMap
from bonepose.io.markermap import load_markermap as load_markermap
from bonepose.io.mot import read_mot as read_mot
from bonepose.io.mot import write_mot as write_mot
from bonepose.io.poses import read_poses as read_poses
from bonepose.io.poses import write_poses as write_poses
from bonepose.io.tables import read_table as read_table
from bonepose.io.tables import write_csv as write_csv
from bonepose.io.trc import read_trc as read_trc
from bonepose.io.trc import write_trc as write_trc
from bonepose.io.trial import MarkerTrial as MarkerTrial
from bonepose.io.vsk import read_vsk as read_vsk

__all__ = [
    "MarkerMap",
    "MarkerTrial",
    "check_input_file",
    "load_markermap",
    "read_c3d",
    "read_mot",
    "read_poses",
    "read_table",
    "read_trc",
    "read_trial",
    "read_vsk",
    "write_c3d",
    "write_csv",
    "write_mot",
    "write_poses",
    "write_trc",
]
