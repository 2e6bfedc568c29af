"""DM, the direct method: a segment frame from three markers.

The technical frame has its origin at the cluster's first marker, X towards
the second, and Y in the plane of the first three (Apkarian et al. 1989;
Kadaba et al. 1990). The constant technical-to-anatomical transform comes
from the calibrated cluster (P*), so DM needs no extra calibration. Skin
artefact enters the frame unfiltered.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from bonepose.methods.base import Reconstruction, cluster_markers
from bonepose.model import Model, Poses
from bonepose.so3 import frame_from_axes

__all__ = ["reconstruct", "technical_frame"]


def technical_frame(m1: NDArray, m2: NDArray, m3: NDArray) -> tuple[NDArray, NDArray]:
    """(…, 3, 3) frame and (…, 3) origin from three marker positions (…, 3)."""
    return frame_from_axes(m2 - m1, m3 - m1, "xy"), m1


def reconstruct(model: Model, markers: NDArray[np.float64]) -> Reconstruction:
    """DM reconstruction of (N, M, 3) markers in ``model.marker_labels`` order."""
    clusters = cluster_markers(model, markers)
    n = markers.shape[0]
    S = model.n_segments
    R = np.full((n, S, 3, 3), np.nan)
    p = np.full((n, S, 3), np.nan)
    for i, (seg, y) in enumerate(zip(model.segments, clusters, strict=True)):
        if len(seg.markers) < 3:
            raise ValueError(f"DM: segment {seg.name!r} has {len(seg.markers)} cluster markers; DM needs 3")
        Rl, ol = technical_frame(*seg.marker_local[:3])
        Rw, ow = technical_frame(y[:, 0], y[:, 1], y[:, 2])
        R[:, i] = Rw @ Rl.T
        p[:, i] = ow - np.einsum("nij,j->ni", R[:, i], ol)
    valid = np.all(np.isfinite(p), axis=(1, 2)) & np.all(np.isfinite(R), axis=(1, 2, 3))
    poses = Poses(R=R, p=p, segments=model.names)
    fitted = model.markers(poses)
    sq = np.nansum((fitted - markers) ** 2, axis=-1)
    cost = np.where(valid, sq.sum(axis=1), np.nan)
    return Reconstruction.closed_form("dm", poses, markers, valid, cost)
