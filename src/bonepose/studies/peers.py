"""The peers beside GOM on the paper's benchmark: how far each one's angles and costs are from the reference's."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from bonepose.angles import COMPONENTS

__all__ = ["agreement_table"]


def agreement_table(
    reference: str, angles: dict[str, list[dict[str, NDArray]]], costs: dict[str, list[NDArray]]
) -> dict[str, list]:
    """How far each method's angles are from ``reference``'s, over all frames of all trials.

    ``angles[m]`` is one {joint: (N, 3) degrees} per trial; ``costs[m]`` one
    (N,) array of Eq. (3) per trial, evaluated with GOM's weights (so equal
    objectives can be compared). Per method, joint and component: the mean
    and max |difference| (deg); per method, the mean ratio of its cost to
    the reference's and the frames where it is lower by more than 1e-9.
    """
    out: dict[str, list] = {
        c: []
        for c in (
            "method",
            "joint",
            "component",
            "mean_abs_diff_deg",
            "max_abs_diff_deg",
            "frames",
            "cost_ratio_mean",
            "frames_cost_lower",
        )
    }
    ref_a, ref_c = angles[reference], np.concatenate(costs[reference])
    for m in angles:
        if m == reference:
            continue
        c = np.concatenate(costs[m])
        ratio = float(np.mean(c / ref_c))
        lower = int(np.sum(c < ref_c * (1 - 1e-9)))
        for j in ref_a[0]:
            d = np.abs(np.concatenate([a[j] for a in angles[m]]) - np.concatenate([a[j] for a in ref_a]))
            for k, comp in enumerate(COMPONENTS):
                for col, v in zip(
                    out,
                    (m, j, comp, float(d[:, k].mean()), float(d[:, k].max()), int(d.shape[0]), ratio, lower),
                    strict=True,
                ):
                    out[col].append(v)
    return out
