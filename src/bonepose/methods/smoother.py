"""``gom_ks``: GOM smoothed over the whole trial by a temporal regulariser.

:func:`reconstruct_smoothed`: around GOM's per-frame optimum the objective is
the quadratic ``δᵀ H δ`` (H its Gauss–Newton matrix, in units of the
residual variance ``s²``); to it is added ``λ Σ_d |Δ²(z + J δ)_d|² / σ_d²``,
the second differences in time of the generalised coordinates ``z``
(root position, rotation vectors, hinge angles; J their derivative in
the solver's increments), each scaled by the mean square σ_d² of its own
second differences in GOM's solution, so that a coordinate that
accelerates a lot (knee flexion in swing) is held no tighter than one
that barely moves. The minimiser is one sparse block-banded solve over the trial, so
O(frames): in the state-space view it is the Rauch–Tung–Striebel
smoother of an integrated random walk measured by GOM with GOM's full
covariance. λ is the largest that keeps ``Σ δᵀ H δ / s²`` within N·P,
the χ² budget of GOM's own noise (Morozov's discrepancy principle): a
documented rule that never sees the truth, and that leaves noise-free
data untouched. (Generalised cross-validation was tried first: under
the sinusoid, whose error is as smooth as the motion, it chose no
smoothing; a per-coordinate smoother that ignored the correlations
between coordinates moved the knee and ankle centres by ~1-2 cm.)

It returns a :class:`~bonepose.methods.base.Reconstruction` of the model it
was given, so every measure applies unchanged.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from bonepose.methods import gom
from bonepose.methods.base import Reconstruction
from bonepose.model import Coordinates, HingeJoint, Model
from bonepose.so3 import finite_points, skew

Array = NDArray[np.float64]

__all__ = [
    "reconstruct_smoothed",
    "smoothed_many",
    "chart",
    "chart_jacobian",
    "regularised_step",
    "discrepancy",
    "LAMBDA_GRID",
]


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


def _inv_left_jacobian(phi: Array) -> Array:
    """(N, 3, 3) inverse left Jacobian of SO(3) at rotation vectors ``phi`` (N, 3)."""

    th = np.linalg.norm(phi, axis=-1)
    K = skew(phi)
    small = th < 1e-6
    ts = np.where(small, 1.0, th)
    c = np.where(small, 1.0 / 12.0, 1.0 / ts**2 - (1.0 + np.cos(ts)) / (2.0 * ts * np.sin(ts)))
    return np.eye(3) - 0.5 * K + c[:, None, None] * (K @ K)


def chart_jacobian(model: Model, q: Coordinates) -> Array:
    """(N, D, P) derivative of :func:`chart`'s coordinates in the solver's increments."""
    from scipy.spatial.transform import Rotation  # scipy's submodule on first use: start-up does not pay for it

    cols = gom.Problem(model).cols
    P = cols[-1].stop
    J = np.zeros((q.n_frames, P, P))
    J[:, 0:3, 0:3] = np.eye(3)
    k = 3
    for i, s in enumerate(model.segments):
        c0 = cols[i].start + (3 if i == 0 else 0)
        if isinstance(s.joint, HingeJoint):
            J[:, k, c0] = 1.0
            k += 1
        else:  # R <- exp(δ) R (left increments): d rotvec / dδ is the inverse left Jacobian
            J[:, k : k + 3, c0 : c0 + 3] = _inv_left_jacobian(Rotation.from_matrix(q.rotations[:, i]).as_rotvec())
            k += 3
    return J


def regularised_step(Hs: Array, J: Array, z: Array, winv: Array, lam: float) -> Array:
    """The increments δ (N, P) minimising Σ δᵀ Hs δ + λ Σ_d winv_d |Δ²(z + J δ)_d|²: one sparse banded solve."""
    from scipy.sparse import coo_matrix  # scipy's submodule on first use: start-up does not pay for it
    from scipy.sparse.linalg import spsolve  # scipy's submodule on first use: start-up does not pay for it

    n, P, _ = Hs.shape
    band = _second_difference_band(n)  # DᵀD: band[2] diagonal, band[1] first, band[0] second off-diagonal
    rows, cols, vals = [], [], []
    bi, bj = np.meshgrid(np.arange(P), np.arange(P), indexing="ij")
    for k in range(3):
        d = band[2 - k, k:] if k else band[2]
        t = np.arange(n - k)
        G = np.einsum("tdp,d,tdq->tpq", J[t], winv, J[t + k]) * (lam * d)[:, None, None]
        if k == 0:
            G = G + Hs
        rows.append((t[:, None, None] * P + bi).ravel())
        cols.append(((t + k)[:, None, None] * P + bj).ravel())
        vals.append(G.ravel())
        if k:
            rows.append(((t + k)[:, None, None] * P + bi).ravel())
            cols.append((t[:, None, None] * P + bj).ravel())
            vals.append(G.transpose(0, 2, 1).ravel())
    A = coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n * P, n * P)).tocsc()
    Dz = np.empty_like(z)
    for dcol in range(z.shape[1]):
        Dz[:, dcol] = _band_matvec(band, z[:, dcol])
    b = -lam * np.einsum("tdp,d,td->tp", J, winv, Dz)
    return spsolve(A, b.ravel()).reshape(n, P)


def _band_matvec(band: Array, x: Array) -> Array:
    """DᵀD x for the symmetric band of :func:`_second_difference_band`."""
    y = band[2] * x
    y[:-1] += band[1, 1:] * x[1:]
    y[1:] += band[1, 1:] * x[:-1]
    y[:-2] += band[0, 2:] * x[2:]
    y[2:] += band[0, 2:] * x[:-2]
    return y


def chart(model: Model, q: Coordinates) -> Array:
    """Generalised coordinates as (N, D) numbers: root position, then rotation vectors (hinges: the angle)."""
    from scipy.spatial.transform import Rotation  # scipy's submodule on first use: start-up does not pay for it

    cols = [q.root_position]
    for i, s in enumerate(model.segments):
        if isinstance(s.joint, HingeJoint):
            cols.append(s.joint.angle(q.rotations[:, i])[:, None])
        else:
            cols.append(Rotation.from_matrix(q.rotations[:, i]).as_rotvec())
    return np.concatenate(cols, axis=1)


def reconstruct_smoothed(model: Model, markers: Array, options: gom.GomOptions = gom.GomOptions()) -> Reconstruction:
    """GOM, then the whole-trial temporal regulariser of its generalised coordinates (see the module)."""
    return smoothed_many(model, [markers], options)[0]


def smoothed_many(
    model: Model, trials: list[Array], options: gom.GomOptions = gom.GomOptions()
) -> list[Reconstruction]:
    """:func:`reconstruct_smoothed` on several trials: GOM and its normal matrices batched, the smoothing trial by trial."""
    whole, markers, bounds = gom.reconstruct_batch(model, trials, options)
    recs = [whole.frames(slice(int(a), int(b))) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
    w_all = whole.extra["weights"]
    q_all = model.coordinates(whole.poses, project=False)
    problem = gom.Problem(model)
    P = problem.n_params
    H_all, _, cost = problem.normal_equations(q_all, markers, w_all)
    z_all = chart(model, q_all)
    J_all = chart_jacobian(model, q_all)
    out = []
    start = 0
    for rec, m in zip(recs, trials, strict=True):
        sl = slice(start, start + len(m))
        start = sl.stop
        n = len(m)
        present = finite_points(m)
        dof = max(int(present.sum(axis=1).min()) * 3 - P, 1)
        s2 = max(float(np.mean(cost[sl])) / dof, 1e-300)  # residual variance, weighted m²
        Hs = H_all[sl] / s2  # inverse covariance of GOM's estimate, per frame
        J = J_all[sl]
        # the penalty's scale per coordinate: the variance of its own second
        # differences in GOM's solution, so a coordinate that accelerates a lot
        # (knee flexion in swing) is held no tighter than one that barely moves
        z = z_all[sl]
        acc2 = np.mean(np.diff(z, 2, axis=0) ** 2, axis=0) if n >= 3 else np.ones(z.shape[1])
        winv = 1.0 / np.maximum(acc2, 1e-300)
        lam, delta = discrepancy(Hs, J, z, winv, n * P)
        q = q_all.take(np.arange(sl.start, sl.stop))
        qs = problem.retract(q, delta)
        p = model.forward(qs)
        out.append(
            Reconstruction(
                method="gom_ks",
                poses=p,
                valid=rec.valid & np.all(np.isfinite(p.p), axis=(1, 2)),
                converged=rec.converged,
                iterations=rec.iterations,
                cost=problem.objective(qs, m, rec.extra["weights"]),
                initial_cost=rec.initial_cost,
                markers_used=rec.markers_used,
                extra={
                    "som_residual": rec.extra["som_residual"],
                    "weights": rec.extra["weights"],
                    "lambda": np.array([lam]),
                },
            )
        )
    return out


#: The grid of the smoother's λ (dimensionless: the penalty is scaled by GOM's variances).
LAMBDA_GRID = np.logspace(-6, 10, 65)


def discrepancy(Hs: Array, J: Array, z: Array, winv: Array, budget: float) -> tuple[float, Array]:
    """The largest λ on :data:`LAMBDA_GRID` whose step keeps Σ δᵀ Hs δ within ``budget``, and its step.

    Σ δᵀ Hs δ is the rise of GOM's objective in units of its own noise
    (a χ² with N·P degrees of freedom if GOM's errors were that noise);
    the budget N·P lets the smoother move each frame by about one
    standard deviation of GOM's estimate, jointly. It grows with λ, so
    the grid is bisected. Zero noise leaves no budget: λ = 0, δ = 0.
    """
    n, P = J.shape[0], J.shape[2]

    def step(k: int) -> tuple[bool, Array]:
        d = regularised_step(Hs, J, z, winv, float(LAMBDA_GRID[k]))
        return float(np.einsum("tp,tpq,tq->", d, Hs, d)) <= budget, d

    ok, d = step(0)
    if not ok or n < 3:
        return 0.0, np.zeros((n, P))
    lo, best = 0, d
    hi = len(LAMBDA_GRID) - 1
    ok, d = step(hi)
    if ok:
        return float(LAMBDA_GRID[hi]), d
    while hi - lo > 1:
        mid = (lo + hi) // 2
        ok, d = step(mid)
        if ok:
            lo, best = mid, d
        else:
            hi = mid
    return float(LAMBDA_GRID[lo]), best
