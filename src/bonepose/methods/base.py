"""What every reconstruction method returns."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from bonepose.io.poses import FLAG_COLUMNS
from bonepose.model import Model, Poses
from bonepose.so3 import finite_points

__all__ = ["Reconstruction", "cluster_markers"]


@dataclass
class Reconstruction:
    """Segment poses from one method, with per-frame flags.

    Attributes
    ----------
    method : str
    poses : Poses
        (N, S, 3, 3) rotations and (N, S, 3) origins in m; NaN where the
        method could not define a pose.
    valid : (N,) bool
        Every segment's pose is defined.
    converged : (N,) bool
        The optimiser met its tolerance (True for closed-form methods).
    iterations : (N,) int
        Iterations taken (0 for closed-form methods).
    cost : (N,) float
        The objective at the solution: for GOM Eq. (3), weighted, in m²
        times the weight unit; for the per-segment methods the sum of the
        SOM residuals of their segments, m².
    initial_cost : (N,) float
        The objective at the start (equal to ``cost`` for closed-form methods).
    markers_used : (N,) int
        Present (finite) markers that entered the fit.
    extra : dict
        Method-specific per-frame arrays, e.g. ``som_residual`` (N, S) m².
    model : Model or None
        The model the poses belong to, where the method calibrated its own
        (``gom_sc`` moves the joint centres and rebuilds the frames); None:
        the model it was given.
    """

    method: str
    poses: Poses
    valid: NDArray[np.bool_]
    converged: NDArray[np.bool_]
    iterations: NDArray[np.int64]
    cost: NDArray[np.float64]
    initial_cost: NDArray[np.float64]
    markers_used: NDArray[np.int64]
    extra: dict[str, NDArray] = field(default_factory=dict)
    model: Model | None = None

    def flags(self) -> dict[str, NDArray]:
        """The per-frame flags that :func:`bonepose.io.poses.write_poses` writes beside the poses (:data:`~bonepose.io.poses.FLAG_COLUMNS`)."""
        return {k: getattr(self, k) for k in FLAG_COLUMNS}

    @property
    def n_frames(self) -> int:
        return self.poses.n_frames

    def frames(self, sl: slice) -> Reconstruction:
        """The same result for the frames ``sl`` only (per-frame extras sliced too)."""
        n = self.n_frames
        return Reconstruction(
            method=self.method,
            poses=Poses(R=self.poses.R[sl], p=self.poses.p[sl], segments=self.poses.segments),
            valid=self.valid[sl],
            converged=self.converged[sl],
            iterations=self.iterations[sl],
            cost=self.cost[sl],
            initial_cost=self.initial_cost[sl],
            markers_used=self.markers_used[sl],
            extra={
                k: v[sl] if isinstance(v, np.ndarray) and v.ndim and v.shape[0] == n else v
                for k, v in self.extra.items()
            },
            model=self.model,
        )

    @classmethod
    def closed_form(
        cls,
        method: str,
        poses: Poses,
        markers: NDArray[np.float64],
        valid: NDArray[np.bool_],
        cost: NDArray[np.float64],
        extra: dict[str, NDArray] | None = None,
    ) -> Reconstruction:
        """The result of a method without iterations: converged where valid."""
        n = markers.shape[0]
        return cls(
            method=method,
            poses=poses,
            valid=valid,
            converged=valid.copy(),
            iterations=np.zeros(n, dtype=np.int64),
            cost=cost,
            initial_cost=cost.copy(),
            markers_used=finite_points(markers).sum(axis=1),
            extra=extra or {},
        )


def cluster_markers(model: Model, markers: NDArray[np.float64]) -> list[NDArray[np.float64]]:
    """Split (N, M, 3) measured markers, in ``model.marker_labels`` order, per segment."""
    n_m = len(model.marker_labels)
    if markers.ndim != 3 or markers.shape[1:] != (n_m, 3):
        raise ValueError(f"markers must have shape (N, {n_m}, 3) in model.marker_labels order, got {markers.shape}")
    out = []
    start = 0
    for s in model.segments:
        out.append(markers[:, start : start + len(s.markers)])
        start += len(s.markers)
    return out
