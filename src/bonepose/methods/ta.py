"""TA and BA: SOM's joint rotations applied to the linked model.

- **TA (top-down):** the SOM pelvis pose, then each segment's SOM rotation
  relative to its parent, with the joint centres of the model. Joints cannot
  dislocate; errors accumulate towards the distal segments.
- **BA (bottom-up):** the same rotations, with positions built upwards from
  the SOM pose of the most distal segment of the first limb (the right shank
  in the paper's model); other limbs then hang top-down from that pelvis.

Relative rotations are projected onto what each joint admits (a no-op for
ball joints).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from bonepose.methods.base import Reconstruction
from bonepose.methods.som import segment_fits
from bonepose.model import Model, Poses

__all__ = ["reconstruct_ta", "reconstruct_ba", "first_leaf"]


def first_leaf(model: Model) -> int:
    """Index of the most distal segment of the first limb."""
    par = model.parent_index()
    i = 0
    while True:
        children = [j for j, pj in enumerate(par) if pj == i]
        if not children:
            return i
        i = children[0]


def _result(method: str, model: Model, markers: NDArray, poses: Poses, e: NDArray) -> Reconstruction:
    valid = np.all(np.isfinite(e), axis=1)
    fitted = model.markers(poses)
    cost = np.where(valid, np.nansum((fitted - markers) ** 2, axis=(1, 2)), np.nan)
    return Reconstruction.closed_form(method, poses, markers, valid, cost, {"som_residual": e})


def reconstruct_ta(model: Model, markers: NDArray[np.float64]) -> Reconstruction:
    """TA reconstruction of (N, M, 3) markers in ``model.marker_labels`` order."""
    som, e = segment_fits(model, markers)
    return _result("ta", model, markers, model.forward(model.coordinates(som)), e)


def reconstruct_ba(model: Model, markers: NDArray[np.float64]) -> Reconstruction:
    """BA reconstruction of (N, M, 3) markers in ``model.marker_labels`` order."""
    som, e = segment_fits(model, markers)
    q = model.coordinates(som)
    top = model.forward(q)
    par = model.parent_index()
    leaf = first_leaf(model)
    # walk from the leaf up: p_parent = p_child - R_parent c_child
    p = som.p[:, leaf]
    i = leaf
    while par[i] >= 0:
        j = par[i]
        p = p - np.einsum("nij,j->ni", top.R[:, j], model.segments[i].joint_centre)
        i = j
    q.root_position = p
    return _result("ba", model, markers, model.forward(q), e)
