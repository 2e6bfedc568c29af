"""The in-memory marker trial that every reader returns."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from bonepose.exceptions import InputError

Array = NDArray[np.float64]

__all__ = ["MarkerTrial"]


@dataclass
class MarkerTrial:
    """Marker positions over time.

    Attributes
    ----------
    labels : tuple of str
        Marker labels, unique.
    positions : (N, M, 3) array, m
        Lab positions in bonepose's lab convention (Y up, as ISB and OpenSim);
        NaN marks a missing marker.
    rate_hz : float
        Sampling rate.
    time_s : (N,) array, s
    source : str
        Where it came from (a path), for messages.
    meta : dict
        Reader details: original units, original vertical axis, ...
    """

    labels: tuple[str, ...]
    positions: Array
    rate_hz: float
    time_s: Array
    source: str = "<memory>"
    meta: dict = field(default_factory=dict)

    @property
    def n_frames(self) -> int:
        return self.positions.shape[0]

    def select(self, labels: list[str] | tuple[str, ...], *, what: str = "marker", absent: str = "error") -> Array:
        """(N, len(labels), 3) positions of the named markers, in that order.

        ``absent="nan"`` gives NaN columns for labels the trial lacks (a
        marker used in calibration only); ``"error"`` raises an InputError.
        """
        missing = [lab for lab in labels if lab not in self.labels]
        if missing and absent == "nan":
            out = np.full((self.n_frames, len(labels), 3), np.nan)
            for k, lab in enumerate(labels):
                if lab in self.labels:
                    out[:, k] = self.positions[:, self.labels.index(lab)]
            return out
        if missing:
            raise InputError(
                self.source,
                f"{what} {', '.join(missing)}",
                f"not in the file; it has {len(self.labels)} markers: {', '.join(self.labels)}",
            )
        idx = [self.labels.index(lab) for lab in labels]
        return self.positions[:, idx, :]

    def between(self, t0: float, t1: float) -> MarkerTrial:
        """The frames with ``t0 <= time_s <= t1`` (a small tolerance at both ends)."""
        tol = 0.25 / self.rate_hz
        keep = (self.time_s >= t0 - tol) & (self.time_s <= t1 + tol)
        if not keep.any():
            raise InputError(self.source, "time", f"no frame between {t0} s and {t1} s")
        return MarkerTrial(
            self.labels, self.positions[keep], self.rate_hz, self.time_s[keep], self.source, dict(self.meta)
        )
