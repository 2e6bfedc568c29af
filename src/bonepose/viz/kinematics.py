"""The gait lab's kinematics report: each side's mean and SD over its cycles, per joint and component, with the spatio-temporal parameters."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import FixedLocator, MaxNLocator

from bonepose.viz.style import save, style

__all__ = ["KINEMATICS_ROWS", "SIDE_COLOURS", "fig_kinematics", "write_kinematics", "fig_subject_kinematics"]


#: The kinematics report's rows: (joint, its three panels' titles and their positive/negative directions; None: no panel).
KINEMATICS_ROWS = (
    ("pelvis", (("Pelvic tilt", "Ant", "Post"), ("Pelvic obliquity", "Up", "Down"), ("Pelvic rotation", "Int", "Ext"))),
    ("hip", (("Hip flexion", "Flex", "Ext"), ("Hip adduction", "Add", "Abd"), ("Hip rotation", "Int", "Ext"))),
    ("knee", (("Knee flexion", "Flex", "Ext"), ("Knee adduction", "Var", "Val"), ("Knee rotation", "Int", "Ext"))),
    (
        "ankle",
        (("Ankle dorsiflexion", "Dors", "Plan"), ("Ankle inversion", "Inv", "Eve"), ("Ankle rotation", "Int", "Ext")),
    ),
    ("foot_progression", (None, None, ("Foot progression", "Int", "Ext"))),
)


_PERCENT_TICKS = (0.0, 20.0, 40.0, 60.0, 80.0, 100.0)


#: Gait labs' colours: left red, right green.
SIDE_COLOURS = {"left": "#d62728", "right": "#2ca02c"}


def fig_kinematics(
    mean: dict[str, list],
    toe_off_pct: dict[str, float],
    *,
    title: str,
    normative: dict[str, list] | None = None,
    spatiotemporal: dict[str, list] | None = None,
) -> plt.Figure:
    """The gait lab's kinematics report: rows pelvis, hip, knee, ankle and foot progression, columns sagittal, frontal, transverse.

    ``mean`` is ``cycles_mean.csv``'s columns (per side, joint and percent,
    each component's mean and SD, deg): the mean as a line and ±1 SD as a
    band, left red and right green; ``toe_off_pct`` draws each side's mean
    toe off as a vertical line. ``normative`` (columns joint, component,
    percent, mean_deg, sd_deg) draws a grey band of mean ± SD behind. Rows
    the trial has no angle for (the ankle without feet) are left out.
    ``spatiotemporal`` (``spatiotemporal.csv``'s columns) is printed in the
    empty panels beside the foot progression.
    """
    comps = ("sagittal", "frontal", "transverse")
    have = {(j, sd) for j, sd in zip(mean["joint"], mean["side"], strict=True)}
    rows = [(j, panels) for j, panels in KINEMATICS_ROWS if any((j, sd) in have for sd in SIDE_COLOURS)]
    if not rows:
        with style():
            fig, ax = plt.subplots(figsize=(10.5, 2.0))
            ax.set_axis_off()
            ax.text(
                0.5,
                0.5,
                "no complete gait cycle on either side: no heel and toe markers, or no two heel strikes with a pose between them",
                ha="center",
                va="center",
            )
            fig.suptitle(title, x=0.02, ha="left", fontsize=10)
        return fig
    with style():
        fig, axes = plt.subplots(len(rows), 3, figsize=(10.5, 2.15 * len(rows) + 0.8), squeeze=False, sharex=True)
        for r, (joint, panels) in enumerate(rows):
            for c, panel in enumerate(panels):
                ax = axes[r][c]
                if panel is None:
                    ax.set_axis_off()
                    if c == 0 and spatiotemporal is not None:
                        ax.text(
                            0.0,
                            1.0,
                            _spatiotemporal_text(spatiotemporal),
                            transform=ax.transAxes,
                            va="top",
                            ha="left",
                            fontsize=8,
                            family="DejaVu Sans Mono",
                        )
                    continue
                name, up, down = panel
                if normative is not None:
                    keep = [
                        k
                        for k in range(len(normative["joint"]))
                        if normative["joint"][k] == joint and normative["component"][k] == comps[c]
                    ]
                    if keep:
                        x = np.asarray([normative["percent"][k] for k in keep], dtype=float)
                        m = np.asarray([normative["mean_deg"][k] for k in keep], dtype=float)
                        sd = np.asarray([normative["sd_deg"][k] for k in keep], dtype=float)
                        ax.fill_between(x, m - sd, m + sd, color="0.85", lw=0, label="normative ±1 SD")
                for side, colour in SIDE_COLOURS.items():
                    keep = [
                        k for k in range(len(mean["joint"])) if mean["joint"][k] == joint and mean["side"][k] == side
                    ]
                    if not keep:
                        continue
                    x = np.asarray([mean["percent"][k] for k in keep], dtype=float)
                    m = np.asarray([mean[f"{comps[c]}_mean_deg"][k] for k in keep], dtype=float)
                    sd = np.asarray([mean[f"{comps[c]}_sd_deg"][k] for k in keep], dtype=float)
                    n = int(mean["cycles"][keep[0]])
                    ax.plot(x, m, color=colour, lw=1.5, label=f"{side} ({n} cycle{'s' if n != 1 else ''})")
                    if np.isfinite(sd).any():
                        ax.fill_between(x, m - sd, m + sd, color=colour, alpha=0.18, lw=0)
                    if np.isfinite(toe_off_pct.get(side, np.nan)):
                        ax.axvline(toe_off_pct[side], color=colour, lw=0.8, ls="--")
                ax.axhline(0.0, color="0.6", lw=0.6)
                # a fixed title position and fixed, few ticks: placing and laying out ticks was half the drawing's time
                ax.set_title(name, fontsize=9, y=1.0, pad=6.0)
                ax.set_xlim(0, 100)
                ax.xaxis.set_major_locator(FixedLocator(_PERCENT_TICKS))
                ax.yaxis.set_major_locator(MaxNLocator(4))
                ax.set_ylabel(f"{down}    deg    {up}", fontsize=7)
                if r == len(rows) - 1 or (r == len(rows) - 2 and rows[-1][1][c] is None):
                    ax.set_xlabel("gait cycle (%)")
                    ax.tick_params(labelbottom=True)
        handles, labels = axes[0][0].get_legend_handles_labels()
        if handles:
            fig.legend(handles, labels, loc="upper right", fontsize=8, frameon=False, ncol=3)
        fig.suptitle(title, x=0.02, ha="left", fontsize=10)
        # fixed margins (inches over the figure's height), not tight_layout: measuring every label cost as much as drawing
        h = fig.get_figheight()
        fig.subplots_adjust(left=0.075, right=0.99, bottom=0.5 / h, top=1.0 - 0.62 / h, hspace=0.42, wspace=0.3)
    return fig


def write_kinematics(
    stem: str | Path,
    mean: dict[str, list],
    toe_off_pct: dict[str, float],
    *,
    title: str,
    normative: dict[str, list] | None = None,
    spatiotemporal: dict[str, list] | None = None,
) -> list[Path]:
    """Draw :func:`fig_kinematics` and :func:`save` it as ``stem.png`` and ``stem.svg``: the report ``bonepose reconstruct`` writes."""
    return save(
        fig_kinematics(mean, toe_off_pct, title=title, normative=normative, spatiotemporal=spatiotemporal), stem
    )


def _spatiotemporal_text(st: dict[str, list]) -> str:
    rows = (
        ("cycles", "cycles", "{:.0f}"),
        ("cadence (steps/min)", "cadence_steps_per_min", "{:.1f}"),
        ("stride time (s)", "stride_time_s", "{:.2f}"),
        ("stance (%)", "stance_pct", "{:.1f}"),
        ("step length (m)", "step_length_m", "{:.2f}"),
        ("speed (m/s)", "walking_speed_m_per_s", "{:.2f}"),
    )
    sides = list(st["side"])
    lines = [f"{'':20s}" + "".join(f"{s:>8s}" for s in sides)]
    for label, key, fmt in rows:
        cells = []
        for k in range(len(sides)):
            v = st[key][k]
            cells.append(f"{fmt.format(v):>8s}" if v is not None and np.isfinite(float(v)) else f"{'–':>8s}")
        lines.append(f"{label:20s}" + "".join(cells))
    return "\n".join(lines)


def fig_subject_kinematics(
    cycles: dict[str, list], spatiotemporal: dict[str, list], *, subject: str, condition: str
) -> plt.Figure:
    """A cohort subject's kinematics report for one condition: :func:`fig_kinematics` of the condition's rows of
    ``cycles`` (:func:`bonepose.cohort.summary.subject_cycles`) and of ``spatiotemporal``
    (:func:`bonepose.cohort.summary.subject_spatiotemporal`), the mean over every cycle of the condition's trials."""
    rows = [k for k, c in enumerate(cycles["condition"]) if c == condition]
    mean = {c: [v[k] for k in rows] for c, v in cycles.items() if c not in ("condition", "trials")}
    srows = [k for k, c in enumerate(spatiotemporal["condition"]) if c == condition]
    st = {c: [v[k] for k in srows] for c, v in spatiotemporal.items()}
    toe_off = {sd: st["stance_pct"][k] for k, sd in enumerate(st["side"])}
    trials = int(max((cycles["trials"][k] for k in rows), default=0))
    return fig_kinematics(
        mean,
        toe_off,
        title=f"{subject}, {condition}: mean ± SD over each side's cycles ({trials} trials)",
        spatiotemporal=st,
    )
