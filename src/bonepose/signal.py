"""Marker preprocessing on request: gap filling, then a zero-lag low-pass. Neither runs unless asked for.

- **Gap filling** (:func:`fill_gaps`, ``--fill-gaps N``): a run of at most
  ``N`` missing frames inside a marker's trajectory is filled, each
  coordinate by the not-a-knot cubic spline through the marker's samples
  (``scipy.interpolate.CubicSpline``) on the :data:`SPLINE_SUPPORT` frames
  present on each side of the gap. A gap longer than ``N``, at the start
  or the end of the trial, or over a frame without any marker (where the
  whole pose would be invented) stays missing. Every filled sample is returned
  in a mask, so it is flagged and counted.
- **Low-pass** (:func:`lowpass_markers`, ``--filter-hz F``): a Butterworth
  filter of order :data:`FILTER_ORDER` at ``F`` Hz, run forward and backward
  (``scipy.signal.sosfiltfilt``), so it has no lag and its magnitude response
  is the filter's squared (−6 dB at ``F``). Each run of present samples is
  filtered on its own; a run too short for the filter's padding
  (:func:`min_run_frames`) is left as measured and counted.

Positions are (N, M, 3) m, NaN where missing.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from bonepose.exceptions import InputError
from bonepose.so3 import finite_points

Array = NDArray[np.float64]

__all__ = [
    "FILTER_ORDER",
    "SPLINE_SUPPORT",
    "true_runs",
    "fill_gaps",
    "lowpass",
    "lowpass_markers",
    "min_run_frames",
    "check_filter",
]

#: The Butterworth filter's order (each pass; forward and backward make it zero-lag).
FILTER_ORDER = 4
#: Frames on each side of a gap the spline is fitted to.
SPLINE_SUPPORT = 10


def true_runs(ok: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """(first, last) index of each run of True in ``ok`` (N,)."""
    edges = np.diff(np.concatenate([[0], ok.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1).tolist(), (np.flatnonzero(edges == -1) - 1).tolist(), strict=True))


def fill_gaps(positions: Array, max_frames: int) -> tuple[Array, NDArray[np.bool_]]:
    """Fill every interior gap of at most ``max_frames`` frames (see the module): the filled positions, and the mask (N, M) of
    filled samples. A gap that spans a frame without any marker is not filled: there the whole pose would be invented."""
    from scipy.interpolate import CubicSpline  # scipy's submodule on first use: start-up does not pay for it

    out = np.array(positions, dtype=float)
    filled = np.zeros(out.shape[:2], dtype=bool)
    n = out.shape[0]
    blank = np.logical_not(np.any(finite_points(out), axis=1))  # frames without a single marker
    for m in range(out.shape[1]):
        ok = finite_points(out[:, m])
        for a, b in true_runs(~ok):
            if a == 0 or b == n - 1 or b - a + 1 > max_frames or bool(np.any(blank[a : b + 1])):
                continue
            support = np.concatenate(
                [np.flatnonzero(ok[:a])[-SPLINE_SUPPORT:], np.flatnonzero(ok[b + 1 :])[:SPLINE_SUPPORT] + b + 1]
            )
            if support.size < 4:
                continue
            gap = np.arange(a, b + 1)
            out[gap, m] = CubicSpline(support, positions[support, m], axis=0)(gap)
            filled[gap, m] = True
    return out, filled


def min_run_frames(order: int = FILTER_ORDER) -> int:
    """The shortest run of samples :func:`lowpass_markers` filters (sosfiltfilt's default padding plus one)."""
    return 3 * (2 * order + 1) + 1


def check_filter(
    cutoff_hz: float, rate_hz: float, source: str | Path | None = None, duration_s: float | None = None
) -> None:
    """Refuse, by name, a cut-off that is not between 0 and the trial's Nyquist frequency, or (given the trial's
    ``duration_s``) one slower than a cycle over the whole trial: such a filter averages the movement away."""
    if not (np.isfinite(cutoff_hz) and 0 < cutoff_hz < rate_hz / 2):
        raise InputError(
            source,
            "--filter-hz",
            f"is {cutoff_hz:g} Hz; expected above 0 and below the trial's Nyquist frequency, {rate_hz / 2:g} Hz",
        )
    slowest = 1.0 / duration_s if duration_s is not None and duration_s > 0 else MIN_CUTOFF_FRACTION * rate_hz / 2
    if cutoff_hz < slowest:
        raise InputError(
            source,
            "--filter-hz",
            f"is {cutoff_hz:g} Hz; below {slowest:.3g} Hz, a cycle over the whole trial, it would average the movement "
            "away (gait is low-passed at about 6 Hz)",
        )


#: Without a trial's duration, the slowest cut-off taken, as a fraction of Nyquist (the filter's design is singular far below).
MIN_CUTOFF_FRACTION = 1e-4


def lowpass(x: Array, rate_hz: float, cutoff_hz: float, order: int = FILTER_ORDER) -> Array:
    """The zero-lag Butterworth low-pass (order ``order``, forward and backward) of ``x`` (N, ...) along time, at
    ``cutoff_hz`` for samples at ``rate_hz``; every sample must be finite (:func:`lowpass_markers` takes gaps)."""
    from scipy.signal import butter, sosfiltfilt  # scipy's submodule on first use: start-up does not pay for it

    if not (np.isfinite(cutoff_hz) and 0 < cutoff_hz < rate_hz / 2):
        raise InputError(
            None, "low-pass", f"the cut-off is {cutoff_hz:g} Hz; expected above 0 and below Nyquist, {rate_hz / 2:g} Hz"
        )
    sos = butter(order, cutoff_hz, btype="low", fs=rate_hz, output="sos")
    return np.asarray(sosfiltfilt(sos, x, axis=0), dtype=np.float64)


def lowpass_markers(positions: Array, rate_hz: float, cutoff_hz: float, order: int = FILTER_ORDER) -> tuple[Array, int]:
    """The low-passed positions (see the module), and how many present samples were in runs too short to filter."""
    from scipy.signal import butter, sosfiltfilt  # scipy's submodule on first use: start-up does not pay for it

    check_filter(cutoff_hz, rate_hz)
    sos = butter(order, cutoff_hz, btype="low", fs=rate_hz, output="sos")
    out = np.array(positions, dtype=float)
    shortest = min_run_frames(order)
    unfiltered = 0
    for m in range(out.shape[1]):
        ok = finite_points(out[:, m])
        for a, b in true_runs(ok):
            if b - a + 1 < shortest:
                unfiltered += b - a + 1
                continue
            out[a : b + 1, m] = sosfiltfilt(sos, out[a : b + 1, m], axis=0)
    return out, unfiltered
