"""Rotation helpers batched over leading axes.

Everything here takes and returns arrays whose trailing axes are the
geometric ones ((..., 3) vectors, (..., 3, 3) matrices); any number of
leading axes (frames, segments, ...) is carried through unchanged.
Rotations are proper orthogonal matrices mapping child coordinates to
parent (or lab) coordinates: ``x_parent = R @ x_child``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

__all__ = [
    "skew",
    "exp_so3",
    "rigid_fit",
    "normalize",
    "frame_from_axes",
    "finite_points",
    "compose",
    "rotate",
    "cross",
]


def finite_points(v: Array) -> NDArray[np.bool_]:
    """(...,) True where every coordinate of the points ``v`` (..., 3) is finite (NaN marks a missing marker).

    ``np.all(np.isfinite(v), axis=-1)``, five times faster: numpy's reduction over a last axis of three is slow.
    """
    f = np.isfinite(v)
    if f.shape[-1] != 3:
        return np.asarray(f.all(axis=-1))
    return f[..., 0] & f[..., 1] & f[..., 2]


def compose(A: Array, B: Array) -> Array:
    """The products ``A @ B`` of (..., 3, 3) matrices (leading axes broadcast), written out: each entry (a0 b0 + a1 b1) + a2 b2.

    Not numpy's matmul, which hands every 3x3 product to BLAS: OpenBLAS serialises such small calls across
    threads (two threads composing 10,000 frames each took longer than one thread doing both), and rounds
    with fused multiply-adds where the CPU has them, so its bits depend on the machine. These are plain
    IEEE products and sums, the same on every machine.
    """
    return A[..., :, 0:1] * B[..., 0:1, :] + A[..., :, 1:2] * B[..., 1:2, :] + A[..., :, 2:3] * B[..., 2:3, :]


def rotate(R: Array, v: Array) -> Array:
    """``R @ v`` for (..., 3, 3) matrices and (..., 3) vectors (leading axes broadcast), written out as :func:`compose`."""
    v = np.asarray(v, dtype=float)
    return R[..., :, 0] * v[..., None, 0] + R[..., :, 1] * v[..., None, 1] + R[..., :, 2] * v[..., None, 2]


def cross(a: Array, b: Array, axis: int = -1) -> Array:
    """The cross products ``a x b`` of 3-vectors along ``axis`` (other axes broadcast): numpy's ``np.cross``,
    the same products and differences in the same order (so the same bits), without its argument handling,
    which costs more than the products themselves on the few-frame arrays of a model's checks."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if axis != -1:
        a, b = np.moveaxis(a, axis, -1), np.moveaxis(b, axis, -1)
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    c = np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)
    return c if axis == -1 else np.moveaxis(c, -1, axis)


def skew(v: Array) -> Array:
    """Cross-product matrices ``[v]_x`` of shape (..., 3, 3) for ``v`` (..., 3)."""
    v = np.asarray(v, dtype=float)
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1] = -v[..., 2]
    out[..., 0, 2] = v[..., 1]
    out[..., 1, 0] = v[..., 2]
    out[..., 1, 2] = -v[..., 0]
    out[..., 2, 0] = -v[..., 1]
    out[..., 2, 1] = v[..., 0]
    return out


def exp_so3(w: Array) -> Array:
    """Rotation matrices (..., 3, 3) of rotation vectors ``w`` (..., 3), in rad.

    Rodrigues' formula, with the series expansion near zero so that the
    result is smooth (and exactly the identity) at ``w = 0``.

    Examples
    --------
    >>> import numpy as np
    >>> exp_so3(np.array([0.0, 0.0, np.pi / 2])).round(12) + 0.0
    array([[ 0., -1.,  0.],
           [ 1.,  0.,  0.],
           [ 0.,  0.,  1.]])
    >>> exp_so3(np.zeros((4, 3))).shape
    (4, 3, 3)
    """
    w = np.asarray(w, dtype=float)
    theta2 = np.einsum("...i,...i->...", w, w)
    theta = np.sqrt(theta2)
    small = theta < 1e-6
    safe = np.where(small, 1.0, theta)
    a = np.where(small, 1.0 - theta2 / 6.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - theta2 / 24.0, (1.0 - np.cos(safe)) / (safe * safe))
    K = skew(w)
    eye = np.broadcast_to(np.eye(3), K.shape)
    return eye + a[..., None, None] * K + b[..., None, None] * (K @ K)


def normalize(v: Array) -> Array:
    """Unit vectors along ``v`` (..., 3); a zero vector gives NaN."""
    v = np.asarray(v, dtype=float)
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return v / np.where(n == 0.0, np.nan, n)


def frame_from_axes(primary: Array, secondary: Array, order: str) -> Array:
    """Orthonormal frames (..., 3, 3) from two direction vectors (..., 3).

    ``order`` names the axis taken exactly along ``primary`` and the axis
    kept in the plane of ``primary`` and ``secondary``, e.g. ``"zx"``: Z is
    along ``primary``, X is the part of ``secondary`` orthogonal to it, and Y
    completes a right-handed frame. Columns of the result are the X, Y and Z
    axes in the coordinates of the inputs.
    """
    idx = {"x": 0, "y": 1, "z": 2}
    i, j = idx[order[0]], idx[order[1]]
    k = 3 - i - j
    a = normalize(primary)
    s = np.asarray(secondary, dtype=float)
    b = normalize(s - np.einsum("...i,...i->...", s, a)[..., None] * a)
    # right-handed: e_k = e_i x e_j when (i, j, k) is cyclic, else e_j x e_i
    c = cross(a, b) if (j - i) % 3 == 1 else cross(b, a)
    out = np.empty(a.shape[:-1] + (3, 3))
    out[..., :, i] = a
    out[..., :, j] = b
    out[..., :, k] = c
    return out


def rigid_fit(
    local: Array,
    measured: Array,
    weights: Array | None = None,
) -> tuple[Array, Array, Array]:
    """Least-squares rigid transform of a marker array, batched over frames.

    Solves Eq. (1)-(2) of Lu & O'Connor (1999) by SVD (Söderkvist & Wedin
    1993; Challis 1995): ``min sum_i w_i |R x_i + v - y_i|^2`` with
    ``R^T R = I``, ``det R = +1``.

    Parameters
    ----------
    local : (m, 3) array, m
        Marker positions in the segment frame (the reference array, P*).
    measured : (N, m, 3) array, m
        Measured positions; NaN marks a missing marker.
    weights : (N, m) or (m,) array, optional
        Non-negative marker weights; missing markers get weight 0.

    Returns
    -------
    R : (N, 3, 3) array
        Segment-to-lab rotations (NaN where fewer than three markers, or
        only collinear ones, are present).
    v : (N, 3) array, m
        Segment origins in the lab.
    residual : (N,) array, m^2
        The minimum of the weighted sum of squared distances (the paper's
        segmental residual error ``e``).
    """
    local = np.asarray(local, dtype=float)
    measured = np.asarray(measured, dtype=float)
    n, m, _ = measured.shape
    present = finite_points(measured)
    w = np.ones((n, m)) if weights is None else np.broadcast_to(np.asarray(weights, float), (n, m)).copy()
    w = np.where(present, w, 0.0)
    y = np.where(present[..., None], measured, 0.0)
    wsum = w.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        ybar = np.einsum("nm,nmi->ni", w, y) / wsum[:, None]
        xbar = np.einsum("nm,mi->ni", w, local) / wsum[:, None]
    xc = local[None, :, :] - xbar[:, None, :]
    yc = y - ybar[:, None, :]
    H = np.einsum("nm,nmi,nmj->nij", w, xc, yc)
    U, S, Vt = np.linalg.svd(np.nan_to_num(H))
    d = np.sign(np.linalg.det(Vt.transpose(0, 2, 1) @ U.transpose(0, 2, 1)))
    D = np.zeros((n, 3, 3))
    D[:, 0, 0] = 1.0
    D[:, 1, 1] = 1.0
    D[:, 2, 2] = np.where(d == 0, 1.0, d)
    R = Vt.transpose(0, 2, 1) @ D @ U.transpose(0, 2, 1)
    v = ybar - np.einsum("nij,nj->ni", R, xbar)
    fitted = np.einsum("nij,mj->nmi", R, local) + v[:, None, :]
    residual = np.einsum("nm,nmi->n", w, (fitted - y) ** 2)
    # a frame needs three present markers that are not collinear: the second
    # singular value of the cross-covariance is then clearly non-zero
    scale = np.where(S[:, 0] > 0, S[:, 0], 1.0)
    ok = (present.sum(axis=1) >= 3) & (S[:, 1] > 1e-9 * scale) & (S[:, 0] > 0)
    R[~ok] = np.nan
    v[~ok] = np.nan
    residual[~ok] = np.nan
    return R, v, residual
