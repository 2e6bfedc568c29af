from __future__ import annotations

from bonepose.calibration.functional import functional_centres as functional_centres
from bonepose.calibration.functional import sara as sara
from bonepose.calibration.functional import score as score
from bonepose.calibration.hip_centre import HipCentre as HipCentre
from bonepose.calibration.static import JointAxis as JointAxis
from bonepose.calibration.static import calibrate as calibrate
from bonepose.calibration.static import recalibrate as recalibrate
from bonepose.calibration.static import static_positions as static_positions

__all__ = [
    "HipCentre",
    "JointAxis",
    "calibrate",
    "functional_centres",
    "recalibrate",
    "sara",
    "score",
    "static_positions",
]
