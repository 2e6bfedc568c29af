"""GOM, the global optimisation method (Lu & O'Connor 1999, Eq. 3–6).

For every frame, find the generalised coordinates ξ of the linked model
that minimise ``f(ξ) = [P − P'(ξ)]ᵀ W [P − P'(ξ)]``, with
``W_i = I / e_i`` per segment and ``e_i`` the segment's SOM residual. The
joint constraints are part of the model, so joints never dislocate.

The solver is a damped Newton (Levenberg–Marquardt) iteration, every frame
its own problem. A rotation increment δ about world axis ``a`` at a joint
centre ``c`` moves every marker ``x`` downstream of it by ``δ a × (x − c)``;
a root translation moves every marker by the same amount. So JᵀWJ, JᵀWr and
the second-order part of the Hessian are built from per-segment marker
moments, with no Jacobian formed; the full (Newton) Hessian is used where
its damped form is positive definite, Gauss–Newton elsewhere. Rotations are
updated multiplicatively (on SO(3)), so no Euler-angle singularity is met.
A step is accepted unless it raises the cost by more than the cost's own
rounding noise, so frames converge to the optimum rather than stop where
the cost's last digits are noise; they stop at a step below ``xtol``.

:func:`solve` runs the compiled kernel of :mod:`._gom_kernel` (Numba), or
the same algorithm in numpy batched over frames (every array carries the
frame axis first; converged frames drop out of the active set), where
Numba is missing or ``backend="numpy"``. The start is SOM's pose with TA's
joint projection; :func:`reconstruct_many` batches several trials.

:func:`reconstruct_reference` solves the same problem one frame at a time
with :func:`scipy.optimize.least_squares`. It is slow, and serves as the
reference that the batched solver is tested against.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..model import Coordinates, Model, Poses
from ..so3 import exp_so3
from .base import Reconstruction
from .som import segment_fits

Array = NDArray[np.float64]

__all__ = ["GomOptions", "reconstruct", "reconstruct_chunked", "reconstruct_many", "reconstruct_reference", "weights_from_residuals", "objective", "solve"]

#: Safety factor on the cost's estimated rounding error (see _objective_and_noise).
NOISE_FACTOR = 8.0

#: Floor of the SOM residual (m²) used in the weights, so a noise-free
#: segment (e = 0) gets a large but finite weight.
RESIDUAL_FLOOR_M2 = 1e-12


@dataclass(frozen=True)
class GomOptions:
    """Solver settings.

    Attributes
    ----------
    weighting : {"trial_mean", "per_frame", "equal"}
        ``W_i = I / e_i`` with ``e_i`` the SOM residual of segment i averaged
        over the trial (the paper's "average degree of skin movement
        artefacts"), or taken frame by frame, or all weights 1.
    max_iter : int
        Iteration cap per frame; a frame that hits it is flagged as not
        converged.
    xtol : float
        Converged when the largest step component is below this (m or rad).
        Tight (1e-12), so the solution does not move with rounding: a change
        of summation order then moves the result tables by far less than
        their 1e-9 regression tolerance.
    gtol : float
        Converged when the largest gradient component, relative to the cost,
        is below this.
    backend : {"auto", "numba", "numpy"}
        The compiled kernel (:mod:`._gom_kernel`) or the pure-numpy
        iteration; ``auto`` takes the kernel where Numba is importable.
        They run the same algorithm and agree to rounding.
    """

    weighting: str = "trial_mean"
    max_iter: int = 50
    xtol: float = 1e-12
    gtol: float = 1e-14
    backend: str = "auto"


def weights_from_residuals(model: Model, e: Array, weighting: str, bounds: NDArray | None = None) -> Array:
    """Per-marker weights (N, M) from SOM residuals ``e`` (N, S) in m².

    ``bounds`` (T + 1,) splits the frames into T trials, each with its own
    ``trial_mean``; without it the frames are one trial. A segment whose residual is undefined (fewer than three markers) gets
    the smallest weight of the other segments; residuals are floored at
    :data:`RESIDUAL_FLOOR_M2`. Weights are scaled so the largest per frame
    is 1, which leaves the minimiser unchanged.
    """
    n = e.shape[0]
    seg = model.marker_segment
    if weighting == "equal":
        return np.ones((n, len(seg)))
    finite = np.isfinite(e)
    if weighting == "per_frame":
        ee = np.where(finite, e, np.nan)
    elif weighting == "trial_mean" and bounds is None:
        counts = finite.sum(axis=0)
        mean = np.where(counts > 0, np.where(finite, e, 0.0).sum(axis=0) / np.maximum(counts, 1), np.nan)
        ee = np.broadcast_to(mean, e.shape).copy()
    elif weighting == "trial_mean":
        starts, sizes = np.asarray(bounds[:-1]), np.diff(bounds)
        counts = np.add.reduceat(finite.astype(np.int64), starts, axis=0)
        sums = np.add.reduceat(np.where(finite, e, 0.0), starts, axis=0)
        ee = np.repeat(np.where(counts > 0, sums / np.maximum(counts, 1), np.nan), sizes, axis=0)
    else:
        raise ValueError(f"unknown GOM weighting {weighting!r}; expected trial_mean, per_frame or equal")
    any_finite = np.isfinite(ee).any(axis=1, keepdims=True)
    worst = np.max(np.where(np.isfinite(ee), ee, -np.inf), axis=1, keepdims=True)
    ee = np.where(np.isfinite(ee), ee, np.where(any_finite, worst, 1.0))
    w_seg = 1.0 / np.maximum(ee, RESIDUAL_FLOOR_M2)
    w_seg = w_seg / w_seg.max(axis=1, keepdims=True)
    return w_seg[:, seg]


def _columns(model: Model) -> list[slice]:
    """Parameter columns per segment: the root gets 3 translations + 3 rotations."""
    cols = []
    start = 0
    for i, s in enumerate(model.segments):
        d = s.joint.n_dof + (3 if i == 0 else 0)
        cols.append(slice(start, start + d))
        start += d
    return cols


def _subtrees(model: Model) -> list[NDArray]:
    """Per segment, the indices of the markers on it and on every segment below it."""
    return [np.flatnonzero(np.isin(model.marker_segment, model.subtree(i))) for i in range(model.n_segments)]


def _subset(q: Coordinates, idx: NDArray) -> Coordinates:
    return Coordinates(root_position=q.root_position[idx], rotations=q.rotations[idx])


def objective(model: Model, q: Coordinates, markers: Array, w: Array) -> Array:
    """Eq. (3) per frame: sum of weighted squared marker distances, (N,)."""
    return _objective_and_noise(model, q, markers, w)[0]


def _objective_and_noise(model: Model, q: Coordinates, markers: Array, w: Array) -> tuple[Array, Array]:
    """Eq. (3) per frame (N,), and the size of its rounding error (N,).

    A residual ``r = x − y`` of a few mm between positions of about 1 m
    keeps only ~13 significant digits, so the cost is noise below about
    ``Σ w 2|r| ε (|x| + |y|)``: a step that changes it by less cannot be
    judged from the cost. (The gradient has no such cancellation.)
    """
    x = model.markers(model.forward(q))
    present = np.all(np.isfinite(markers), axis=-1)
    y = np.where(present[..., None], markers, 0.0)
    r = np.where(present[..., None], x - y, 0.0)
    wm = np.where(present, w, 0.0)
    cost = np.sum(wm * np.sum(r * r, axis=-1), axis=1)
    noise = NOISE_FACTOR * np.finfo(float).eps * np.sum(wm * np.sum(np.abs(r) * (np.abs(x) + np.abs(y)), axis=-1), axis=1)
    return cost, noise


def _retract(model: Model, q: Coordinates, delta: Array, cols: list[slice]) -> Coordinates:
    rot = q.rotations.copy()
    root = q.root_position + delta[:, 0:3]
    for i, s in enumerate(model.segments):
        d = delta[:, cols[i]]
        if i == 0:
            d = d[:, 3:]
        rot[:, i] = s.joint.retract(q.rotations[:, i], d)
    return Coordinates(root_position=root, rotations=rot)


def _cross_matrix_sum(W: Array, m: Array, M: Array, ca: Array, cb: Array) -> Array:
    """sum_k w_k [x_k - ca]_x^T [x_k - cb]_x (N, 3, 3) from the moments W (N,), m (N, 3), M (N, 3, 3)."""
    dot = np.trace(M, axis1=1, axis2=2) - np.einsum("ni,ni->n", m, cb) - np.einsum("ni,ni->n", ca, m) + W * np.einsum("ni,ni->n", ca, cb)
    outer = M - m[:, :, None] * ca[:, None, :] - cb[:, :, None] * m[:, None, :] + W[:, None, None] * cb[:, :, None] * ca[:, None, :]
    return dot[:, None, None] * np.eye(3) - outer


def _normal_equations(
    model: Model, q: Coordinates, markers: Array, w: Array, cols: list[slice], subtrees: list[NDArray], newton: bool = False
) -> tuple[Array, Array, Array] | tuple[Array, Array, Array, Array]:
    """Gauss–Newton H (N, P, P), gradient g (N, P), cost (N,), from per-segment marker moments.

    With ``newton`` also the second-order part of the Hessian (N, P, P),
    ``Σ w r · ∂²x``: a rotation increment ω_b at joint b and ω_a at joint
    a upstream of it (or a = b, symmetrised) move a marker by
    ``e_a × (e_b × (x − c_b))`` to second order, so the block is
    ``A_aᵀ [N_b − c_b q_bᵀ − (tr N_b − c_b·q_b) I] A_b`` with the moment
    ``N = Σ w x rᵀ``. Translations enter linearly and add nothing.

    No Jacobian is formed. A rotation about world axis a at pivot c moves a
    marker x by a × (x − c), so every block of JᵀWJ and JᵀWr is a function of
    the weighted moments of the markers downstream of the joints involved:
    ΣW, Σw x, Σw x xᵀ, Σw r and Σw x × r. They are summed once per segment
    and accumulated up the tree; the cost per frame is then independent of
    the number of markers. :func:`_normal_equations_dense` builds J and is
    the check of this one.
    """
    poses = model.forward(q)
    x = model.markers(poses)
    n = x.shape[0]
    P = cols[-1].stop
    present = np.all(np.isfinite(markers), axis=-1)
    wm = np.where(present, w, 0.0)
    r = np.where(present[..., None], x - np.where(present[..., None], markers, 0.0), 0.0)
    S = model.n_segments
    par = model.parent_index()
    seg_of = model.marker_segment
    # per-segment moments, then subtree sums (children come after parents)
    W = np.zeros((S, n))
    m1 = np.zeros((S, n, 3))
    M2 = np.zeros((S, n, 3, 3))
    qs = np.zeros((S, n, 3))
    ps = np.zeros((S, n, 3))
    Nm = np.zeros((S, n, 3, 3)) if newton else None
    for i in range(S):
        k = seg_of == i
        wk, xk, rk = wm[:, k], x[:, k], r[:, k]
        wx = xk * wk[:, :, None]
        W[i] = wk.sum(axis=1)
        m1[i] = wx.sum(axis=1)
        M2[i] = wx.transpose(0, 2, 1) @ xk
        qs[i] = np.einsum("nk,nki->ni", wk, rk)
        ps[i] = np.cross(wx, rk).sum(axis=1)
        if Nm is not None:
            Nm[i] = wx.transpose(0, 2, 1) @ rk
    for i in range(S - 1, 0, -1):
        j = par[i]
        W[j] += W[i]
        m1[j] += m1[i]
        M2[j] += M2[i]
        qs[j] += qs[i]
        ps[j] += ps[i]
        if Nm is not None:
            Nm[j] += Nm[i]
    # rotation blocks: world axes A (N, 3, d) and pivots c (N, 3)
    axes, pivots, rcols = [], [], []
    for i, seg in enumerate(model.segments):
        if i == 0:
            axes.append(np.broadcast_to(np.eye(3), (n, 3, 3)))
            rcols.append(slice(cols[0].start + 3, cols[0].start + 6))
        else:
            axes.append(poses.R[:, par[i]] @ seg.joint.axes(q.rotations[:, i]))
            rcols.append(cols[i])
        pivots.append(poses.p[:, i])
    H = np.zeros((n, P, P))
    Hs = np.zeros((n, P, P)) if newton else None
    g = np.zeros((n, P))
    H[:, 0:3, 0:3] = W[0][:, None, None] * np.eye(3)
    g[:, 0:3] = qs[0]
    inside = [set(model.subtree(i)) for i in range(S)]
    for a in range(S):
        Aa, ca, sa = axes[a], pivots[a], rcols[a]
        lever = m1[a] - W[a][:, None] * ca
        # translation-rotation block: sum w (a x (x - c)) = -[m - W c]_x A
        Hta = -np.cross(lever[:, :, None], Aa, axis=1)
        H[:, 0:3, sa] = Hta
        H[:, sa, 0:3] = Hta.transpose(0, 2, 1)
        g[:, sa] = np.einsum("nij,ni->nj", Aa, ps[a] - np.cross(ca, qs[a]))
        for b in range(a, S):
            if b not in inside[a]:
                continue
            B = _cross_matrix_sum(W[b], m1[b], M2[b], ca, pivots[b])
            Hab = Aa.transpose(0, 2, 1) @ B @ axes[b]
            H[:, sa, rcols[b]] = Hab
            if b != a:
                H[:, rcols[b], sa] = Hab.transpose(0, 2, 1)
            if Nm is not None:
                cb = pivots[b]
                G = Nm[b] - cb[:, :, None] * qs[b][:, None, :]
                G = G - (np.trace(Nm[b], axis1=1, axis2=2) - np.einsum("ni,ni->n", cb, qs[b]))[:, None, None] * np.eye(3)
                K = Aa.transpose(0, 2, 1) @ G @ axes[b]
                if b == a:
                    Hs[:, sa, sa] = 0.5 * (K + K.transpose(0, 2, 1))
                else:
                    Hs[:, sa, rcols[b]] = K
                    Hs[:, rcols[b], sa] = K.transpose(0, 2, 1)
    cost = np.einsum("nk,nk->n", wm, np.einsum("nki,nki->nk", r, r))
    if newton:
        return H, g, cost, Hs
    return H, g, cost


def _jacobian(model: Model, q: Coordinates, cols: list[slice], subtrees: list[NDArray]) -> Array:
    """The explicit Jacobian (N, M, 3, P) of the model markers in the solver's increments."""
    poses = model.forward(q)
    x = model.markers(poses)
    n, m, _ = x.shape
    P = cols[-1].stop
    J = np.zeros((n, m, 3, P))
    J[:, :, 0, 0] = 1.0
    J[:, :, 1, 1] = 1.0
    J[:, :, 2, 2] = 1.0
    par = model.parent_index()
    for i, s in enumerate(model.segments):
        sub = subtrees[i]
        if i == 0:
            A = np.broadcast_to(np.eye(3), (n, 3, 3))
            first = cols[0].start + 3
        else:
            A = poses.R[:, par[i]] @ s.joint.axes(q.rotations[:, i])
            first = cols[i].start
        lever = x[:, sub] - poses.p[:, i][:, None, :]
        d = A.shape[-1]
        J[:, sub, :, first : first + d] = np.stack([np.cross(A[:, None, :, k], lever) for k in range(d)], axis=-1)
    return J


def _normal_equations_dense(
    model: Model, q: Coordinates, markers: Array, w: Array, cols: list[slice], subtrees: list[NDArray]
) -> tuple[Array, Array, Array]:
    """Gauss–Newton H (N, P, P), gradient g (N, P), cost (N,), from the explicit Jacobian (the check)."""
    x = model.markers(model.forward(q))
    n, m, _ = x.shape
    P = cols[-1].stop
    present = np.all(np.isfinite(markers), axis=-1)
    wm = np.where(present, w, 0.0)
    r = np.where(present[..., None], x - np.where(present[..., None], markers, 0.0), 0.0)
    Jf = _jacobian(model, q, cols, subtrees).reshape(n, 3 * m, P)
    w3 = np.repeat(wm, 3, axis=1)
    rf = r.reshape(n, 3 * m)
    JwT = (Jf * w3[:, :, None]).transpose(0, 2, 1)  # a three-operand einsum is ~5x slower than matmul here
    H = JwT @ Jf
    g = (JwT @ rf[:, :, None])[:, :, 0]
    cost = np.einsum("nk,nk->n", w3, rf * rf)
    return H, g, cost


def _kernel():
    """The compiled kernel module, or None without Numba (imported on first use: Numba takes ~0.4 s)."""
    from . import _gom_kernel

    return _gom_kernel if _gom_kernel.compiled() else None


def _kernel_model(model: Model) -> tuple | None:
    """The model as the compiled kernel's arrays, or None if a joint's axes are not constant."""
    S = model.n_segments
    par = np.array(model.parent_index(), dtype=np.int64)
    jc = np.array([s.joint_centre for s in model.segments], dtype=float).reshape(S, 3)
    axes = np.zeros((S, 3, 3))
    naxes = np.zeros(S, dtype=np.int64)
    col = np.zeros(S, dtype=np.int64)
    cols = _columns(model)
    probe = np.stack([np.eye(3), exp_so3(np.array([0.3, -0.5, 0.7]))])
    for i, seg in enumerate(model.segments):
        a = np.asarray(seg.joint.axes(probe), dtype=float)
        if not np.array_equal(a[0], a[1]):
            return None
        d = a.shape[-1]
        axes[i, :, :d] = a[0]
        naxes[i] = d
        col[i] = cols[i].start + (3 if i == 0 else 0)
    anc = np.zeros((S, S), dtype=np.bool_)
    for i in range(S):
        anc[i, model.subtree(i)] = True
    local = np.ascontiguousarray(model.marker_local, dtype=float)
    return par, jc, axes, naxes, col, anc, np.ascontiguousarray(model.marker_segment), local


def solve(
    model: Model,
    markers: Array,
    q0: Coordinates,
    w: Array,
    options: GomOptions = GomOptions(),
) -> tuple[Coordinates, dict[str, NDArray]]:
    """Minimise Eq. (3) from ``q0`` for every frame at once.

    Parameters
    ----------
    markers : (N, M, 3) array, m
        Measured markers in ``model.marker_labels`` order; NaN = missing
        (its residual is dropped for that frame).
    q0 : Coordinates
        Start (N frames).
    w : (N, M) array
        Marker weights.
    options : GomOptions
        Tolerances, and the backend (compiled kernel or numpy).

    Returns
    -------
    q : Coordinates
        The solution.
    info : dict
        ``converged`` (N,) bool, ``iterations`` (N,) int, ``cost`` and
        ``initial_cost`` (N,) float.
    """
    if options.backend not in ("auto", "numba", "numpy"):
        raise ValueError(f"unknown GOM backend {options.backend!r}; expected auto, numba or numpy")
    if options.backend != "numpy":
        _gom_kernel = _kernel()
        enc = _kernel_model(model) if _gom_kernel is not None else None
        if enc is not None:
            par, jc, axes, naxes, col, anc, seg_of, local = enc
            present = np.all(np.isfinite(markers), axis=-1)
            wm = np.ascontiguousarray(np.where(present, w, 0.0), dtype=float)
            y = np.ascontiguousarray(np.where(present[..., None], markers, 0.0), dtype=float)
            R, p, conv, nit, cost, c0 = _gom_kernel.solve_frames(
                y, wm, np.ascontiguousarray(q0.rotations, dtype=float), np.ascontiguousarray(q0.root_position, dtype=float),
                par, jc, axes, naxes, col, anc, seg_of, local, int(options.max_iter), float(options.xtol), float(options.gtol), NOISE_FACTOR * float(np.finfo(float).eps),
            )
            return Coordinates(root_position=p, rotations=R), {"converged": conv, "iterations": nit, "cost": cost, "initial_cost": c0}
        if options.backend == "numba":
            raise RuntimeError("the numba GOM backend is not available (Numba not importable, BONEPOSE_NUMBA=0, or a joint with varying axes)")
    return _solve_numpy(model, markers, q0, w, options)


def _solve_numpy(
    model: Model,
    markers: Array,
    q0: Coordinates,
    w: Array,
    options: GomOptions = GomOptions(),
) -> tuple[Coordinates, dict[str, NDArray]]:
    """:func:`solve` in numpy, batched over frames (the fallback, and the kernel's check); same arguments and returns."""
    n = markers.shape[0]
    cols = _columns(model)
    P = cols[-1].stop
    subtrees = _subtrees(model)
    q = Coordinates(root_position=q0.root_position.copy(), rotations=q0.rotations.copy())
    initial_cost, noise = _objective_and_noise(model, q, markers, w)
    cost = initial_cost.copy()
    lam = np.full(n, 1e-3)
    converged = np.zeros(n, dtype=bool)
    iterations = np.zeros(n, dtype=np.int64)
    ok = np.isfinite(initial_cost) & np.all(np.isfinite(q.rotations), axis=(1, 2, 3))
    active = np.flatnonzero(ok)
    eye = np.eye(P)
    for _ in range(options.max_iter):
        if active.size == 0:
            break
        qa = _subset(q, active)
        H, g, c, Hs = _normal_equations(model, qa, markers[active], w[active], cols, subtrees, newton=True)
        diag = np.einsum("npp->np", H)
        damp = lam[active, None] * (diag + 1e-9 * diag.max(axis=1, keepdims=True) + 1e-15)
        A = H + damp[:, :, None] * eye
        # the Newton step where the full Hessian (damped) is positive definite,
        # else the Gauss-Newton one, as the kernel's Cholesky test decides
        An = A + Hs
        pd = np.linalg.eigvalsh(An)[:, 0] > 0.0
        A = np.where(pd[:, None, None], An, A)
        delta = -np.linalg.solve(A, g[..., None])[..., 0]
        q_new = _retract(model, qa, delta, cols)
        c_new, noise_new = _objective_and_noise(model, q_new, markers[active], w[active])
        # a step is accepted unless it raises the cost by more than its rounding
        # noise: the step comes from the gradient, which stays accurate where
        # the cost's last digits are noise, so the iteration goes on converging
        accept = c_new <= c + noise[active]
        iterations[active] += 1
        q.root_position[active[accept]] = q_new.root_position[accept]
        q.rotations[active[accept]] = q_new.rotations[accept]
        cost[active[accept]] = c_new[accept]
        noise[active[accept]] = noise_new[accept]
        lam[active] = np.where(accept, np.maximum(lam[active] / 100.0, 1e-12), np.minimum(lam[active] * 4.0, 1e12))
        step = np.max(np.abs(delta), axis=1)
        grad = np.max(np.abs(g), axis=1)
        done = (step < options.xtol) | (grad <= options.gtol * np.maximum(c, 1e-300)) | (c == 0.0)
        converged[active[done]] = True
        active = active[~done]
    return q, {"converged": converged, "iterations": iterations, "cost": cost, "initial_cost": initial_cost}


def _som(model: Model, markers: Array, options: GomOptions) -> tuple[Poses, Array]:
    """SOM poses and residuals: compiled (QCP) on complete trials where it can, else numpy's SVD."""
    counts = np.array([len(s.markers) for s in model.segments], dtype=np.int64)
    _gom_kernel = _kernel() if options.backend != "numpy" else None
    if _gom_kernel is not None and counts.min() >= 3 and np.all(np.isfinite(markers)):
        first = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
        R, p, e = _gom_kernel.segment_fits(np.ascontiguousarray(markers, dtype=float), np.ascontiguousarray(model.marker_local), first, counts)
        if np.all(np.isfinite(e)):
            return Poses(R=R, p=p, segments=model.names), e
    return segment_fits(model, markers)


def _start(model: Model, markers: Array, options: GomOptions) -> tuple[Coordinates, Array, Array]:
    som, e = _som(model, markers, options)
    q0 = model.coordinates(som)
    # a segment SOM cannot place in a frame (a gap, or fewer than three
    # markers) starts from its relative rotation in the nearest frame where
    # SOM could, or in the calibration posture (identity) if there is none;
    # a root SOM cannot place starts from the nearest placed root likewise
    n = markers.shape[0]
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
    w = weights_from_residuals(model, e, options.weighting)
    return q0, w, e


def reconstruct(model: Model, markers: Array, options: GomOptions = GomOptions()) -> Reconstruction:
    """GOM reconstruction of (N, M, 3) markers, started from the SOM/TA pose."""
    return reconstruct_chunked(model, markers, options, chunk_frames=max(markers.shape[0], 1))


def reconstruct_many(model: Model, trials: list[Array], options: GomOptions = GomOptions()) -> list[Reconstruction]:
    """GOM on several trials, [(N_k, M, 3) markers, ...], solved in one batch.

    Each trial gets its own SOM start and weights, exactly as
    :func:`reconstruct` would give it; the frames are then solved together.
    Complete trials (no gaps) also share one SOM pass, since a gap-free
    start never looks across frames.
    """
    if not trials:
        return []
    whole, _, bounds = reconstruct_batch(model, trials, options)
    return [whole.frames(slice(int(a), int(b))) for a, b in zip(bounds[:-1], bounds[1:])]


def reconstruct_batch(model: Model, trials: list[Array], options: GomOptions = GomOptions()) -> tuple[Reconstruction, Array, NDArray]:
    """:func:`reconstruct_many` before the split: one result for all frames, the markers (N, M, 3) and the trial bounds (T + 1,)."""
    markers = np.concatenate(trials, axis=0)
    bounds = np.cumsum([0] + [len(m) for m in trials])
    if np.all(np.isfinite(markers)):
        som, e = _som(model, markers, options)
        q0 = model.coordinates(som)
        if not (np.all(np.isfinite(q0.rotations)) and np.all(np.isfinite(q0.root_position))):
            # a degenerate cluster somewhere: each trial's own start fills its gaps
            q0, w, e = _starts(model, trials, options)
        else:
            w = weights_from_residuals(model, e, options.weighting, bounds)
    else:
        q0, w, e = _starts(model, trials, options)
    q, info = solve(model, markers, q0, w, options)
    return _result(model, q, info, markers, w, e), markers, bounds


def _starts(model: Model, trials: list[Array], options: GomOptions) -> tuple[Coordinates, Array, Array]:
    """:func:`_start` of each trial, concatenated."""
    starts = [_start(model, m, options) for m in trials]
    q0 = Coordinates(
        root_position=np.concatenate([s[0].root_position for s in starts], axis=0),
        rotations=np.concatenate([s[0].rotations for s in starts], axis=0),
    )
    return q0, np.concatenate([s[1] for s in starts], axis=0), np.concatenate([s[2] for s in starts], axis=0)


def _result(model: Model, q: Coordinates, info: dict[str, NDArray], markers: Array, w: Array, e: Array) -> Reconstruction:
    poses = model.forward(q)
    return Reconstruction(
        method="gom",
        poses=poses,
        valid=np.all(np.isfinite(poses.p), axis=(1, 2)),
        converged=info["converged"],
        iterations=info["iterations"],
        cost=info["cost"],
        initial_cost=info["initial_cost"],
        markers_used=np.all(np.isfinite(markers), axis=-1).sum(axis=1),
        extra={"som_residual": e, "weights": w},
    )


def reconstruct_reference(model: Model, markers: Array, options: GomOptions = GomOptions()) -> Reconstruction:
    """The same problem, one frame at a time, by :func:`scipy.optimize.least_squares`.

    The unknowns are an increment about the SOM/TA start (translations in m,
    rotation vectors in rad, applied as in :func:`solve`), with the explicit
    Jacobian (:func:`_jacobian`, not the moments the fast solver uses) and
    scipy's trust-region solver. It stops on the gradient only: a test of
    the cost's decrease (``ftol``) would stop where the cost's last digits
    are rounding, ~1e-8 rad short of the optimum. Slow; for tests.
    """
    from scipy.optimize import least_squares

    q0, w, e = _start(model, markers, options)
    cols = _columns(model)
    P = cols[-1].stop
    n = markers.shape[0]
    subtrees = _subtrees(model)
    q = Coordinates(root_position=q0.root_position.copy(), rotations=q0.rotations.copy())
    cost = np.empty(n)
    conv = np.zeros(n, dtype=bool)
    nit = np.zeros(n, dtype=np.int64)
    for k in range(n):
        qk = _subset(q0, [k])
        mk = markers[k : k + 1]
        present = np.all(np.isfinite(mk[0]), axis=-1)
        sw = np.sqrt(w[k, present])

        def resid(d: Array, qk=qk, mk=mk, present=present, sw=sw) -> Array:
            qq = _retract(model, qk, d[None, :], cols)
            x = model.markers(model.forward(qq))[0]
            return ((x[present] - mk[0, present]) * sw[:, None]).ravel()

        def jac(d: Array, qk=qk, present=present, sw=sw) -> Array:
            # increments compose on the left, so at d the Jacobian in d is the
            # one at the retracted point up to O(|d|): exact at the solution,
            # where the stopping test is made
            qq = _retract(model, qk, d[None, :], cols)
            J = _jacobian(model, qq, cols, subtrees)[0]
            return (J[present] * sw[:, None, None]).reshape(-1, P)

        sol = least_squares(resid, np.zeros(P), jac=jac, method="trf", x_scale=1.0, ftol=None, xtol=None, gtol=1e-14, max_nfev=200)
        qq = _retract(model, qk, sol.x[None, :], cols)
        q.root_position[k] = qq.root_position[0]
        q.rotations[k] = qq.rotations[0]
        cost[k] = 2.0 * sol.cost
        conv[k] = sol.status > 0
        nit[k] = sol.nfev
    poses = model.forward(q)
    return Reconstruction(
        method="gom_reference",
        poses=poses,
        valid=np.all(np.isfinite(poses.p), axis=(1, 2)),
        converged=conv,
        iterations=nit,
        cost=cost,
        initial_cost=objective(model, q0, markers, w),
        markers_used=np.all(np.isfinite(markers), axis=-1).sum(axis=1),
        extra={"som_residual": e, "weights": w},
    )



def reconstruct_chunked(
    model: Model,
    markers: Array,
    options: GomOptions = GomOptions(),
    *,
    chunk_frames: int = 5000,
    progress=None,
) -> Reconstruction:
    """:func:`reconstruct` for long trials: the same result, solved ``chunk_frames`` at a time.

    The weights come from the whole trial's SOM residuals, as in
    :func:`reconstruct`, so chunking changes nothing but the memory held and
    the progress reported (``progress(done, total)`` after each chunk).
    """
    if chunk_frames < 1:
        raise ValueError(f"chunk_frames must be at least 1, got {chunk_frames}")
    q0, w, e = _start(model, markers, options)
    n = markers.shape[0]
    q = Coordinates(root_position=q0.root_position.copy(), rotations=q0.rotations.copy())
    info = {k: np.empty(n, dtype=t) for k, t in (("converged", bool), ("iterations", np.int64), ("cost", float), ("initial_cost", float))}
    for start in range(0, n, chunk_frames):
        sl = slice(start, min(start + chunk_frames, n))
        qc, ic = solve(model, markers[sl], _subset(q0, np.arange(sl.start, sl.stop)), w[sl], options)
        q.root_position[sl], q.rotations[sl] = qc.root_position, qc.rotations
        for k in info:
            info[k][sl] = ic[k]
        if progress is not None:
            progress(sl.stop, n)
    return _result(model, q, info, markers, w, e)
