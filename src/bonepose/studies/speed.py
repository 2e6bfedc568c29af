"""frames/s of methods and peers, timed in one process on the same frames.

A measurement, not a result: it varies from run to run and machine to
machine, so the speed table is excluded from the regression checks. Each
timing is the median of ``repeats`` runs over all the trials.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from bonepose.methods import reconstruct_trials
from bonepose.methods.gom import GomOptions
from bonepose.model import Model
from bonepose.peers import reconstruct_peer

__all__ = ["speed_table"]

log = logging.getLogger(__name__)


def speed_table(
    model: Model,
    trials: Sequence[tuple[NDArray, NDArray]],
    methods: Sequence[str],
    peers: Sequence[str] = (),
    gom_options: GomOptions = GomOptions(),
    repeats: int = 3,
) -> dict[str, list]:
    """Time every method and peer on ``trials`` [(markers (N, M, 3) m, time_s (N,) s), ...].

    Returns columns ``method``, ``kind`` (method | peer), ``frames``,
    ``solve_s`` (the solver alone: for a peer without model building and
    file reading; for our methods the whole call, SOM start included),
    ``wall_s`` (with start-up), ``frames_per_s`` (frames / solve_s),
    ``frames_per_s_with_startup`` and ``gom_speedup`` (GOM's frames/s over
    this row's; empty without GOM).
    """

    frames = int(sum(len(m) for m, _ in trials))
    rows: dict[str, list] = {
        k: []
        for k in (
            "method",
            "kind",
            "frames",
            "solve_s",
            "wall_s",
            "frames_per_s",
            "frames_per_s_with_startup",
            "gom_speedup",
        )
    }
    for kind, names in (("method", methods), ("peer", peers)):
        for name in names:
            solve, wall = [], []
            for _ in range(repeats):
                t0 = time.perf_counter()
                if kind == "method":
                    reconstruct_trials(name, model, [m for m, _ in trials], gom_options)
                    w = time.perf_counter() - t0
                    s = w
                else:
                    s = 0.0
                    for m, t in trials:
                        s += float(reconstruct_peer(name, model, m, t, gom_options).extra["solve_s"][0])
                    w = time.perf_counter() - t0
                solve.append(s)
                wall.append(w)
            s, w = float(np.median(solve)), float(np.median(wall))
            log.info(
                "%s: %d frames, solve %.4f s (%.0f frames/s), with start-up %.4f s", name, frames, s, frames / s, w
            )
            rows["method"].append(name)
            rows["kind"].append(kind)
            rows["frames"].append(frames)
            rows["solve_s"].append(s)
            rows["wall_s"].append(w)
            rows["frames_per_s"].append(frames / s)
            rows["frames_per_s_with_startup"].append(frames / w)
    fps = dict(zip(rows["method"], rows["frames_per_s"], strict=True))
    rows["gom_speedup"] = [fps["gom"] / f if "gom" in fps else float("nan") for f in rows["frames_per_s"]]
    return rows
