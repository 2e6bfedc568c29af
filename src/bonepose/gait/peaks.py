"""Local maxima of a signal, chosen by height, spacing and prominence.

The same selection as :func:`scipy.signal.find_peaks` with ``height``,
``prominence`` and ``distance`` (and ``wlen`` unset), which the tests pin
against it: a peak is a sample, or the middle of a flat run, higher than
its neighbours (never the first or last sample); peaks below ``height`` go
first; then, highest first, each kept peak removes the lower ones closer
than ``distance`` samples; then those whose prominence (the peak's height
above the higher of the lowest points between it and a higher sample, or
the signal's end, on either side) is below ``prominence`` go. It is here
because importing :mod:`scipy.signal` costs more than a short trial's whole
reconstruction (about 1 s of a 2-core machine's start-up).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["find_peaks"]


def _local_maxima(x: NDArray[np.float64]) -> NDArray[np.int64]:
    """Indices of the local maxima of ``x`` (N,), a flat run's at its middle (rounded down)."""
    if x.size < 3:
        return np.zeros(0, dtype=np.int64)
    change = np.flatnonzero(np.diff(x) != 0)
    starts = np.concatenate(([0], change + 1))
    ends = np.concatenate((change, [x.size - 1]))
    v = x[starts]
    k = np.flatnonzero((v[1:-1] > v[:-2]) & (v[1:-1] > v[2:])) + 1
    return ((starts[k] + ends[k]) // 2).astype(np.int64)


def _by_distance(x: NDArray[np.float64], peaks: NDArray[np.int64], distance: int) -> NDArray[np.int64]:
    keep = np.ones(peaks.size, dtype=bool)
    for j in np.argsort(x[peaks])[::-1]:
        if keep[j]:
            near = np.abs(peaks - peaks[j]) < distance
            near[j] = False
            keep &= ~near
    return peaks[keep]


def _prominence(x: NDArray[np.float64], p: int) -> float:
    higher_left = np.flatnonzero(x[:p] > x[p])
    lo = higher_left[-1] + 1 if higher_left.size else 0
    higher_right = np.flatnonzero(x[p + 1 :] > x[p])
    hi = p + 1 + higher_right[0] if higher_right.size else x.size
    return float(x[p] - max(x[lo : p + 1].min(), x[p:hi].min()))


def find_peaks(x: NDArray[np.float64], *, height: float, prominence: float, distance: int = 1) -> NDArray[np.int64]:
    """Indices (ascending) of the peaks of the finite signal ``x`` (N,) at least ``height`` high, ``distance`` samples apart and ``prominence`` prominent (see the module)."""
    x = np.asarray(x, dtype=np.float64)
    peaks = _local_maxima(x)
    peaks = peaks[x[peaks] >= height]
    if distance > 1 and peaks.size > 1:
        peaks = _by_distance(x, peaks, int(distance))
    return np.asarray([p for p in peaks if _prominence(x, int(p)) >= prominence], dtype=np.int64)
