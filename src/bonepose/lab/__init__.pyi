from __future__ import annotations

from bonepose.lab.calibrate import calibrate_functional as calibrate_functional
from bonepose.lab.options import CalibrationOptions as CalibrationOptions
from bonepose.lab.options import OutputOptions as OutputOptions
from bonepose.lab.options import TrialInputs as TrialInputs
from bonepose.lab.options import TrialOptions as TrialOptions
from bonepose.lab.pipeline import OUTPUTS as OUTPUTS
from bonepose.lab.pipeline import calibrate_files as calibrate_files
from bonepose.lab.pipeline import reconstruct_files as reconstruct_files
from bonepose.lab.run import TrialRun as TrialRun
from bonepose.lab.run import run_trial as run_trial
from bonepose.lab.write import record_files as record_files

__all__ = [
    "OUTPUTS",
    "CalibrationOptions",
    "OutputOptions",
    "TrialInputs",
    "TrialOptions",
    "TrialRun",
    "calibrate_files",
    "calibrate_functional",
    "reconstruct_files",
    "record_files",
    "run_trial",
]
