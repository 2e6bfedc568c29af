from __future__ import annotations

from bonepose.cgm1.gom import cgm1_model as cgm1_model
from bonepose.cgm1.gom import reconstruct_cgm1_gom as reconstruct_cgm1_gom
from bonepose.cgm1.model import Subject as Subject
from bonepose.cgm1.model import calibrate_cgm1 as calibrate_cgm1
from bonepose.cgm1.model import cgm1_angles as cgm1_angles
from bonepose.cgm1.model import cgm1_segments as cgm1_segments
from bonepose.cgm1.pipeline import cgm1_files as cgm1_files

__all__ = [
    "Subject",
    "calibrate_cgm1",
    "cgm1_angles",
    "cgm1_files",
    "cgm1_model",
    "cgm1_segments",
    "reconstruct_cgm1_gom",
]
