from __future__ import annotations

from bonepose.methods.gom.initial import fill_unplaced as fill_unplaced
from bonepose.methods.gom.initial import som_fits as som_fits
from bonepose.methods.gom.initial import start as start
from bonepose.methods.gom.initial import starts as starts
from bonepose.methods.gom.initial import weights_from_residuals as weights_from_residuals
from bonepose.methods.gom.options import GomOptions as GomOptions
from bonepose.methods.gom.problem import Problem as Problem
from bonepose.methods.gom.reference import reconstruct_reference as reconstruct_reference
from bonepose.methods.gom.solver import kernel_available as kernel_available
from bonepose.methods.gom.solver import solve as solve
from bonepose.methods.gom.solver import solve_numpy as solve_numpy
from bonepose.methods.gom.trials import BLOCK_FRAMES as BLOCK_FRAMES
from bonepose.methods.gom.trials import reconstruct as reconstruct
from bonepose.methods.gom.trials import reconstruct_batch as reconstruct_batch
from bonepose.methods.gom.trials import reconstruct_chunked as reconstruct_chunked
from bonepose.methods.gom.trials import reconstruct_many as reconstruct_many
from bonepose.methods.gom.trials import reconstruct_parallel as reconstruct_parallel
from bonepose.methods.gom.trials import result as result

__all__ = [
    "BLOCK_FRAMES",
    "GomOptions",
    "Problem",
    "fill_unplaced",
    "kernel_available",
    "reconstruct",
    "reconstruct_batch",
    "reconstruct_chunked",
    "reconstruct_many",
    "reconstruct_parallel",
    "reconstruct_reference",
    "result",
    "solve",
    "solve_numpy",
    "som_fits",
    "start",
    "starts",
    "weights_from_residuals",
]
