"""Beyond the paper: three variants of GOM that its discussion and later work ask for.

- :func:`reconstruct_irls` (``gom_irls``): the paper's "better weighting".
  Per-marker weights are re-estimated from GOM's own residuals by
  iteratively reweighted least squares: a trial-level inverse variance per
  marker (the median of its squared residual over the trial, a robust
  scale), times a per-frame Cauchy factor ``1 / (1 + (r / (c s))²)`` with
  ``c = 2.385`` (95% efficiency at the normal). Each round restarts GOM
  from the previous solution; it stops when no weight (scaled to a
  largest of 1 per frame) changes by more than 1e-3, or after 10 rounds.
- :func:`reconstruct_hinge` (``gom_hinge``): the paper's "more anatomical
  joint models": GOM with each knee a hinge about the thigh's ISB Z
  (flexion) axis, the frames aligned at zero flexion. Where the true knee
  is a ball, this model is wrong by construction, and the comparison shows
  what a wrong joint model costs.
- :func:`reconstruct_smoothed` (``gom_ks``): GOM followed by a whole-trial
  smoother of the generalised coordinates, a Whittaker–Henderson
  (discrete smoothing-spline) penalty on second differences. In the state
  space view it is the Rauch–Tung–Striebel smoother of an integrated
  random walk; solved directly, it is one banded (pentadiagonal) system per
  coordinate, O(frames). Each coordinate's measurement weight is the
  inverse of GOM's variance for it (the diagonal of ``s² H⁻¹`` with ``H``
  the Gauss–Newton normal matrix at the solution and ``s²`` the residual
  variance), and the penalty λ is the largest that keeps the weighted
  misfit within the number of frames (Morozov's discrepancy principle):
  the smoother moves each coordinate by about its own standard deviation
  at most. A documented rule that never sees the truth. (Generalised
  cross-validation was tried first: it picks no smoothing under the
  sinusoid, whose error is as smooth as the motion, and is undefined on
  noise-free data.)

All three return a :class:`~bonepose.methods.base.Reconstruction` of the
model they were given (``gom_hinge`` of the same segments), so every
measure applies unchanged.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..model import Coordinates, HingeJoint, Model, Poses
from . import gom
from .base import Reconstruction

Array = NDArray[np.float64]

__all__ = ["reconstruct_irls", "reconstruct_hinge", "reconstruct_smoothed", "hinge_model", "whittaker", "discrepancy_lambda"]

#: The Cauchy tuning constant for 95% asymptotic efficiency at the normal.
CAUCHY_C = 2.385
#: Floor of a marker's robust residual scale (m), so a perfect marker gets a finite weight.
SCALE_FLOOR_M = 1e-6


def reconstruct_irls(model: Model, markers: Array, options: gom.GomOptions = gom.GomOptions(), rounds: int = 10) -> Reconstruction:
    """GOM with per-marker weights re-estimated by robust IRLS from its residuals (see the module)."""
    return irls_many(model, [markers], options, rounds)[0]


def _irls_weights(r: Array, present: NDArray) -> Array:
    """Robust IRLS weights (N, M) from one trial's residual norms r (N, M) in m."""
    r2 = r * r
    s2 = np.median(r2, axis=0) if present.all() else np.nanmedian(np.where(present, r2, np.nan), axis=0)  # (M,) robust per-marker variance
    s2 = np.where(np.isfinite(s2), np.maximum(s2, SCALE_FLOOR_M**2), np.nanmax(s2))
    u = np.where(present, r, 0.0) / (CAUCHY_C * np.sqrt(s2))
    w = (1.0 / s2)[None, :] / (1.0 + u * u)
    return w / w.max(axis=1, keepdims=True)


def irls_many(model: Model, trials: list[Array], options: gom.GomOptions = gom.GomOptions(), rounds: int = 10) -> list[Reconstruction]:
    """:func:`reconstruct_irls` on several trials, every round one batched solve over the trials still moving.

    A trial stops when none of its weights changes by more than 1e-3, so
    each trial's result is the one it would get alone.
    """
    first = gom.reconstruct_many(model, trials, options)
    bounds = np.cumsum([0] + [len(m) for m in trials])
    markers = np.concatenate(trials, axis=0)
    present = np.all(np.isfinite(markers), axis=-1)
    y = np.where(present[..., None], markers, 0.0)
    poses = _concat_poses([r.poses for r in first])
    q = model.coordinates(poses, project=False)
    w = np.concatenate([r.extra["weights"] for r in first], axis=0)
    iters = np.concatenate([r.iterations for r in first])
    conv = np.concatenate([r.converged for r in first])
    cost = np.concatenate([r.cost for r in first])
    moving = np.ones(len(trials), dtype=bool)
    n_rounds = np.zeros(len(trials), dtype=np.int64)
    for _ in range(rounds):
        if not moving.any():
            break
        x = model.markers(model.forward(q))
        r = np.where(present, np.linalg.norm(x - y, axis=-1), 0.0)
        idx = []
        for k in np.flatnonzero(moving):
            a, b = bounds[k], bounds[k + 1]
            w_new = _irls_weights(r[a:b], present[a:b])
            change = np.max(np.abs(w_new - w[a:b]))  # weights are scaled to a largest of 1 per frame
            w[a:b] = w_new
            n_rounds[k] += 1
            if change < 1e-3:
                moving[k] = False
            idx.append(np.arange(a, b))
        rows = np.concatenate(idx)
        qs, info = gom.solve(model, markers[rows], gom._subset(q, rows), w[rows], options)
        q.root_position[rows], q.rotations[rows] = qs.root_position, qs.rotations
        iters[rows] += info["iterations"]
        conv[rows] = info["converged"]
        cost[rows] = info["cost"]
    out = []
    poses = model.forward(q)
    for k, rec in enumerate(first):
        sl = slice(int(bounds[k]), int(bounds[k + 1]))
        p = Poses(R=poses.R[sl], p=poses.p[sl], segments=poses.segments)
        out.append(
            Reconstruction(
                method="gom_irls",
                poses=p,
                valid=np.all(np.isfinite(p.p), axis=(1, 2)),
                converged=conv[sl],
                iterations=iters[sl],
                cost=cost[sl],
                initial_cost=rec.initial_cost,
                markers_used=rec.markers_used,
                extra={"som_residual": rec.extra["som_residual"], "weights": rec.extra["weights"], "irls_weights": w[sl], "irls_rounds": np.array([n_rounds[k]])},
            )
        )
    return out


def _concat_poses(poses: list[Poses]) -> Poses:
    return Poses(R=np.concatenate([p.R for p in poses]), p=np.concatenate([p.p for p in poses]), segments=poses[0].segments)


def hinge_model(model: Model) -> Model:
    """The model with every knee (a shank's joint) a hinge about the thigh's ISB Z axis."""
    out = model
    for s in model.segments:
        if s.name.startswith("shank"):
            out = out.with_joint(s.name, HingeJoint(axis=(0.0, 0.0, 1.0)))
    return out


def reconstruct_hinge(model: Model, markers: Array, options: gom.GomOptions = gom.GomOptions()) -> Reconstruction:
    """GOM with hinge knees (see the module)."""
    rec = gom.reconstruct(hinge_model(model), markers, options)
    rec.method = "gom_hinge"
    return rec


def _second_difference_band(n: int) -> Array:
    """DᵀD for second differences, as the upper band (3, n) of :func:`scipy.linalg.solveh_banded`."""
    d0 = np.full(n, 6.0)
    d1 = np.full(n - 1, -4.0)
    d2 = np.ones(n - 2)
    if n >= 2:
        d0[[0, -1]] = 1.0
        d1[[0, -1]] = -2.0
    if n >= 3:
        d0[[1, -2]] = 5.0
    if n == 2:
        d0[:] = 0.0
        d1[:] = 0.0
    band = np.zeros((3, n))
    band[2] = d0
    band[1, 1:] = d1
    band[0, 2:] = d2
    return band


def whittaker(z: Array, w: Array, lam: float) -> Array:
    """Minimise Σ w (v − z)² + λ Σ (Δ² v)² for (N,) ``z`` with weights ``w``: a banded solve, O(N)."""
    from scipy.linalg import solveh_banded

    n = len(z)
    if n < 3:
        return z.copy()
    band = lam * _second_difference_band(n)
    band[2] += w
    return solveh_banded(band, w * z)


def discrepancy_lambda(z: Array, w: Array, grid: Array | None = None) -> float:
    """The largest λ of :func:`whittaker` whose weighted misfit Σ w (z − v)² stays within N (Morozov's principle).

    With ``w`` the inverse variances of ``z``, a misfit of N is what noise
    of that size would leave: the smoother may move each value by about
    its own standard deviation, no more. Zero noise (w → ∞) gives λ → 0.
    """
    n = len(z)
    if n < 3:
        return 0.0
    scale = float(np.median(w))
    grid = np.logspace(-6, 10, 65) if grid is None else grid

    def fits(k: int) -> bool:
        v = whittaker(z, w, float(grid[k]) * scale)
        return float(np.sum(w * (z - v) ** 2)) <= n

    if not fits(0):
        return 0.0
    lo, hi = 0, len(grid) - 1  # the misfit grows with λ: bisect for the last grid point that fits
    if fits(hi):
        return float(grid[hi]) * scale
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if fits(mid):
            lo = mid
        else:
            hi = mid
    return float(grid[lo]) * scale


def _chart(model: Model, q: Coordinates) -> Array:
    """Generalised coordinates as (N, D) numbers: root position, then rotation vectors (hinges: the angle)."""
    from scipy.spatial.transform import Rotation

    cols = [q.root_position]
    for i, s in enumerate(model.segments):
        if isinstance(s.joint, HingeJoint):
            cols.append(s.joint.angle(q.rotations[:, i])[:, None])
        else:
            cols.append(Rotation.from_matrix(q.rotations[:, i]).as_rotvec())
    return np.concatenate(cols, axis=1)


def _unchart(model: Model, v: Array) -> Coordinates:
    from scipy.spatial.transform import Rotation

    from ..so3 import exp_so3

    n = len(v)
    rot = np.empty((n, model.n_segments, 3, 3))
    k = 3
    for i, s in enumerate(model.segments):
        if isinstance(s.joint, HingeJoint):
            rot[:, i] = exp_so3(v[:, k : k + 1] * s.joint._a()) @ np.asarray(s.joint.offset, dtype=float)
            k += 1
        else:
            rot[:, i] = Rotation.from_rotvec(v[:, k : k + 3]).as_matrix()
            k += 3
    return Coordinates(root_position=v[:, :3].copy(), rotations=rot)


def reconstruct_smoothed(model: Model, markers: Array, options: gom.GomOptions = gom.GomOptions()) -> Reconstruction:
    """GOM, then a whole-trial smoother of its generalised coordinates, λ by the discrepancy principle (see the module)."""
    return smoothed_many(model, [markers], options)[0]


def smoothed_many(model: Model, trials: list[Array], options: gom.GomOptions = gom.GomOptions()) -> list[Reconstruction]:
    """:func:`reconstruct_smoothed` on several trials: GOM and its normal matrices batched, the smoothing trial by trial."""
    recs = gom.reconstruct_many(model, trials, options)
    markers = np.concatenate(trials, axis=0)
    poses = _concat_poses([r.poses for r in recs])
    w_all = np.concatenate([r.extra["weights"] for r in recs], axis=0)
    q = model.coordinates(poses, project=False)
    cols = gom._columns(model)
    subtrees = [np.flatnonzero(np.isin(model.marker_segment, model.subtree(i))) for i in range(model.n_segments)]
    H, _, cost = gom._normal_equations(model, q, markers, w_all, cols, subtrees)
    diag_inv = np.einsum("npp->np", np.linalg.inv(H + 1e-15 * np.eye(H.shape[-1])))
    z_all = _chart(model, q)
    out = []
    start = 0
    for rec, m in zip(recs, trials):
        sl = slice(start, start + len(m))
        start = sl.stop
        z = z_all[sl]
        present = np.all(np.isfinite(m), axis=-1)
        dof = max(int(present.sum(axis=1).min()) * 3 - cols[-1].stop, 1)
        s2 = max(float(np.mean(cost[sl])) / dof, 1e-300)
        w = 1.0 / np.maximum(s2 * diag_inv[sl], 1e-300)  # (N, D) inverse variances, 1/m² or 1/rad²
        v = np.empty_like(z)
        lams = np.empty(z.shape[1])
        for d in range(z.shape[1]):  # banded solves per coordinate, not a loop over frames
            lams[d] = discrepancy_lambda(z[:, d], w[:, d])
            v[:, d] = whittaker(z[:, d], w[:, d], lams[d])
        qs = _unchart(model, v)
        p = model.forward(qs)
        out.append(
            Reconstruction(
                method="gom_ks",
                poses=p,
                valid=rec.valid & np.all(np.isfinite(p.p), axis=(1, 2)),
                converged=rec.converged,
                iterations=rec.iterations,
                cost=gom.objective(model, qs, m, rec.extra["weights"]),
                initial_cost=rec.initial_cost,
                markers_used=rec.markers_used,
                extra={"som_residual": rec.extra["som_residual"], "weights": rec.extra["weights"], "lambda": lams},
            )
        )
    return out
