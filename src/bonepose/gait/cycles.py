"""Gait cycles: each side's heel strike to its next, time-normalised, and the spatio-temporal parameters.

- A **cycle** of a side runs from one of its heel strikes to the next, when
  they are at most :data:`MAX_STRIDE_S` apart and every frame between them
  has a pose; its toe off is the side's first between them (none: the
  stance share is unknown).
- **Normalisation**: each angle is resampled at 101 points, 0 to 100% of
  the cycle, by linear interpolation in time between the frames.
- **Spatio-temporal**, per side: stride time (s) and cadence (steps/min, two
  steps per stride), stance (% of the cycle, heel strike to toe off), step
  length (m: how far the heel is ahead of the other heel along the
  direction of progression at its heel strike, which holds over ground
  and on a treadmill), stride length (this side's step plus the other
  side's in the cycle) and walking speed (stride length / stride time).
  Each is the mean over the side's cycles, with its SD.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from bonepose.gait.events import GaitEvent
from bonepose.gait.kinematics import COMPONENTS, JOINTS

Array = NDArray[np.float64]

__all__ = [
    "Cycle",
    "MAX_STRIDE_S",
    "POINTS",
    "gait_cycles",
    "normalise",
    "cycle_tables",
    "spatiotemporal",
    "SPATIOTEMPORAL_COLUMNS",
]

#: The longest stride (s) taken as one cycle: two heel strikes further apart leave a gap in the events.
MAX_STRIDE_S = 3.0
#: Points per normalised cycle, 0 to 100%.
POINTS = 101
SPATIOTEMPORAL_COLUMNS = (
    "side", "cycles", "stride_time_s", "stride_time_sd_s", "cadence_steps_per_min", "stance_pct", "stance_sd_pct",
    "step_length_m", "step_length_sd_m", "stride_length_m", "walking_speed_m_per_s",
)  # fmt: skip


@dataclass(frozen=True)
class Cycle:
    """One gait cycle of ``side``: its ``index`` (1, 2 ... in time), the frames of its heel strikes, and of its toe off (-1: none)."""

    side: str
    index: int
    start: int
    end: int
    toe_off: int


def gait_cycles(events: list[GaitEvent], time_s: Array, posed: NDArray[np.bool_] | None = None) -> list[Cycle]:
    """Every complete cycle per side in ``events``; ``posed`` (N,) marks the frames with a pose (None: all)."""
    out = []
    for side in ("right", "left"):
        hs = sorted({e.frame for e in events if e.side == side and e.event == "heel_strike"})
        to = sorted({e.frame for e in events if e.side == side and e.event == "toe_off"})
        k = 0
        for a, b in zip(hs[:-1], hs[1:], strict=True):
            if time_s[b] - time_s[a] > MAX_STRIDE_S or (posed is not None and not posed[a : b + 1].all()):
                continue
            first = bisect.bisect_right(to, a)  # the first toe off after the heel strike (a long trial has thousands)
            k += 1
            out.append(Cycle(side, k, a, b, to[first] if first < len(to) and to[first] < b else -1))
    return out


def normalise(values: Array, cycle: Cycle, time_s: Array, points: int = POINTS) -> Array:
    """``values`` (N, ...) resampled over ``cycle`` at ``points`` instants, 0 to 100%: (points, ...)."""
    t = time_s[cycle.start : cycle.end + 1]
    v = values[cycle.start : cycle.end + 1]
    tq = np.linspace(t[0], t[-1], points)
    flat = v.reshape(v.shape[0], -1)
    out = (
        np.column_stack([np.interp(tq, t, flat[:, j]) for j in range(flat.shape[1])])
        if flat.shape[1]
        else np.zeros((points, 0))
    )
    return out.reshape((points,) + v.shape[1:])


def cycle_tables(
    angles: dict[tuple[str, str], Array],
    cycles: list[Cycle],
    time_s: Array,
    flagged: NDArray[np.bool_] | None = None,
) -> tuple[dict[str, list | Array], dict[str, list]]:
    """``cycles.csv`` (each cycle's normalised angles) and ``cycles_mean.csv`` (their mean and SD per side), in degrees.

    ``angles`` maps (joint, side) to (N, 3) rad (:func:`bonepose.gait.kinematics.clinical_angles`).
    Columns: side, cycle (``cycles.csv`` only), percent, joint, then
    sagittal/frontal/transverse in degrees (``_mean_deg`` and ``_sd_deg``
    in ``cycles_mean.csv``, the SD over the side's cycles, NaN with one).
    ``cycles.csv``'s numeric columns are arrays (a long trial has thousands of cycles), its text columns lists.
    With ``flagged`` (N,) bool, ``cycles.csv`` ends with ``flagged_frames``: how many of the cycle's frames (heel strike
    to heel strike) are flagged, on each of its rows, so that a cycle to doubt can be left out.
    """

    pct = np.linspace(0.0, 100.0, POINTS)
    # (side, joint, each row's cycle, the curves (cycles x POINTS, 3), each row's cycle's flagged frames)
    parts: list[tuple[str, str, Array, Array, Array]] = []
    mean: dict[str, list] = {
        c: []
        for c in ("side", "percent", "joint", "cycles", *(f"{c}_{m}_deg" for c in COMPONENTS for m in ("mean", "sd")))
    }
    for side in ("right", "left"):
        mine = [c for c in cycles if c.side == side]
        for joint in JOINTS:
            if (joint, side) not in angles:
                continue
            curves = (
                np.stack([np.degrees(normalise(angles[(joint, side)], c, time_s)) for c in mine])
                if mine
                else np.zeros((0, POINTS, 3))
            )
            parts.append(
                (
                    side,
                    joint,
                    np.repeat(np.array([c.index for c in mine], dtype=np.int64), POINTS),
                    curves.reshape(-1, 3),
                    np.repeat(np.array([_flagged_in(flagged, c) for c in mine], dtype=np.int64), POINTS),
                )
            )
            if not mine:
                continue
            m = curves.mean(axis=0)
            sd = curves.std(axis=0, ddof=1) if len(mine) > 1 else np.full_like(m, np.nan)
            mean["side"] += [side] * POINTS
            mean["percent"] += pct.tolist()
            mean["joint"] += [joint] * POINTS
            mean["cycles"] += [len(mine)] * POINTS
            for j, comp in enumerate(COMPONENTS):
                mean[f"{comp}_mean_deg"] += m[:, j].tolist()
                mean[f"{comp}_sd_deg"] += sd[:, j].tolist()
    rows = np.concatenate([p[3] for p in parts]) if parts else np.zeros((0, 3))
    per: dict[str, list | Array] = {
        "side": [side for side, _, idx, _, _ in parts for _ in range(idx.size)],
        "cycle": np.concatenate([p[2] for p in parts]) if parts else np.zeros(0, dtype=np.int64),
        "percent": np.tile(pct, rows.shape[0] // POINTS),
        "joint": [joint for _, joint, idx, _, _ in parts for _ in range(idx.size)],
        **{f"{comp}_deg": rows[:, j] for j, comp in enumerate(COMPONENTS)},
    }
    if flagged is not None:
        per["flagged_frames"] = np.concatenate([p[4] for p in parts]) if parts else np.zeros(0, dtype=np.int64)
    return per, mean


def _flagged_in(flagged: NDArray[np.bool_] | None, cycle: Cycle) -> int:
    """How many of ``cycle``'s frames (start to end) are flagged (0 without a mask)."""
    return 0 if flagged is None else int(np.count_nonzero(flagged[cycle.start : cycle.end + 1]))


def _mean_sd(v: list[float]) -> tuple[float, float]:
    a = np.asarray([x for x in v if np.isfinite(x)], dtype=float)
    if a.size == 0:
        return float("nan"), float("nan")
    return float(a.mean()), float(a.std(ddof=1)) if a.size > 1 else float("nan")


def spatiotemporal(
    cycles: list[Cycle], events: list[GaitEvent], heel: dict[str, Array], forward: Array, time_s: Array
) -> dict[str, list]:
    """The spatio-temporal parameters per side (:data:`SPATIOTEMPORAL_COLUMNS`) of ``cycles`` and the heel strikes in ``events``;
    ``heel`` maps each side to its heel marker (N, 3) m (a side without one has no step length)."""
    f = np.asarray(forward, dtype=float)
    other = {"right": "left", "left": "right"}

    def step(side: str, frame: int) -> float:
        if side not in heel or other[side] not in heel:
            return float("nan")
        return float((heel[side][frame] - heel[other[side]][frame]) @ f)

    out: dict[str, list] = {c: [] for c in SPATIOTEMPORAL_COLUMNS}
    for side in ("right", "left"):
        mine = [c for c in cycles if c.side == side]
        theirs = sorted({e.frame for e in events if e.side == other[side] and e.event == "heel_strike"})
        strides = [float(time_s[c.end] - time_s[c.start]) for c in mine]
        stance = [
            100.0 * (time_s[c.toe_off] - time_s[c.start]) / (time_s[c.end] - time_s[c.start])
            if c.toe_off >= 0
            else float("nan")
            for c in mine
        ]
        steps = [step(side, c.start) for c in mine]
        # the other side's heel strikes inside this side's cycles: its steps in them
        other_steps = [
            step(other[side], o)
            for c in mine
            for o in theirs[bisect.bisect_right(theirs, c.start) : bisect.bisect_left(theirs, c.end)]
        ]
        stride_t, stride_sd = _mean_sd(strides)
        st, st_sd = _mean_sd(stance)
        sl, sl_sd = _mean_sd(steps)
        osl, _ = _mean_sd(other_steps)
        stride_len = sl + osl
        row = (
            side,
            len(mine),
            stride_t,
            stride_sd,
            120.0 / stride_t if stride_t > 0 else float("nan"),
            st,
            st_sd,
            sl,
            sl_sd,
            stride_len,
            stride_len / stride_t if stride_t > 0 else float("nan"),
        )
        for c, v in zip(SPATIOTEMPORAL_COLUMNS, row, strict=True):
            out[c].append(v)
    return out
