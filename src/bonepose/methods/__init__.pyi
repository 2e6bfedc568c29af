from __future__ import annotations

from bonepose.methods.base import Reconstruction as Reconstruction
from bonepose.methods.checks import check_clusters as check_clusters
from bonepose.methods.checks import undetermined_segments as undetermined_segments
from bonepose.methods.registry import REGISTRY as REGISTRY
from bonepose.methods.registry import MethodSpec as MethodSpec
from bonepose.methods.registry import method_names as method_names
from bonepose.methods.registry import paper_methods as paper_methods
from bonepose.methods.registry import peer_names as peer_names
from bonepose.methods.registry import spec as spec
from bonepose.methods.run import reconstruct as reconstruct
from bonepose.methods.run import reconstruct_trials as reconstruct_trials

from . import gom as gom

__all__ = [
    "MethodSpec",
    "REGISTRY",
    "Reconstruction",
    "check_clusters",
    "gom",
    "method_names",
    "paper_methods",
    "peer_names",
    "reconstruct",
    "reconstruct_trials",
    "spec",
    "undetermined_segments",
]
