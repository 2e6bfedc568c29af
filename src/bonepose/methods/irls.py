"""``gom_irls``: GOM with robust weights, the paper's "better weighting".

:func:`reconstruct_irls` re-estimates per-marker weights from GOM's own
residuals by iteratively reweighted least squares: a trial-level inverse
variance per marker (the median of its squared residual over the trial, a
robust scale, floored at 1 mm), times a per-frame Cauchy factor
``1 / (1 + (r / (c s))²)`` with ``c = 2.385`` (95% efficiency at the
normal). Each round restarts GOM from the previous solution; a trial stops
when no weight (scaled to a largest of 1 per frame) changes by more than
1e-3. A trial whose weights have not settled after ``rounds`` rounds (200
by default; over 400 simulated trials at 20 seeds the most needed was 126,
the median 17) has every frame flagged as not converged, and
``extra["irls_settled"]`` says so.

Why the floor is 1 mm, about an optical system's own marker noise: the
reweighting feeds on itself. A marker with a small residual gets a large
weight, so the next solve fits it more closely still, and its scale shrinks
again. With a floor of 1e-6 m one marker's weight reached 1e8 times
another's, cond(JᵀWJ) about 1e11, and over those 400 trials 2,486 frames
stopped at GOM's iteration cap. A marker is not known better than the
noise, so it earns no weight for it.

It returns a :class:`~bonepose.methods.base.Reconstruction` of the model it
was given, so every measure applies unchanged.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from bonepose.methods import gom
from bonepose.methods.base import Reconstruction
from bonepose.model import Model
from bonepose.so3 import finite_points

Array = NDArray[np.float64]

__all__ = ["reconstruct_irls", "irls_many", "irls_weights", "CAUCHY_C", "SCALE_FLOOR_M", "ROUNDS"]

#: The Cauchy tuning constant for 95% asymptotic efficiency at the normal.
CAUCHY_C = 2.385
#: Floor of a marker's robust residual scale (m): about an optical system's marker noise (see the module).
SCALE_FLOOR_M = 1e-3
#: Most IRLS rounds before a trial whose weights still move is flagged.
ROUNDS = 200


def reconstruct_irls(
    model: Model, markers: Array, options: gom.GomOptions = gom.GomOptions(), rounds: int = ROUNDS
) -> Reconstruction:
    """GOM with per-marker weights re-estimated by robust IRLS from its residuals (see the module)."""
    return irls_many(model, [markers], options, rounds)[0]


def irls_weights(r: Array, present: NDArray) -> Array:
    """Robust IRLS weights (N, M) from one trial's residual norms r (N, M) in m."""
    r2 = r * r
    s2 = (
        np.median(r2, axis=0) if present.all() else np.nanmedian(np.where(present, r2, np.nan), axis=0)
    )  # (M,) robust per-marker variance
    s2 = np.where(np.isfinite(s2), np.maximum(s2, SCALE_FLOOR_M**2), np.nanmax(s2))
    u = np.where(present, r, 0.0) / (CAUCHY_C * np.sqrt(s2))
    w = (1.0 / s2)[None, :] / (1.0 + u * u)
    return w / w.max(axis=1, keepdims=True)


def irls_many(
    model: Model, trials: list[Array], options: gom.GomOptions = gom.GomOptions(), rounds: int = ROUNDS
) -> list[Reconstruction]:
    """:func:`reconstruct_irls` on several trials, every round one batched solve over the trials still moving.

    A trial stops when none of its weights changes by more than 1e-3, so
    each trial's result is the one it would get alone. A trial still moving
    after ``rounds`` rounds has every frame's ``converged`` set to False.
    """
    first, markers, bounds = gom.reconstruct_batch(model, trials, options)
    present = finite_points(markers)
    y = np.where(present[..., None], markers, 0.0)
    q = model.coordinates(first.poses, project=False)
    w = first.extra["weights"].copy()
    iters = first.iterations.copy()
    conv = first.converged.copy()
    cost = first.cost.copy()
    moving = np.ones(len(trials), dtype=bool)
    problem = gom.Problem(model)
    n_rounds = np.zeros(len(trials), dtype=np.int64)
    for _ in range(rounds):
        if not moving.any():
            break
        x = model.markers(model.forward(q))
        r = np.where(present, np.linalg.norm(x - y, axis=-1), 0.0)
        idx = []
        for k in np.flatnonzero(moving):
            a, b = bounds[k], bounds[k + 1]
            w_new = irls_weights(r[a:b], present[a:b])
            change = np.max(np.abs(w_new - w[a:b]))  # weights are scaled to a largest of 1 per frame
            w[a:b] = w_new
            n_rounds[k] += 1
            if change < 1e-3:
                moving[k] = False
            idx.append(np.arange(a, b))
        rows = np.concatenate(idx)
        qs, info = gom.solve(problem, markers[rows], q.take(rows), w[rows], options)
        q.root_position[rows], q.rotations[rows] = qs.root_position, qs.rotations
        iters[rows] += info["iterations"]
        conv[rows] = info["converged"]
        cost[rows] = info["cost"]
    for k in np.flatnonzero(moving):  # weights not settled: no frame of the trial is claimed converged
        conv[bounds[k] : bounds[k + 1]] = False
    poses = model.forward(q)
    whole = replace(
        first,
        method="gom_irls",
        poses=poses,
        valid=np.all(np.isfinite(poses.p), axis=(1, 2)),
        converged=conv,
        iterations=iters,
        cost=cost,
        extra={**first.extra, "irls_weights": w},
    )
    out = []
    for i in range(len(trials)):
        rec = whole.frames(slice(int(bounds[i]), int(bounds[i + 1])))
        rec.extra["irls_rounds"] = np.array([n_rounds[i]])
        rec.extra["irls_settled"] = np.array([not moving[i]])
        out.append(rec)
    return out
