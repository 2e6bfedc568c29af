"""SOM, the segmental optimisation method: a least-squares rigid fit per segment.

Each segment's cluster, as calibrated (P*), is fitted to the measured
markers by SVD (Eq. 1–2 of the paper). Segments are independent, so joints
may dislocate. The minimum of the fit is the segmental residual ``e``
(m², sum of squared distances), which GOM uses for its weights.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from bonepose.methods.base import Reconstruction, cluster_markers
from bonepose.model import Model, Poses
from bonepose.so3 import rigid_fit

__all__ = ["reconstruct", "segment_fits", "segment_fits_compiled"]


def segment_fits(model: Model, markers: NDArray[np.float64]) -> tuple[Poses, NDArray[np.float64]]:
    """SOM poses and residuals (N, S) in m² for (N, M, 3) markers."""
    clusters = cluster_markers(model, markers)
    n = markers.shape[0]
    S = model.n_segments
    R = np.empty((n, S, 3, 3))
    p = np.empty((n, S, 3))
    e = np.empty((n, S))
    for i, (seg, y) in enumerate(zip(model.segments, clusters, strict=True)):
        R[:, i], p[:, i], e[:, i] = rigid_fit(seg.marker_local, y)
    return Poses(R=R, p=p, segments=model.names), e


def reconstruct(model: Model, markers: NDArray[np.float64]) -> Reconstruction:
    """SOM reconstruction of (N, M, 3) markers in ``model.marker_labels`` order."""
    poses, e = segment_fits(model, markers)
    valid = np.all(np.isfinite(e), axis=1)
    return Reconstruction.closed_form("som", poses, markers, valid, e.sum(axis=1), {"som_residual": e})


def _compiled_fits(backend: str) -> Callable[..., Any] | None:
    """The compiled QCP that ``backend`` asks for ("auto": C, else Numba), or None (the SVD serves)."""
    from bonepose.methods import native  # the compiled kernels on first use: Numba's import costs a second

    which = native.compiled_backend(backend, strict=False)
    if which == "c":
        return native.segment_fits
    if which == "numba":
        from bonepose.methods import som_kernel  # the compiled kernels on first use: Numba's import costs a second

        return som_kernel.segment_fits
    return None


def segment_fits_compiled(
    model: Model, markers: NDArray[np.float64], backend: str = "auto"
) -> tuple[Poses, NDArray[np.float64]] | None:
    """:func:`segment_fits` by the compiled QCP, or None where it cannot serve.

    The QCP is C's (:mod:`.native`) or Numba's (:mod:`.som_kernel`), as
    ``backend`` says (GOM's backends; "auto" takes C, else Numba; the two
    give the same bits). It serves complete trials (no missing marker) of
    models whose every cluster has three markers, with a kernel available;
    elsewhere, and where a fit is undefined (a degenerate cluster), the
    caller takes the SVD.
    """
    counts = np.array([len(s.markers) for s in model.segments], dtype=np.int64)
    if counts.min() < 3 or not np.all(np.isfinite(markers)):
        return None
    fits = _compiled_fits(backend)
    if fits is None:
        return None
    first = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
    R, p, e = fits(np.ascontiguousarray(markers, dtype=float), np.ascontiguousarray(model.marker_local), first, counts)
    if not np.all(np.isfinite(e)):
        return None
    return Poses(R=R, p=p, segments=model.names), e
