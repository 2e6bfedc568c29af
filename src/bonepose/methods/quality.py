"""How well a reconstruction fits its markers: residuals, marker outliers, plausible fits.

- :func:`residuals`: each marker's distance (m) from where the model puts it at the poses.
- :func:`marker_outliers`: a marker whose residual in a frame exceeds
  ``max(OUTLIER_K × its robust scale, OUTLIER_FLOOR_M)`` is an outlier
  there (the robust scale: 1.4826 × the median absolute residual of that
  marker over the trial), and it stays one, with hysteresis, over the
  frames next to those where its residual stays above
  :data:`OUTLIER_RELEASE` of that limit: a marker pulled off by a ghost or a
  swap is not taken back while it is still off (it was taken back one frame
  after it fell under the limit, and the knee jumped 3.8°).
  :func:`drop_outliers` drops it for those frames and solves the trial
  again: the policy of the methods whose registry row says
  ``outliers="drop"`` (GOM), wherever they are run by name.
- :data:`PLAUSIBLE_RMS_M`: a frame whose residual RMS over its present
  markers is above this is not "converged", whatever the solver said: no
  skin artefact moves markers by that much on average.
- :func:`deformed`: a frame where two markers of one segment are
  :data:`CLUSTER_DEFORMATION_M` nearer or farther apart than in the model
  (a cluster collapsed to one point, a swap, a ghost): the rigid segment
  cannot be placed from them, whatever the residuals say.

Whether the markers present determine a segment's pose at all is
:mod:`bonepose.methods.checks`.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from bonepose.methods.base import Reconstruction
from bonepose.model import Model, Poses
from bonepose.so3 import finite_points

__all__ = [
    "marker_outliers",
    "drop_outliers",
    "residuals",
    "OUTLIER_K",
    "OUTLIER_FLOOR_M",
    "OUTLIER_RELEASE",
    "PLAUSIBLE_RMS_M",
    "implausible",
    "CLUSTER_DEFORMATION_M",
    "deformed",
]

#: Outlier rule: residual above OUTLIER_K robust scales ...
OUTLIER_K = 6.0
#: ... and above this floor (m), so that a marker that fits to a tenth of a millimetre is not an outlier at 1 mm.
OUTLIER_FLOOR_M = 0.03
#: Hysteresis: an outlier stays one over the neighbouring frames whose residual is above this fraction of the limit.
OUTLIER_RELEASE = 0.5
#: A change (m) in the distance between two markers of one segment, from the model's, that no skin artefact makes.
CLUSTER_DEFORMATION_M = 0.05
#: A frame's residual RMS (m) above which its fit is implausible.
PLAUSIBLE_RMS_M = 0.05


def residuals(model: Model, poses: Poses, markers: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N, M) distance in m of each measured marker from the model's, NaN where the marker is missing."""
    n = markers.shape[0]
    out = np.empty(markers.shape[:2])
    step = 20_000  # in blocks of frames, so a long trial needs no (N, M, 3) temporaries
    for a in range(0, n, step):
        sl = slice(a, min(a + step, n))
        part = type(poses)(R=poses.R[sl], p=poses.p[sl], segments=poses.segments)
        y = markers[sl]
        d = np.linalg.norm(model.markers(part) - y, axis=-1)
        out[sl] = np.where(finite_points(y), d, np.nan)
    return out


def marker_outliers(r: NDArray[np.float64]) -> NDArray[np.bool_]:
    """(N, M) True where a residual (N, M) m is an outlier by the rule of the module."""
    with (
        warnings.catch_warnings()
    ):  # a marker never seen has no median: numpy's warning is noise, its count is reported
        warnings.simplefilter("ignore", RuntimeWarning)
        mad = np.nanmedian(np.abs(r), axis=0)
    scale = np.where(np.isfinite(mad), 1.4826 * mad, 0.0)
    limit = np.maximum(OUTLIER_K * scale, OUTLIER_FLOOR_M)
    strong = np.isfinite(r) & (r > limit[None, :])
    if not strong.any():
        return strong
    # hysteresis: the runs of frames above the release level that hold an outlier are outliers throughout
    high = np.isfinite(r) & (r > OUTLIER_RELEASE * limit[None, :])
    starts = high & ~np.vstack([np.zeros((1, r.shape[1]), dtype=bool), high[:-1]])
    run = np.cumsum(starts, axis=0) * high  # each column's runs numbered from 1, 0 outside them
    ids = run + (np.arange(r.shape[1]) * (r.shape[0] + 1))[None, :]  # unique over columns
    held = np.zeros(r.size + r.shape[1] + 1, dtype=bool)
    held[ids[strong]] = True
    return high & held[ids] & (run > 0)


def drop_outliers(
    model: Model,
    trials: list[NDArray[np.float64]],
    recs: list[Reconstruction],
    solve: Callable[[list[NDArray[np.float64]]], list[Reconstruction]],
) -> tuple[list[Reconstruction], list[NDArray[np.bool_]]]:
    """The outlier rule over solved trials: each trial with an outlier (:func:`marker_outliers`) solved again without it.

    ``trials`` are (N_k, M, 3) markers (m), ``recs`` their results, ``solve`` the method on a list of trials. The
    trials with outliers are solved again in one call, their outlying samples NaN; the others keep their
    result. Returns the results and each trial's (N_k, M) outlier mask.
    """
    masks = [marker_outliers(residuals(rec.model or model, rec.poses, m)) for m, rec in zip(trials, recs, strict=True)]
    again = [k for k, mask in enumerate(masks) if mask.any()]
    out = list(recs)
    if again:
        for k, rec in zip(again, solve([np.where(masks[k][..., None], np.nan, trials[k]) for k in again]), strict=True):
            out[k] = rec
    return out, masks


def implausible(r: NDArray[np.float64]) -> NDArray[np.bool_]:
    """(N,) True where the residual RMS over present markers exceeds :data:`PLAUSIBLE_RMS_M` (or is not finite)."""
    n = np.sum(np.isfinite(r), axis=1)
    ss = np.nansum(np.where(np.isfinite(r), r * r, 0.0), axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        rms = np.sqrt(ss / np.maximum(n, 1))
    return (n > 0) & ~(rms <= PLAUSIBLE_RMS_M)


def deformed(model: Model, markers: NDArray[np.float64]) -> NDArray[np.bool_]:
    """(N,) True where two present markers (N, M, 3) m of one segment are more than :data:`CLUSTER_DEFORMATION_M` nearer
    or farther apart than the model puts them."""
    out = np.zeros(markers.shape[0], dtype=bool)
    seg = model.marker_segment
    for i, s in enumerate(model.segments):
        idx = np.flatnonzero(seg == i)
        for a in range(len(idx)):  # the pairs of one segment's markers: a few per segment
            for b in range(a + 1, len(idx)):
                rest = float(np.linalg.norm(s.marker_local[a] - s.marker_local[b]))
                d = np.linalg.norm(markers[:, idx[a]] - markers[:, idx[b]], axis=-1)
                out |= np.isfinite(d) & (np.abs(d - rest) > CLUSTER_DEFORMATION_M)
    return out
