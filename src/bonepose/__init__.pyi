from __future__ import annotations

from bonepose.angles import joint_angles as joint_angles
from bonepose.calibration.static import calibrate as calibrate
from bonepose.exceptions import InputError as InputError
from bonepose.io.c3d import read_c3d as read_c3d
from bonepose.io.inputs import read_trial as read_trial
from bonepose.io.markermap import load_markermap as load_markermap
from bonepose.io.trc import read_trc as read_trc
from bonepose.lab.pipeline import reconstruct_files as reconstruct_files
from bonepose.methods.gom.options import GomOptions as GomOptions
from bonepose.methods.registry import REGISTRY as REGISTRY
from bonepose.methods.run import reconstruct as reconstruct
from bonepose.methods.run import reconstruct_trials as reconstruct_trials
from bonepose.model import Coordinates as Coordinates
from bonepose.model import Model as Model
from bonepose.model import Poses as Poses

__version__: str

__all__ = [
    "__version__",
    "Coordinates",
    "GomOptions",
    "InputError",
    "Model",
    "Poses",
    "REGISTRY",
    "calibrate",
    "joint_angles",
    "load_markermap",
    "read_c3d",
    "read_trc",
    "read_trial",
    "reconstruct",
    "reconstruct_files",
    "reconstruct_trials",
]
