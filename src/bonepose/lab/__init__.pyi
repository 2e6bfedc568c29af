from __future__ import annotations

from bonepose.lab.calibrate import calibrate_functional as calibrate_functional
from bonepose.lab.pipeline import OUTPUTS as OUTPUTS
from bonepose.lab.pipeline import TrialRun as TrialRun
from bonepose.lab.pipeline import calibrate_files as calibrate_files
from bonepose.lab.pipeline import reconstruct_files as reconstruct_files
from bonepose.lab.pipeline import record_files as record_files

__all__ = ["OUTPUTS", "TrialRun", "calibrate_files", "calibrate_functional", "reconstruct_files", "record_files"]
