"""SOM's rigid fit compiled with Numba: QCP (Theobald 2005; Liu et al. 2010).

Horn's quaternion formulation of the least-squares rigid fit of a cluster,
with the largest eigenvalue found by Newton's method on the characteristic
polynomial, one frame and segment at a time. It gives the same fit as the
SVD of :func:`bonepose.so3.rigid_fit` to rounding, at a fraction of its
per-call cost; GOM uses it for its start (:mod:`bonepose.methods.gom.initial`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from bonepose.methods.jit import compiled, njit

__all__ = ["compiled", "segment_fits"]


@njit(cache=True, nogil=True, error_model="numpy")
def _det3(
    a00: float, a01: float, a02: float, a10: float, a11: float, a12: float, a20: float, a21: float, a22: float
) -> float:
    return a00 * (a11 * a22 - a12 * a21) - a01 * (a10 * a22 - a12 * a20) + a02 * (a10 * a21 - a11 * a20)


@njit(cache=True, nogil=True, error_model="numpy")
def _minor(A: NDArray, i: int, j: int) -> float:
    """Determinant of the 3x3 minor of the 4x4 A without row i and column j."""
    r0 = 1 if i == 0 else 0
    r1 = 2 if i <= 1 else 1
    r2 = 3 if i <= 2 else 2
    k0 = 1 if j == 0 else 0
    k1 = 2 if j <= 1 else 1
    k2 = 3 if j <= 2 else 2
    return _det3(A[r0, k0], A[r0, k1], A[r0, k2], A[r1, k0], A[r1, k1], A[r1, k2], A[r2, k0], A[r2, k1], A[r2, k2])


@njit(cache=True, nogil=True, error_model="numpy")
def _qcp(local: NDArray, y: NDArray, R: NDArray, v: NDArray, K: NDArray, A: NDArray, S: NDArray) -> float:
    """Least-squares rigid fit y ≈ R x + v of one cluster by Horn's quaternion, λmax by Newton (QCP).

    ``local`` (m, 3), ``y`` (m, 3), all present. Writes R and v; returns the
    residual Σ|R x + v − y|² (m²), or NaN where the rotation is not defined
    (a degenerate, e.g. collinear, cluster). Theobald (2005), Liu et al. (2010).
    """
    m = local.shape[0]
    xb0 = xb1 = xb2 = yb0 = yb1 = yb2 = 0.0
    for k in range(m):
        xb0 += local[k, 0]
        xb1 += local[k, 1]
        xb2 += local[k, 2]
        yb0 += y[k, 0]
        yb1 += y[k, 1]
        yb2 += y[k, 2]
    xb = (xb0 / m, xb1 / m, xb2 / m)
    yb = (yb0 / m, yb1 / m, yb2 / m)
    for i in range(3):
        for j in range(3):
            S[i, j] = 0.0
    G = 0.0
    for k in range(m):
        for i in range(3):
            xi = local[k, i] - xb[i]
            G += xi * xi
            yi = y[k, i] - yb[i]
            G += yi * yi
            for j in range(3):
                S[i, j] += xi * (y[k, j] - yb[j])
    Sxx, Sxy, Sxz = S[0, 0], S[0, 1], S[0, 2]
    Syx, Syy, Syz = S[1, 0], S[1, 1], S[1, 2]
    Szx, Szy, Szz = S[2, 0], S[2, 1], S[2, 2]
    K[0, 0] = Sxx + Syy + Szz
    K[0, 1] = Syz - Szy
    K[0, 2] = Szx - Sxz
    K[0, 3] = Sxy - Syx
    K[1, 1] = Sxx - Syy - Szz
    K[1, 2] = Sxy + Syx
    K[1, 3] = Szx + Sxz
    K[2, 2] = -Sxx + Syy - Szz
    K[2, 3] = Syz + Szy
    K[3, 3] = -Sxx - Syy + Szz
    for i in range(4):
        for j in range(i):
            K[i, j] = K[j, i]
    # characteristic polynomial λ^4 + c2 λ^2 + c1 λ + c0 (K is traceless)
    c2 = 0.0
    for i in range(3):
        for j in range(3):
            c2 += S[i, j] * S[i, j]
    c2 *= -2.0
    c1 = -8.0 * _det3(Sxx, Sxy, Sxz, Syx, Syy, Syz, Szx, Szy, Szz)
    c0 = 0.0
    for j in range(4):  # det K by cofactors along row 0
        c0 += (1.0 if j % 2 == 0 else -1.0) * K[0, j] * _minor(K, 0, j)
    lam = 0.5 * G
    for _ in range(50):
        l2 = lam * lam
        f = (l2 + c2) * l2 + c1 * lam + c0
        df = 4.0 * l2 * lam + 2.0 * c2 * lam + c1
        if df == 0.0:
            break
        new = lam - f / df
        if abs(new - lam) <= 1e-15 * abs(new):
            lam = new
            break
        lam = new
    e = G - 2.0 * lam
    if e < 0.0:
        e = 0.0
    # eigenvector: the largest column of adj(K − λI)
    for i in range(4):
        for j in range(4):
            A[i, j] = K[i, j] - (lam if i == j else 0.0)
    best = -1.0
    q0 = q1 = q2 = q3 = 0.0
    for j in range(4):  # adj(A) is symmetric: its column j is the cofactors of row j
        a0 = _minor(A, j, 0) * (1.0 if j % 2 == 0 else -1.0)
        a1 = -_minor(A, j, 1) * (1.0 if j % 2 == 0 else -1.0)
        a2 = _minor(A, j, 2) * (1.0 if j % 2 == 0 else -1.0)
        a3 = -_minor(A, j, 3) * (1.0 if j % 2 == 0 else -1.0)
        nrm = a0 * a0 + a1 * a1 + a2 * a2 + a3 * a3
        if nrm > best:
            best = nrm
            q0, q1, q2, q3 = a0, a1, a2, a3
    scale = 0.5 * G
    if not (best > (1e-9 * scale * scale * scale) ** 2):
        for i in range(3):
            v[i] = np.nan
            for j in range(3):
                R[i, j] = np.nan
        return np.nan
    n = math.sqrt(best)
    q0, q1, q2, q3 = q0 / n, q1 / n, q2 / n, q3 / n
    R[0, 0] = q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3
    R[0, 1] = 2.0 * (q1 * q2 - q0 * q3)
    R[0, 2] = 2.0 * (q1 * q3 + q0 * q2)
    R[1, 0] = 2.0 * (q1 * q2 + q0 * q3)
    R[1, 1] = q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3
    R[1, 2] = 2.0 * (q2 * q3 - q0 * q1)
    R[2, 0] = 2.0 * (q1 * q3 - q0 * q2)
    R[2, 1] = 2.0 * (q2 * q3 + q0 * q1)
    R[2, 2] = q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3
    for i in range(3):
        v[i] = yb[i] - (R[i, 0] * xb[0] + R[i, 1] * xb[1] + R[i, 2] * xb[2])
    return e


@njit(cache=True, nogil=True, error_model="numpy")
def segment_fits(markers: NDArray, local: NDArray, first: NDArray, count: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """SOM of every segment in every frame: R (N, S, 3, 3), p (N, S, 3), residual e (N, S) in m².

    ``first``/``count`` (S,) locate each segment's markers; every marker must be present.
    """
    N = markers.shape[0]
    S = first.shape[0]
    R = np.empty((N, S, 3, 3))
    p = np.empty((N, S, 3))
    e = np.empty((N, S))
    K = np.empty((4, 4))
    A = np.empty((4, 4))
    C = np.empty((3, 3))
    for n in range(N):
        for s in range(S):
            a = first[s]
            b = a + count[s]
            e[n, s] = _qcp(local[a:b], markers[n, a:b], R[n, s], p[n, s], K, A, C)
    return R, p, e
