"""GOM's problem, built once per model: Eq. (3), its retraction and its normal equations.

A :class:`Problem` holds what depends on the model only: the parameter
columns of each segment, the markers of each subtree, and the model as the
compiled kernel's arrays. Its methods evaluate, for N frames at once
(every array carries the frame axis first):

- :meth:`Problem.objective` and :meth:`Problem.objective_and_noise`: Eq. (3)
  and the size of its rounding error;
- :meth:`Problem.retract`: a step of the solver's increments applied to
  generalised coordinates (multiplicatively on SO(3));
- :meth:`Problem.normal_equations`: JᵀWJ, JᵀWr and the second-order part of
  the Hessian from per-segment marker moments, with no Jacobian formed;
- :meth:`Problem.jacobian` and :meth:`Problem.normal_equations_dense`: the
  explicit Jacobian and the normal equations built from it, the check of
  the moments and the reference solver's derivative.

Increments: the root's three translations (m), then per segment its
joint's rotational DOF (rad) about world axes through its joint centre
(the root's about the lab's axes through its origin).
"""

from __future__ import annotations

from functools import cached_property
from typing import Literal, overload

import numpy as np
from numpy.typing import NDArray

from bonepose.methods.gom.options import NOISE_FACTOR
from bonepose.model import Coordinates, Model
from bonepose.so3 import cross, finite_points

Array = NDArray[np.float64]

__all__ = ["Problem", "KernelModel"]

#: The model as the compiled kernel's arrays: parent (S,), joint centres
#: (S, 3), axes (S, 3, 3), axis counts (S,), first columns (S,), the
#: ancestor table (S, S), the segment of each marker (M,), the local
#: marker positions (M, 3).
KernelModel = tuple[NDArray, Array, Array, NDArray, NDArray, NDArray, NDArray, Array]


class Problem:
    """Eq. (3) of one model, for any number of frames.

    Attributes
    ----------
    model : Model
    cols : list of slice
        The parameter columns of each segment (the root: 3 translations,
        then its 3 rotations).
    n_params : int
        P, the number of increments.
    subtrees : list of (k,) int arrays
        Per segment, the indices of the markers on it and on every segment
        below it.
    kernel_model : KernelModel or None
        The model as the compiled kernel's arrays, or None where a joint's
        axes are not constant (the kernel cannot take it).
    """

    def __init__(self, model: Model) -> None:
        self.model = model
        cols = []
        start = 0
        for i, s in enumerate(model.segments):
            d = s.joint.n_dof + (3 if i == 0 else 0)
            cols.append(slice(start, start + d))
            start += d
        self.cols: list[slice] = cols
        self.n_params: int = start
        self.parent: list[int] = model.parent_index()
        self.subtree_segments: list[list[int]] = [model.subtree(i) for i in range(model.n_segments)]

    @cached_property
    def subtrees(self) -> list[NDArray]:
        """Per segment, the indices of the markers on it and below it (the numpy path's; the kernels take moments)."""
        seg = self.model.marker_segment
        return [np.flatnonzero(np.isin(seg, sub)) for sub in self.subtree_segments]

    # ---- the objective ---------------------------------------------------
    def objective(self, q: Coordinates, markers: Array, w: Array) -> Array:
        """Eq. (3) per frame: sum of weighted squared marker distances, (N,)."""
        return self.objective_and_noise(q, markers, w)[0]

    def objective_and_noise(self, q: Coordinates, markers: Array, w: Array) -> tuple[Array, Array]:
        """Eq. (3) per frame (N,), and the size of its rounding error (N,).

        A residual ``r = x − y`` of a few mm between positions of about 1 m
        keeps only ~13 significant digits, so the cost is noise below about
        ``Σ w 2|r| ε (|x| + |y|)``: a step that changes it by less cannot be
        judged from the cost. (The gradient has no such cancellation.)
        """
        model = self.model
        x = model.markers(model.forward(q))
        present = finite_points(markers)
        y = np.where(present[..., None], markers, 0.0)
        r = np.where(present[..., None], x - y, 0.0)
        wm = np.where(present, w, 0.0)
        cost = np.sum(wm * np.sum(r * r, axis=-1), axis=1)
        noise = (
            NOISE_FACTOR
            * np.finfo(float).eps
            * np.sum(wm * np.sum(np.abs(r) * (np.abs(x) + np.abs(y)), axis=-1), axis=1)
        )
        return cost, noise

    # ---- moving ----------------------------------------------------------
    def retract(self, q: Coordinates, delta: Array) -> Coordinates:
        """``q`` moved by the increments ``delta`` (N, P)."""
        rot = q.rotations.copy()
        root = q.root_position + delta[:, 0:3]
        for i, s in enumerate(self.model.segments):
            d = delta[:, self.cols[i]]
            if i == 0:
                d = d[:, 3:]
            rot[:, i] = s.joint.retract(q.rotations[:, i], d)
        return Coordinates(root_position=root, rotations=rot)

    # ---- derivatives -----------------------------------------------------
    @overload
    def normal_equations(
        self, q: Coordinates, markers: Array, w: Array, newton: Literal[False] = False
    ) -> tuple[Array, Array, Array]: ...
    @overload
    def normal_equations(
        self, q: Coordinates, markers: Array, w: Array, newton: Literal[True]
    ) -> tuple[Array, Array, Array, Array]: ...
    def normal_equations(
        self, q: Coordinates, markers: Array, w: Array, newton: bool = False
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
        the number of markers. :meth:`normal_equations_dense` builds J and is
        the check of this one.
        """
        model, cols = self.model, self.cols
        poses = model.forward(q)
        x = model.markers(poses)
        n = x.shape[0]
        P = self.n_params
        present = finite_points(markers)
        wm = np.where(present, w, 0.0)
        r = np.where(present[..., None], x - np.where(present[..., None], markers, 0.0), 0.0)
        S = model.n_segments
        par = self.parent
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
            ps[i] = cross(wx, rk).sum(axis=1)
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
        inside = [set(sub) for sub in self.subtree_segments]
        for a in range(S):
            Aa, ca, sa = axes[a], pivots[a], rcols[a]
            lever = m1[a] - W[a][:, None] * ca
            # translation-rotation block: sum w (a x (x - c)) = -[m - W c]_x A
            Hta = -cross(lever[:, :, None], Aa, axis=1)
            H[:, 0:3, sa] = Hta
            H[:, sa, 0:3] = Hta.transpose(0, 2, 1)
            g[:, sa] = np.einsum("nij,ni->nj", Aa, ps[a] - cross(ca, qs[a]))
            for b in range(a, S):
                if b not in inside[a]:
                    continue
                B = _cross_matrix_sum(W[b], m1[b], M2[b], ca, pivots[b])
                Hab = Aa.transpose(0, 2, 1) @ B @ axes[b]
                H[:, sa, rcols[b]] = Hab
                if b != a:
                    H[:, rcols[b], sa] = Hab.transpose(0, 2, 1)
                if Nm is not None and Hs is not None:
                    cb = pivots[b]
                    G = Nm[b] - cb[:, :, None] * qs[b][:, None, :]
                    G = G - (np.trace(Nm[b], axis1=1, axis2=2) - np.einsum("ni,ni->n", cb, qs[b]))[
                        :, None, None
                    ] * np.eye(3)
                    K = Aa.transpose(0, 2, 1) @ G @ axes[b]
                    if b == a:
                        Hs[:, sa, sa] = 0.5 * (K + K.transpose(0, 2, 1))
                    else:
                        Hs[:, sa, rcols[b]] = K
                        Hs[:, rcols[b], sa] = K.transpose(0, 2, 1)
        cost = np.einsum("nk,nk->n", wm, np.einsum("nki,nki->nk", r, r))
        if newton and Hs is not None:
            return H, g, cost, Hs
        return H, g, cost

    def jacobian(self, q: Coordinates) -> Array:
        """The explicit Jacobian (N, M, 3, P) of the model markers in the solver's increments."""
        model, cols = self.model, self.cols
        poses = model.forward(q)
        x = model.markers(poses)
        n, m, _ = x.shape
        J = np.zeros((n, m, 3, self.n_params))
        J[:, :, 0, 0] = 1.0
        J[:, :, 1, 1] = 1.0
        J[:, :, 2, 2] = 1.0
        par = self.parent
        for i, s in enumerate(model.segments):
            sub = self.subtrees[i]
            if i == 0:
                A = np.broadcast_to(np.eye(3), (n, 3, 3))
                first = cols[0].start + 3
            else:
                A = poses.R[:, par[i]] @ s.joint.axes(q.rotations[:, i])
                first = cols[i].start
            lever = x[:, sub] - poses.p[:, i][:, None, :]
            d = A.shape[-1]
            J[:, sub, :, first : first + d] = np.stack([cross(A[:, None, :, k], lever) for k in range(d)], axis=-1)
        return J

    def normal_equations_dense(self, q: Coordinates, markers: Array, w: Array) -> tuple[Array, Array, Array]:
        """Gauss–Newton H (N, P, P), gradient g (N, P), cost (N,), from the explicit Jacobian (the check)."""
        model = self.model
        x = model.markers(model.forward(q))
        n, m, _ = x.shape
        present = finite_points(markers)
        wm = np.where(present, w, 0.0)
        r = np.where(present[..., None], x - np.where(present[..., None], markers, 0.0), 0.0)
        Jf = self.jacobian(q).reshape(n, 3 * m, self.n_params)
        w3 = np.repeat(wm, 3, axis=1)
        rf = r.reshape(n, 3 * m)
        JwT = (Jf * w3[:, :, None]).transpose(0, 2, 1)  # a three-operand einsum is ~5x slower than matmul here
        H = JwT @ Jf
        g = (JwT @ rf[:, :, None])[:, :, 0]
        cost = np.einsum("nk,nk->n", w3, rf * rf)
        return H, g, cost

    # ---- the compiled kernel's view --------------------------------------
    @cached_property
    def kernel_model(self) -> KernelModel | None:
        """The model as the compiled kernel's arrays, or None where a joint's axes are not constant."""
        model = self.model
        S = model.n_segments
        par = np.array(self.parent, dtype=np.int64)
        jc = np.array([s.joint_centre for s in model.segments], dtype=float).reshape(S, 3)
        axes = np.zeros((S, 3, 3))
        naxes = np.zeros(S, dtype=np.int64)
        col = np.zeros(S, dtype=np.int64)
        for i, seg in enumerate(model.segments):
            a = seg.joint.constant_axes()
            if a is None:
                return None
            d = a.shape[-1]
            axes[i, :, :d] = a
            naxes[i] = d
            col[i] = self.cols[i].start + (3 if i == 0 else 0)
        anc = np.zeros((S, S), dtype=np.bool_)
        for i in range(S):
            anc[i, self.subtree_segments[i]] = True
        local = np.ascontiguousarray(model.marker_local, dtype=float)
        return par, jc, axes, naxes, col, anc, np.ascontiguousarray(model.marker_segment), local


def _cross_matrix_sum(W: Array, m: Array, M: Array, ca: Array, cb: Array) -> Array:
    """sum_k w_k [x_k - ca]_x^T [x_k - cb]_x (N, 3, 3) from the moments W (N,), m (N, 3), M (N, 3, 3)."""
    dot = (
        np.trace(M, axis1=1, axis2=2)
        - np.einsum("ni,ni->n", m, cb)
        - np.einsum("ni,ni->n", ca, m)
        + W * np.einsum("ni,ni->n", ca, cb)
    )
    outer = (
        M
        - m[:, :, None] * ca[:, None, :]
        - cb[:, :, None] * m[:, None, :]
        + W[:, None, None] * cb[:, :, None] * ca[:, None, :]
    )
    return dot[:, None, None] * np.eye(3) - outer
