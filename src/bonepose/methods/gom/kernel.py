"""GOM's Levenberg–Marquardt iteration compiled with Numba, one frame at a time.

The same algorithm, step for step, as :func:`bonepose.methods.gom.solver.solve_numpy`
(the pure-numpy path, which the tests also run): the normal equations from
per-segment marker moments, the same damping, acceptance and stopping rules.
Compiled, a frame's whole iteration stays in registers and L1 cache; the
numpy path instead pays a few microseconds of dispatch per array operation,
which for the paper's 12 unknowns is most of its time. The two agree to
rounding (the tests pin 1e-9 rad against the ``least_squares`` reference).

A joint here is a constant axis matrix ``A`` (3, d) in the parent frame:
``R_rel <- exp(A δ) R_rel`` (ball: ``A = I``; hinge: its axis). The root
adds three translations in the lab. ``compiled()`` says whether Numba is
importable; ``BONEPOSE_NUMBA=0`` turns it off (:mod:`bonepose.methods.jit`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from bonepose.methods.jit import compiled, njit

__all__ = ["compiled", "solve_frames"]


@njit(cache=True, nogil=True, error_model="numpy")
def _exp(w0: float, w1: float, w2: float, out: NDArray) -> None:
    """Rodrigues' formula into out (3, 3), with the series near zero as in so3.exp_so3."""
    t2 = w0 * w0 + w1 * w1 + w2 * w2
    if t2 < 1e-12:
        a = 1.0 - t2 / 6.0
        b = 0.5 - t2 / 24.0
    else:
        t = math.sqrt(t2)
        a = math.sin(t) / t
        b = (1.0 - math.cos(t)) / t2
    # I + a K + b K K
    out[0, 0] = 1.0 + b * (-w2 * w2 - w1 * w1)
    out[0, 1] = -a * w2 + b * (w0 * w1)
    out[0, 2] = a * w1 + b * (w0 * w2)
    out[1, 0] = a * w2 + b * (w0 * w1)
    out[1, 1] = 1.0 + b * (-w2 * w2 - w0 * w0)
    out[1, 2] = -a * w0 + b * (w1 * w2)
    out[2, 0] = -a * w1 + b * (w0 * w2)
    out[2, 1] = a * w0 + b * (w1 * w2)
    out[2, 2] = 1.0 + b * (-w1 * w1 - w0 * w0)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _transform(R: NDArray, p: NDArray, v: NDArray, out: NDArray) -> None:
    """out = R v + p for one point: R (3, 3), p and v (3,)."""
    for i in range(3):
        out[i] = p[i] + R[i, 0] * v[0] + R[i, 1] * v[1] + R[i, 2] * v[2]


@njit(cache=True, nogil=True, error_model="numpy")
def _forward(Rrel: NDArray, proot: NDArray, parent: NDArray, jc: NDArray, Rw: NDArray, pw: NDArray) -> None:
    S = parent.shape[0]
    for i in range(3):
        pw[0, i] = proot[i]
        for j in range(3):
            Rw[0, i, j] = Rrel[0, i, j]
    for s in range(1, S):
        a = parent[s]
        _transform(Rw[a], pw[a], jc[s], pw[s])
        for i in range(3):
            for j in range(3):
                v = 0.0
                for k in range(3):
                    v += Rw[a, i, k] * Rrel[s, k, j]
                Rw[s, i, j] = v


@njit(cache=True, nogil=True, error_model="numpy")
def _residuals(
    Rw: NDArray,
    pw: NDArray,
    seg_of: NDArray,
    local: NDArray,
    y: NDArray,
    w: NDArray,
    x: NDArray,
    r: NDArray,
    out: NDArray,
) -> None:
    """Model markers x, residuals r = x - y (0 where w = 0); out = (cost, its rounding size / eps)."""
    cost = 0.0
    noise = 0.0
    for k in range(seg_of.shape[0]):
        s = seg_of[k]
        _transform(Rw[s], pw[s], local[k], x[k])
        if w[k] > 0.0:
            c = 0.0
            z = 0.0
            for i in range(3):
                d = x[k, i] - y[k, i]
                r[k, i] = d
                c += d * d
                z += abs(d) * (abs(x[k, i]) + abs(y[k, i]))
            cost += w[k] * c
            noise += w[k] * z
        else:
            r[k, 0] = 0.0
            r[k, 1] = 0.0
            r[k, 2] = 0.0
    out[0] = cost
    out[1] = noise


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _times_axes(B: NDArray, Aw: NDArray, b: int, nb: int, T: NDArray) -> None:
    """T[:, :nb] = B (3, 3) times segment b's world axes Aw[b] (3, nb)."""
    for i in range(3):
        for kk in range(nb):
            T[i, kk] = B[i, 0] * Aw[b, 0, kk] + B[i, 1] * Aw[b, 1, kk] + B[i, 2] * Aw[b, 2, kk]


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _axis_dot(Aw: NDArray, a: int, ka: int, T: NDArray, kb: int) -> float:
    """Segment a's world axis ka dotted with column kb of T: one entry of Aw_aᵀ T."""
    return Aw[a, 0, ka] * T[0, kb] + Aw[a, 1, ka] * T[1, kb] + Aw[a, 2, ka] * T[2, kb]


@njit(cache=True, nogil=True, error_model="numpy")
def _normal_equations(
    Rw: NDArray,
    pw: NDArray,
    parent: NDArray,
    axes: NDArray,
    naxes: NDArray,
    col: NDArray,
    anc: NDArray,
    seg_of: NDArray,
    x: NDArray,
    r: NDArray,
    w: NDArray,
    W: NDArray,
    m1: NDArray,
    M2: NDArray,
    qs: NDArray,
    ps: NDArray,
    Nm: NDArray,
    Aw: NDArray,
    H: NDArray,
    Hs: NDArray,
    g: NDArray,
    B: NDArray,
    T: NDArray,
) -> None:
    S = parent.shape[0]
    P = H.shape[0]
    for s in range(S):
        W[s] = 0.0
        for i in range(3):
            m1[s, i] = 0.0
            qs[s, i] = 0.0
            ps[s, i] = 0.0
            for j in range(3):
                M2[s, i, j] = 0.0
                Nm[s, i, j] = 0.0
    for k in range(seg_of.shape[0]):
        wk = w[k]
        if wk == 0.0:
            continue
        s = seg_of[k]
        W[s] += wk
        x0, x1, x2 = wk * x[k, 0], wk * x[k, 1], wk * x[k, 2]
        m1[s, 0] += x0
        m1[s, 1] += x1
        m1[s, 2] += x2
        for i in range(3):
            wxi = wk * x[k, i]
            for j in range(3):
                M2[s, i, j] += wxi * x[k, j]
                Nm[s, i, j] += wxi * r[k, j]
            qs[s, i] += wk * r[k, i]
        ps[s, 0] += x1 * r[k, 2] - x2 * r[k, 1]
        ps[s, 1] += x2 * r[k, 0] - x0 * r[k, 2]
        ps[s, 2] += x0 * r[k, 1] - x1 * r[k, 0]
    for s in range(S - 1, 0, -1):
        a = parent[s]
        W[a] += W[s]
        for i in range(3):
            m1[a, i] += m1[s, i]
            qs[a, i] += qs[s, i]
            ps[a, i] += ps[s, i]
            for j in range(3):
                M2[a, i, j] += M2[s, i, j]
                Nm[a, i, j] += Nm[s, i, j]
    # world axes of every joint: the parent's rotation times the joint's axes
    for s in range(S):
        a = parent[s]
        for kk in range(naxes[s]):
            for i in range(3):
                if a < 0:
                    Aw[s, i, kk] = axes[s, i, kk]
                else:
                    v = 0.0
                    for j in range(3):
                        v += Rw[a, i, j] * axes[s, j, kk]
                    Aw[s, i, kk] = v
    for i in range(P):
        g[i] = 0.0
        for j in range(P):
            H[i, j] = 0.0
            Hs[i, j] = 0.0
    for i in range(3):
        H[i, i] = W[0]
        g[i] = qs[0, i]
    for a in range(S):
        ca0, ca1, ca2 = pw[a, 0], pw[a, 1], pw[a, 2]
        l0 = m1[a, 0] - W[a] * ca0
        l1 = m1[a, 1] - W[a] * ca1
        l2 = m1[a, 2] - W[a] * ca2
        # p - c x q, for the gradient
        v0 = ps[a, 0] - (ca1 * qs[a, 2] - ca2 * qs[a, 1])
        v1 = ps[a, 1] - (ca2 * qs[a, 0] - ca0 * qs[a, 2])
        v2 = ps[a, 2] - (ca0 * qs[a, 1] - ca1 * qs[a, 0])
        for kk in range(naxes[a]):
            e0, e1, e2 = Aw[a, 0, kk], Aw[a, 1, kk], Aw[a, 2, kk]
            c = col[a] + kk
            # translation-rotation block: -(lever x axis)
            t0 = -(l1 * e2 - l2 * e1)
            t1 = -(l2 * e0 - l0 * e2)
            t2 = -(l0 * e1 - l1 * e0)
            H[0, c] = t0
            H[1, c] = t1
            H[2, c] = t2
            H[c, 0] = t0
            H[c, 1] = t1
            H[c, 2] = t2
            g[c] = e0 * v0 + e1 * v1 + e2 * v2
        for b in range(a, S):
            if not anc[a, b]:
                continue
            cb0, cb1, cb2 = pw[b, 0], pw[b, 1], pw[b, 2]
            Wb = W[b]
            mb0, mb1, mb2 = m1[b, 0], m1[b, 1], m1[b, 2]
            dot = (
                (M2[b, 0, 0] + M2[b, 1, 1] + M2[b, 2, 2])
                - (mb0 * cb0 + mb1 * cb1 + mb2 * cb2)
                - (ca0 * mb0 + ca1 * mb1 + ca2 * mb2)
                + Wb * (ca0 * cb0 + ca1 * cb1 + ca2 * cb2)
            )
            ca = (ca0, ca1, ca2)
            cb = (cb0, cb1, cb2)
            mb = (mb0, mb1, mb2)
            for i in range(3):
                for j in range(3):
                    outer = M2[b, i, j] - mb[i] * ca[j] - cb[i] * mb[j] + Wb * cb[i] * ca[j]
                    B[i, j] = (dot if i == j else 0.0) - outer
            # T = B Aw_b ; H_ab = Aw_a^T T
            _times_axes(B, Aw, b, naxes[b], T)
            for ka in range(naxes[a]):
                for kb in range(naxes[b]):
                    v = _axis_dot(Aw, a, ka, T, kb)
                    H[col[a] + ka, col[b] + kb] = v
                    H[col[b] + kb, col[a] + ka] = v
            # second order: G = N_b - c_b q_b^T - (tr N_b - c_b . q_b) I ; K = Aw_a^T G Aw_b
            qb0, qb1, qb2 = qs[b, 0], qs[b, 1], qs[b, 2]
            qb = (qb0, qb1, qb2)
            tr = Nm[b, 0, 0] + Nm[b, 1, 1] + Nm[b, 2, 2] - (cb0 * qb0 + cb1 * qb1 + cb2 * qb2)
            for i in range(3):
                for j in range(3):
                    B[i, j] = Nm[b, i, j] - cb[i] * qb[j] - (tr if i == j else 0.0)
            _times_axes(B, Aw, b, naxes[b], T)
            for ka in range(naxes[a]):
                for kb in range(naxes[b]):
                    v = _axis_dot(Aw, a, ka, T, kb)
                    if a == b:
                        Hs[col[a] + ka, col[b] + kb] += 0.5 * v
                        Hs[col[b] + kb, col[a] + ka] += 0.5 * v
                    else:
                        Hs[col[a] + ka, col[b] + kb] = v
                        Hs[col[b] + kb, col[a] + ka] = v


@njit(cache=True, nogil=True, error_model="numpy")
def _cholesky_solve(A: NDArray, b: NDArray, L: NDArray, out: NDArray, inv: NDArray) -> bool:
    """Solve A out = b for symmetric positive definite A; False if A is not (``inv``: scratch (n,))."""
    n = A.shape[0]
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return False
        d = 1.0 / math.sqrt(s)
        inv[j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s * d
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * out[k]
        out[i] = s * inv[i]
    for i in range(n - 1, -1, -1):
        s = out[i]
        for k in range(i + 1, n):
            s -= L[k, i] * out[k]
        out[i] = s * inv[i]
    return True


@njit(cache=True, nogil=True, error_model="numpy")
def _retract(
    Rrel: NDArray,
    proot: NDArray,
    delta: NDArray,
    axes: NDArray,
    naxes: NDArray,
    col: NDArray,
    Rout: NDArray,
    pout: NDArray,
    E: NDArray,
) -> None:
    S = Rrel.shape[0]
    for i in range(3):
        pout[i] = proot[i] + delta[i]
    for s in range(S):
        w0 = 0.0
        w1 = 0.0
        w2 = 0.0
        for kk in range(naxes[s]):
            d = delta[col[s] + kk]
            w0 += axes[s, 0, kk] * d
            w1 += axes[s, 1, kk] * d
            w2 += axes[s, 2, kk] * d
        _exp(w0, w1, w2, E)
        for i in range(3):
            for j in range(3):
                Rout[s, i, j] = E[i, 0] * Rrel[s, 0, j] + E[i, 1] * Rrel[s, 1, j] + E[i, 2] * Rrel[s, 2, j]


@njit(cache=True, nogil=True, error_model="numpy")
def solve_frames(
    markers: NDArray,
    weights: NDArray,
    R0: NDArray,
    p0: NDArray,
    parent: NDArray,
    jc: NDArray,
    axes: NDArray,
    naxes: NDArray,
    col: NDArray,
    anc: NDArray,
    seg_of: NDArray,
    local: NDArray,
    max_iter: int,
    xtol: float,
    gtol: float,
    noise_eps: float,
) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray, NDArray]:
    """LM for every frame; returns (R (N, S, 3, 3), p (N, 3), converged, iterations, cost, initial_cost).

    ``weights`` (N, M) must already be 0 where a marker is missing.
    """
    N = markers.shape[0]
    S = parent.shape[0]
    M = seg_of.shape[0]
    P = col[S - 1] + naxes[S - 1]
    R = R0.copy()
    p = p0.copy()
    converged = np.zeros(N, dtype=np.bool_)
    iterations = np.zeros(N, dtype=np.int64)
    cost_out = np.empty(N)
    init_out = np.empty(N)
    Rw = np.empty((S, 3, 3))
    pw = np.empty((S, 3))
    x = np.empty((M, 3))
    r = np.empty((M, 3))
    Rn = np.empty((S, 3, 3))
    pn = np.empty(3)
    W = np.empty(S)
    m1 = np.empty((S, 3))
    M2 = np.empty((S, 3, 3))
    qs = np.empty((S, 3))
    ps = np.empty((S, 3))
    Nm = np.empty((S, 3, 3))
    Aw = np.zeros((S, 3, 3))
    H = np.empty((P, P))
    Hs = np.empty((P, P))
    A = np.empty((P, P))
    L = np.zeros((P, P))
    g = np.empty(P)
    delta = np.empty(P)
    dinv = np.empty(P)
    E = np.empty((3, 3))
    cz = np.empty(2)
    B = np.empty((3, 3))
    T = np.empty((3, 3))
    for n in range(N):
        y = markers[n]
        w = weights[n]
        finite = True
        for s in range(S):
            for i in range(3):
                for j in range(3):
                    if not math.isfinite(R[n, s, i, j]):
                        finite = False
        _forward(R[n], p[n], parent, jc, Rw, pw)
        _residuals(Rw, pw, seg_of, local, y, w, x, r, cz)
        c = cz[0]
        z = cz[1] * noise_eps
        init_out[n] = c
        cost_out[n] = c
        if not (finite and math.isfinite(c)):
            continue
        lam = 1e-3
        for _ in range(max_iter):
            _normal_equations(
                Rw, pw, parent, axes, naxes, col, anc, seg_of, x, r, w, W, m1, M2, qs, ps, Nm, Aw, H, Hs, g, B, T
            )
            dmax = 0.0
            for i in range(P):
                if H[i, i] > dmax:
                    dmax = H[i, i]
            for i in range(P):
                g[i] = -g[i]
            # the Newton step where the damped full Hessian is positive definite, else Gauss-Newton
            for i in range(P):
                for j in range(P):
                    A[i, j] = H[i, j] + Hs[i, j]
                A[i, i] += lam * (H[i, i] + 1e-9 * dmax + 1e-15)
            if not _cholesky_solve(A, g, L, delta, dinv):
                for i in range(P):
                    for j in range(P):
                        A[i, j] = H[i, j]
                    A[i, i] += lam * (H[i, i] + 1e-9 * dmax + 1e-15)
                if not _cholesky_solve(A, g, L, delta, dinv):
                    break
            _retract(R[n], p[n], delta, axes, naxes, col, Rn, pn, E)
            _forward(Rn, pn, parent, jc, Rw, pw)
            _residuals(Rw, pw, seg_of, local, y, w, x, r, cz)
            c_new = cz[0]
            iterations[n] += 1
            accept = c_new <= c + z
            step = 0.0
            grad = 0.0
            for i in range(P):
                step = max(step, abs(delta[i]))
                grad = max(grad, abs(g[i]))
            done = step < xtol or grad <= gtol * max(c, 1e-300) or c == 0.0
            if accept:
                for s in range(S):
                    for i in range(3):
                        for j in range(3):
                            R[n, s, i, j] = Rn[s, i, j]
                for i in range(3):
                    p[n, i] = pn[i]
                c = c_new
                z = cz[1] * noise_eps
                lam = max(lam / 100.0, 1e-12)
            else:
                lam = min(lam * 4.0, 1e12)
            if done:
                converged[n] = True
                break
            if not accept:  # back to the kept point: its model markers and residuals
                _forward(R[n], p[n], parent, jc, Rw, pw)
                _residuals(Rw, pw, seg_of, local, y, w, x, r, cz)
        cost_out[n] = c
    return R, p, converged, iterations, cost_out, init_out
