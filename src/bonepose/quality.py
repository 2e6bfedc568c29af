"""What a reconstruction can be trusted with: determined segments, marker outliers, plausible fits.

- :func:`undetermined_segments`: a segment's pose in a frame is undetermined
  when the markers present in that frame leave a direction of the linked
  model's coordinates free: the Gauss–Newton matrix JᵀJ of Eq. (3), built
  with the present markers only at the calibration posture, has an
  eigenvalue below :data:`RANK_TOL` times the largest of the complete
  marker set, and that eigenvector moves the segment. An undetermined root
  leaves every segment undetermined in the lab. The test depends only on
  which markers are present, so each pattern of presence is tested once.
  GOM carries a segment with one or two markers through its joints; a
  frame without the markers to do so is NaN and flagged, never filled.
- :func:`marker_outliers`: a marker whose residual in a frame exceeds
  ``max(OUTLIER_K × its robust scale, OUTLIER_FLOOR_M)`` is an outlier
  there (the robust scale: 1.4826 × the median absolute residual of that
  marker over the trial). ``bonepose reconstruct`` drops it for that frame,
  solves again and flags the frame.
- :data:`PLAUSIBLE_RMS_M`: a frame whose residual RMS over its present
  markers is above this is not "converged", whatever the solver said: no
  skin artefact moves markers by that much on average.
"""

from __future__ import annotations

import warnings

import numpy as np
from numpy.typing import NDArray

from bonepose.model import Coordinates, Model
from bonepose.so3 import finite_points

__all__ = ["undetermined_segments", "marker_outliers", "residuals", "RANK_TOL", "OUTLIER_K", "OUTLIER_FLOOR_M", "PLAUSIBLE_RMS_M", "implausible"]

#: Relative eigenvalue below which a direction of the coordinates counts as free.
RANK_TOL = 1e-8
#: A direction moves a segment when the segment's share of the (unit) eigenvector is above this.
SHARE_TOL = 1e-3
#: Outlier rule: residual above OUTLIER_K robust scales ...
OUTLIER_K = 6.0
#: ... and above this floor (m), so that a marker that fits to a tenth of a millimetre is not an outlier at 1 mm.
OUTLIER_FLOOR_M = 0.03
#: A frame's residual RMS (m) above which its fit is implausible.
PLAUSIBLE_RMS_M = 0.05


def undetermined_segments(model: Model, present: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """(N, S) True where segment s's pose in frame n is not determined by the markers ``present`` (N, M) there."""
    from bonepose.methods.gom import Problem

    problem = Problem(model)
    S = model.n_segments
    patterns, inverse = _unique_rows(np.asarray(present, dtype=bool))
    q = Coordinates(root_position=np.zeros((1, 3)), rotations=np.broadcast_to(np.eye(3), (1, S, 3, 3)).copy())
    x = model.markers(model.forward(q))[0]
    full = np.ones(len(model.marker_labels), dtype=bool)
    pats = np.vstack([patterns, full[None]])
    y = np.where(pats[..., None], x[None], np.nan)
    qq = Coordinates(root_position=np.zeros((len(pats), 3)), rotations=np.broadcast_to(np.eye(3), (len(pats), S, 3, 3)).copy())
    H, _, _ = problem.normal_equations(qq, y, np.ones(pats.shape))
    lam, vec = np.linalg.eigh(H)
    scale = lam[-1, -1]
    free = lam < RANK_TOL * scale  # (K+1, P)
    share = np.stack([np.sum(vec[:, problem.cols[i], :] ** 2, axis=1) for i in range(S)], axis=1)  # (K+1, S, P)
    und = np.any(free[:, None, :] & (share > SHARE_TOL), axis=2)[:-1]  # (K, S)
    und |= und[:, :1]  # an undetermined root: nothing is placed in the lab
    return und[inverse]


def _unique_rows(present: NDArray[np.bool_]) -> tuple[NDArray[np.bool_], NDArray[np.intp]]:
    """``np.unique(present, axis=0, return_inverse=True)`` for (N, M) booleans: up to 64 markers, each row packed into
    one integer first (the same rows, in the same order: a packed row compares as its booleans do), where numpy's
    row sort took 2 s for 200,000 frames."""
    n, m = present.shape
    if m > 64 or n == 0:
        patterns, inverse = np.unique(present, axis=0, return_inverse=True)
        return patterns, inverse.reshape(-1)
    packed = np.zeros((n, 8), dtype=np.uint8)
    packed[:, : (m + 7) // 8] = np.packbits(present, axis=1)
    _, first, inverse = np.unique(packed.view(">u8").reshape(-1), return_index=True, return_inverse=True)
    return present[first], inverse.reshape(-1)


def residuals(model: Model, poses, markers: NDArray[np.float64]) -> NDArray[np.float64]:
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
    with warnings.catch_warnings():  # a marker never seen has no median: numpy's warning is noise, its count is reported
        warnings.simplefilter("ignore", RuntimeWarning)
        mad = np.nanmedian(np.abs(r), axis=0)
    scale = np.where(np.isfinite(mad), 1.4826 * mad, 0.0)
    limit = np.maximum(OUTLIER_K * scale, OUTLIER_FLOOR_M)
    return np.isfinite(r) & (r > limit[None, :])


def implausible(r: NDArray[np.float64]) -> NDArray[np.bool_]:
    """(N,) True where the residual RMS over present markers exceeds :data:`PLAUSIBLE_RMS_M` (or is not finite)."""
    n = np.sum(np.isfinite(r), axis=1)
    ss = np.nansum(np.where(np.isfinite(r), r * r, 0.0), axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        rms = np.sqrt(ss / np.maximum(n, 1))
    return (n > 0) & ~(rms <= PLAUSIBLE_RMS_M)
