"""The equivalents of the paper's Figs 1–3, drawn deterministically.

Agg backend, DejaVu Sans (shipped with matplotlib), a fixed SVG hash salt,
text as paths in SVG, and no date or software version in either file's
metadata: the same inputs give the same bytes on one machine.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from numpy.typing import NDArray

from bonepose.methods.registry import REGISTRY
from bonepose.viz.style import COLOURS, COMPONENT_TITLES, LINES, label, style

__all__ = ["fig1_typical_trial", "fig2_angle_errors", "fig3_joint_centres"]


def fig1_typical_trial(
    truth: dict[str, NDArray],
    methods: dict[str, dict[str, NDArray]],
    *,
    title: str,
    show: tuple[str, ...] = ("dm", "som", "gom"),
) -> plt.Figure:
    """Joint angles of one trial: hip (a–c) and knee (d–f) × three components.

    ``truth`` maps ``hip``/``knee`` to (N, 3) degrees; ``methods`` maps a
    method to the same. Only methods in ``show`` are drawn (TA and BA share
    SOM's joint rotations, so their angles are SOM's).
    """
    with style():
        fig, axes = plt.subplots(2, 3, figsize=(10, 5.6), sharex=True, layout="constrained")
        letters = "abcdef"
        for r, joint in enumerate(("hip", "knee")):
            for c, comp in enumerate(("flexion", "adduction", "rotation")):
                ax = axes[r, c]
                frames = np.arange(truth[joint].shape[0]) + 1
                ax.plot(frames, truth[joint][:, c], **LINES["truth"])
                for m in show:
                    if m in methods:
                        ax.plot(frames, methods[m][joint][:, c], **LINES[m])
                ax.set_title(f"({letters[3 * r + c]}) {joint} {COMPONENT_TITLES[comp]}", fontsize=9)
                if c == 0:
                    ax.set_ylabel("angle (deg)")
                if r == 1:
                    ax.set_xlabel("frame")
        axes[0, 0].legend(loc="best", fontsize=8, frameon=False)
        fig.suptitle(title, fontsize=10)
    return fig


def _bars(ax: Axes, groups: list[str], methods: list[str], mean: NDArray, sd: NDArray, ylabel: str) -> None:
    x = np.arange(len(groups))
    width = 0.8 / max(len(methods), 1)
    for k, m in enumerate(methods):
        ax.bar(
            x + (k - (len(methods) - 1) / 2) * width,
            mean[k],
            width,
            yerr=sd[k],
            capsize=2,
            color=COLOURS.get(m, "grey"),
            label=label(m),
            error_kw={"lw": 0.8},
        )
    ax.set_xticks(x, groups)
    ax.set_ylabel(ylabel)
    top = float(np.nanmax(mean + sd)) if mean.size else 1.0
    ax.set_ylim(0, 1.22 * top if top > 0 else 1.0)  # headroom for the legend


def fig2_angle_errors(table: dict[str, list], *, side: str, n_trials: int, title: str | None = None) -> plt.Figure:
    """Ensemble time-averaged angle errors per method, with SD error bars."""
    methods = list(dict.fromkeys(table["method"]))
    groups = [(j, c) for j in ("hip", "knee") for c in ("flexion", "adduction", "rotation")]
    mean = np.zeros((len(methods), len(groups)))
    sd = np.zeros_like(mean)
    for m, j, s, c, v, e in zip(
        table["method"],
        table["joint"],
        table["side"],
        table["component"],
        table["mean_abs_deg"],
        table["sd_deg"],
        strict=True,
    ):
        if s == side and (j, c) in groups:
            mean[methods.index(m), groups.index((j, c))] = v
            sd[methods.index(m), groups.index((j, c))] = e
    with style():
        fig, ax = plt.subplots(figsize=(9, 4), layout="constrained")
        _bars(ax, [f"{j}\n{c}" for j, c in groups], methods, mean, sd, "mean |error| (deg)")
        ax.legend(ncols=len(methods), fontsize=8, frameon=False, loc="upper left")
        ax.set_title(
            title or f"Ensemble time-averaged joint-angle errors over {n_trials} trials (mean ± SD)", fontsize=10
        )
    return fig


def fig3_joint_centres(
    dislocation: dict[str, list], centres: dict[str, list], *, side: str, n_trials: int
) -> plt.Figure:
    """(a) Dislocation at hip and knee for DM and SOM; (b) HJC/KJC/AJC errors, every method."""
    with style():
        fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4), layout="constrained", width_ratios=(1, 1.6))
        dm_som = [m for m in dict.fromkeys(dislocation["method"]) if m in REGISTRY and not REGISTRY[m].linked]
        joints = ["hip", "knee"]
        mean = np.zeros((len(dm_som), 2))
        sd = np.zeros_like(mean)
        for m, j, s, v, e in zip(
            dislocation["method"],
            dislocation["joint"],
            dislocation["side"],
            dislocation["mean_cm"],
            dislocation["sd_cm"],
            strict=True,
        ):
            if s == side and m in dm_som and j in joints:
                mean[dm_som.index(m), joints.index(j)] = v
                sd[dm_som.index(m), joints.index(j)] = e
        _bars(a, joints, dm_som, mean, sd, "dislocation (cm)")
        a.legend(fontsize=8, frameon=False)
        a.set_title("(a) joint dislocation", fontsize=10)
        methods = list(dict.fromkeys(centres["method"]))
        names = ["HJC", "KJC", "AJC"]
        mean = np.zeros((len(methods), 3))
        sd = np.zeros_like(mean)
        for m, c, s, v, e in zip(
            centres["method"],
            centres["joint_centre"],
            centres["side"],
            centres["mean_cm"],
            centres["sd_cm"],
            strict=True,
        ):
            if s == side and c in names:
                mean[methods.index(m), names.index(c)] = v
                sd[methods.index(m), names.index(c)] = e
        _bars(b, names, methods, mean, sd, "distance from the true centre (cm)")
        b.legend(ncols=len(methods), fontsize=8, frameon=False)
        b.set_title("(b) joint-centre position errors", fontsize=10)
        fig.suptitle(f"Ensemble time-averaged values over {n_trials} trials (mean ± SD)", fontsize=10)
    return fig
