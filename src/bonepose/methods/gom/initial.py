"""GOM's start and weights: SOM's pose with TA's joint projection, and ``W_i = I / e_i``.

:func:`start` fits every segment by SOM (the compiled QCP on complete
trials, the SVD elsewhere), projects each relative rotation onto its joint
(the paper's TA), fills what SOM cannot place from the nearest frame where
it could, and weights each marker by its segment's SOM residual
(:func:`weights_from_residuals`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from bonepose.methods.gom.options import RESIDUAL_FLOOR_M2, GomOptions
from bonepose.methods.som import segment_fits, segment_fits_compiled
from bonepose.model import Coordinates, Model, Poses

Array = NDArray[np.float64]

__all__ = ["weights_from_residuals", "som_fits", "start", "starts", "fill_unplaced"]


def weights_from_residuals(model: Model, e: Array, weighting: str, bounds: NDArray | None = None) -> Array:
    """Per-marker weights (N, M) from SOM residuals ``e`` (N, S) in m².

    ``bounds`` (T + 1,) splits the frames into T trials, each with its own
    ``trial_mean``; without it the frames are one trial. A segment whose
    residual is undefined (fewer than three markers) gets the smallest
    weight of the other segments; residuals are floored at
    :data:`~.options.RESIDUAL_FLOOR_M2`. Weights are scaled so the largest
    per frame is 1, which leaves the minimiser unchanged.
    """
    n = e.shape[0]
    seg = model.marker_segment
    if weighting == "equal":
        return np.ones((n, len(seg)))
    finite = np.isfinite(e)
    sizes = None  # the frames each row of ee stands for: one row per trial with trial_mean, else one per frame
    if weighting == "per_frame":
        ee = np.where(finite, e, np.nan)
    elif weighting == "trial_mean" and bounds is None:
        counts = finite.sum(axis=0)
        ee = np.where(counts > 0, np.where(finite, e, 0.0).sum(axis=0) / np.maximum(counts, 1), np.nan)[None]
        sizes = np.array([n])
    elif weighting == "trial_mean" and bounds is not None:
        starts_, sizes = np.asarray(bounds[:-1]), np.diff(bounds)
        counts = np.add.reduceat(finite.astype(np.int64), starts_, axis=0)
        sums = np.add.reduceat(np.where(finite, e, 0.0), starts_, axis=0)
        ee = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)
    else:
        raise ValueError(f"unknown GOM weighting {weighting!r}; expected trial_mean, per_frame or equal")
    any_finite = np.isfinite(ee).any(axis=1, keepdims=True)
    worst = np.max(np.where(np.isfinite(ee), ee, -np.inf), axis=1, keepdims=True)
    ee = np.where(np.isfinite(ee), ee, np.where(any_finite, worst, 1.0))
    w_seg = 1.0 / np.maximum(ee, RESIDUAL_FLOOR_M2)
    w_seg = w_seg / w_seg.max(axis=1, keepdims=True)
    return w_seg[:, seg] if sizes is None else np.repeat(w_seg[:, seg], sizes, axis=0)


def som_fits(model: Model, markers: Array, options: GomOptions) -> tuple[Poses, Array]:
    """SOM poses and residuals (N, S) m²: compiled (QCP) on complete trials where it can, else numpy's SVD."""
    fast = segment_fits_compiled(model, markers, options.backend) if options.backend != "numpy" else None
    return fast if fast is not None else segment_fits(model, markers)


def start(model: Model, markers: Array, options: GomOptions) -> tuple[Coordinates, Array, Array]:
    """One trial's start ``q0``, weights (N, M) and SOM residuals (N, S) m², for (N, M, 3) markers."""
    som, e = som_fits(model, markers, options)
    q0 = fill_unplaced(model, model.coordinates(som))
    w = weights_from_residuals(model, e, options.weighting)
    return q0, w, e


def fill_unplaced(model: Model, q0: Coordinates) -> Coordinates:
    """Fill, in place, the frames of a start where a segment could not be placed (NaN), and return it.

    A segment not placed in a frame (a gap, or fewer than three markers)
    starts from its relative rotation in the nearest frame where it was, or
    in the calibration posture (identity) if there is none; an unplaced root
    starts from the nearest placed root likewise.
    """
    if np.isfinite(q0.rotations).all() and np.isfinite(q0.root_position).all():
        return q0  # every segment placed in every frame
    n = q0.n_frames
    for i in range(model.n_segments):
        bad = ~np.all(np.isfinite(q0.rotations[:, i]), axis=(1, 2))
        if i == 0:
            bad |= ~np.all(np.isfinite(q0.root_position), axis=1)
        if not bad.any():
            continue
        good = np.flatnonzero(~bad)
        if good.size:
            k = np.clip(np.searchsorted(good, np.arange(n)), 0, good.size - 1)
            prev = good[np.maximum(k - 1, 0)]
            nearest = np.where(np.abs(good[k] - np.arange(n)) <= np.abs(prev - np.arange(n)), good[k], prev)
            q0.rotations[bad, i] = q0.rotations[nearest[bad], i]
            if i == 0:
                q0.root_position[bad] = q0.root_position[nearest[bad]]
        elif i > 0:
            q0.rotations[bad, i] = model.segments[i].joint.project(np.broadcast_to(np.eye(3), (int(bad.sum()), 3, 3)))
    return q0


def starts(model: Model, trials: list[Array], options: GomOptions) -> tuple[Coordinates, Array, Array]:
    """:func:`start` of each trial, concatenated over frames."""
    each = [start(model, m, options) for m in trials]
    q0 = Coordinates.concatenate([s[0] for s in each])
    return q0, np.concatenate([s[1] for s in each], axis=0), np.concatenate([s[2] for s in each], axis=0)
