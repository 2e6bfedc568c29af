"""Can the markers place the model's segments? The checks before and after a solve.

- :func:`check_clusters`: a per-segment method (DM, SOM, TA, BA) needs three
  non-collinear markers on every segment; refused by name otherwise.
- :func:`check_determined`: a model whose clusters cannot place a segment even
  with every marker present and the joints holding is refused (run after
  calibrating a user's marker set).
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
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from bonepose.exceptions import InputError
from bonepose.methods.gom import Problem
from bonepose.methods.registry import spec
from bonepose.model import Coordinates, Model, Segment

__all__ = ["check_determined", "PLANE_SPREAD_M", "RANK_TOL", "SHARE_TOL", "undetermined_segments", "check_clusters"]


#: A cluster spans a plane when its markers' second singular value about their centroid is above this (m). Such a
#: cluster places its segment alone, so the rank test (:data:`RANK_TOL`) has nothing to refuse; real
#: clusters spread 3 cm or more. A test checks the two agree on clusters squashed flat to just over this spread.
PLANE_SPREAD_M = 0.01


def _spans_a_plane(seg: Segment) -> bool:
    """True where the segment has three cluster markers or more, not all near a line."""
    return len(seg.markers) >= 3 and bool(seg.cluster_spread()[1] > PLANE_SPREAD_M)


def check_determined(model: Model, source: str) -> None:
    """Refuse a model whose clusters cannot place a segment even with every marker present and the joints holding.

    A segment whose own markers span a plane (:data:`PLANE_SPREAD_M`) is placed by them alone, whatever its joint;
    where every segment's do, nothing is left to examine. Otherwise the rank of the normal equations decides
    (:func:`undetermined_segments`), joints included.
    """

    if all(_spans_a_plane(s) for s in model.segments):
        return
    und = undetermined_segments(model, np.ones((1, len(model.marker_labels)), dtype=bool))[0]
    for i in np.flatnonzero(und):
        s = model.segments[i]
        raise InputError(
            source,
            f"segment {s.name}",
            f"its {len(s.markers)} cluster marker(s) {', '.join(s.markers)} cannot place it, even through its joints: add markers to it or to its neighbours",
        )


#: Relative eigenvalue below which a direction of the coordinates counts as free.
RANK_TOL = 1e-8


#: A direction moves a segment when the segment's share of the (unit) eigenvector is above this.
SHARE_TOL = 1e-3


def undetermined_segments(model: Model, present: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """(N, S) True where segment s's pose in frame n is not determined by the markers ``present`` (N, M) there."""

    problem = Problem(model)
    S = model.n_segments
    patterns, inverse = _unique_rows(np.asarray(present, dtype=bool))
    q = Coordinates(root_position=np.zeros((1, 3)), rotations=np.broadcast_to(np.eye(3), (1, S, 3, 3)).copy())
    x = model.markers(model.forward(q))[0]
    full = np.ones(len(model.marker_labels), dtype=bool)
    pats = np.vstack([patterns, full[None]])
    y = np.where(pats[..., None], x[None], np.nan)
    qq = Coordinates(
        root_position=np.zeros((len(pats), 3)), rotations=np.broadcast_to(np.eye(3), (len(pats), S, 3, 3)).copy()
    )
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


def check_clusters(model: Model, method: str, source: str = "marker map") -> None:
    """Refuse, by name, a segment whose cluster cannot define a frame for a per-segment method.

    DM, SOM, TA and BA need three non-collinear markers on every segment;
    GOM needs none of that, because the joints carry a poorly marked segment.
    """
    if not spec(method).per_segment:
        return
    label = spec(method).label
    for s in model.segments:
        if len(s.markers) < 3:
            raise InputError(
                source,
                f"segment {s.name}",
                f"has {len(s.markers)} cluster markers; {label} needs 3 per segment (GOM does not: use --method gom)",
            )
        sv = s.cluster_spread()
        if sv[1] < 1e-3 * sv[0]:
            raise InputError(
                source,
                f"segment {s.name}",
                f"its cluster markers {', '.join(s.markers)} are collinear; {label} cannot define a frame from them (GOM can)",
            )
