"""The studies' figures: the amplitude sweep, the centre study, the CGM1 study, the fidelity grid and the real-data overlays."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import NDArray

from bonepose.viz.style import COLOURS, label, style

__all__ = [
    "SWEEP_PANELS",
    "fig_amplitude_sweep",
    "fig_centre_study",
    "fig_cgm1_study",
    "fig_fidelity",
    "fig_realdata_overlay",
    "fig_conformance",
    "fig_osim_study",
]


#: The measures of the amplitude sweep: (measure, joint, component, panel title).
SWEEP_PANELS = (
    ("angle_mean_abs_deg", "hip", "adduction", "hip adduction error (deg)"),
    ("angle_mean_abs_deg", "hip", "rotation", "hip rotation error (deg)"),
    ("angle_mean_abs_deg", "knee", "adduction", "knee adduction error (deg)"),
    ("angle_mean_abs_deg", "knee", "rotation", "knee rotation error (deg)"),
    ("joint_centre_error_cm", "HJC", "", "HJC error (cm)"),
    ("joint_centre_error_cm", "KJC", "", "KJC error (cm)"),
)


def fig_amplitude_sweep(
    points: dict[str, dict[tuple, list[tuple[float, float]]]], *, side: str, n_trials: int
) -> plt.Figure:
    """Mean error against the artefact amplitude limit (scale of the config's), per method.

    ``points[method][(measure, joint, component)]`` is [(scale, mean over trials), ...].
    """
    with style():
        fig, axes = plt.subplots(2, 3, figsize=(10, 5.6), layout="constrained", sharex=True)
        for ax, (measure, joint, comp, title) in zip(axes.ravel(), SWEEP_PANELS, strict=True):
            for m, by in points.items():
                pts = sorted(by.get((measure, joint, comp), []))
                if pts:
                    ax.plot(
                        [p[0] for p in pts],
                        [p[1] for p in pts],
                        marker="o",
                        ms=3,
                        lw=1.2,
                        color=COLOURS.get(m, "grey"),
                        label=label(m),
                    )
            ax.set_title(title, fontsize=9)
            ax.set_ylim(bottom=0)
        for ax in axes[1]:
            ax.set_xlabel("artefact amplitude limit (× the paper's)")
        axes[0, 0].legend(fontsize=7, frameon=False)
        fig.suptitle(
            f"Error against the sinusoid's amplitude limit ({side} side, {n_trials} trials per point)", fontsize=10
        )
    return fig


def fig_realdata_overlay(
    curves: dict[str, dict[tuple[str, str], tuple[NDArray, NDArray, NDArray, NDArray]]],
    *,
    reference: str,
    title: str,
    ours: str = "bonepose GOM",
    ours_colour: str | None = None,
    xlabel: str = "time (s)",
    more: tuple[tuple[str, str, dict], ...] = (),
) -> plt.Figure:
    """bonepose (GOM unless ``ours`` says otherwise) against another tool on a real trial.

    ``curves[side][(joint, component)] = (t_ours, ours_deg, t_ref, ref_deg)``;
    one row per side, one column per (joint, component). ``more`` adds
    lines: (label, colour, curves of the same form, whose reference part is
    not drawn again).
    """
    sides = list(curves)
    keys = list(dict.fromkeys(k for side in sides for k in curves[side]))
    with style():
        fig, axes = plt.subplots(
            len(sides),
            len(keys),
            figsize=(2.6 * len(keys), 2.4 * len(sides) + 0.6),
            squeeze=False,
            layout="constrained",
        )
        for r, side in enumerate(sides):
            for c, key in enumerate(keys):
                ax = axes[r, c]
                if key in curves[side]:
                    t_o, o, t_r, ref = curves[side][key]
                    ax.plot(t_r, ref, color="black", lw=2.2, label=reference)
                    ax.plot(t_o, o, color=ours_colour or COLOURS["gom"], lw=1.2, label=ours)
                for lab, colour, extra in more:
                    if key in extra.get(side, {}):
                        t_x, x = extra[side][key][:2]
                        ax.plot(t_x, x, color=colour, lw=1.2, label=lab)
                ax.set_title(f"{side} {key[0]} {key[1]}", fontsize=9)
                if r == len(sides) - 1:
                    ax.set_xlabel(xlabel)
                if c == 0:
                    ax.set_ylabel("angle (deg)")
        axes[0, 0].legend(fontsize=7, frameon=False)
        fig.suptitle(title, fontsize=10)
    return fig


def fig_cgm1_study(
    summary: dict[str, list], *, labels: dict[str, str], colours: dict[str, str], side: str = "right", title: str = ""
) -> plt.Figure:
    """The CGM1 study: per artefact model (rows), the mean RMS angle errors of each Plug-in Gait output component and the joint-centre errors
    (two panels), one bar per method with its 95% interval."""
    index = {}
    for k in range(len(summary["mean"])):
        if summary["side"][k] == side:
            index[(summary["artefact"][k], summary["method"][k], summary["output"][k], summary["component"][k])] = (
                summary["mean"][k],
                summary["ci95_low"][k],
                summary["ci95_high"][k],
            )
    arts = list(dict.fromkeys(summary["artefact"]))
    angle_keys = list(dict.fromkeys((o, c) for a, _m, o, c in index if c != "distance"))
    centre_keys = list(dict.fromkeys((o, c) for a, _m, o, c in index if c == "distance"))
    with style():
        fig, axes = plt.subplots(
            len(arts), 2, figsize=(11, 3.0 * len(arts) + 0.6), squeeze=False, gridspec_kw={"width_ratios": [3, 1]}
        )
        for r, art in enumerate(arts):
            for c, (keys, ylabel) in enumerate(
                ((angle_keys, "RMS angle error (deg)"), (centre_keys, "joint-centre error (cm)"))
            ):
                ax = axes[r][c]
                x = np.arange(len(keys))
                width = 0.8 / len(labels)
                for j, (m, lab) in enumerate(labels.items()):
                    v = np.array([index.get((art, m, *key), (np.nan,) * 3) for key in keys], dtype=float)
                    ax.bar(
                        x + (j - (len(labels) - 1) / 2) * width,
                        v[:, 0],
                        width,
                        color=colours[m],
                        label=lab,
                        yerr=np.abs(v[:, 1:].T - v[:, 0]),
                        capsize=2,
                        error_kw={"lw": 0.8},
                    )
                ax.set_xticks(
                    x,
                    [f"{o.removesuffix('Angles').lower()}\n{comp}" if comp != "distance" else o for o, comp in keys],
                    fontsize=7,
                )
                ax.set_ylabel(ylabel)
                ax.set_title(f"{art} artefact, {side} side", fontsize=9)
        axes[0][0].legend(frameon=False, fontsize=8)
        if title:
            fig.suptitle(title)
        fig.tight_layout()
    return fig


def fig_centre_study(
    summary: dict[str, list],
    *,
    side: str,
    offsets_m: list[float],
    labels: dict[str, str],
    colours: dict[str, str],
    title: str,
) -> plt.Figure:
    """The centre study: HJC error and the hip's angle errors (rows) against the hip centre's offset along x, y, z (columns), one line per method."""
    rows = (
        ("joint_centre_error_cm", "HJC", "", "HJC error (cm)"),
        ("angle_rms_deg", "hip", "adduction", "hip adduction RMS (deg)"),
        ("angle_rms_deg", "hip", "rotation", "hip rotation RMS (deg)"),
    )
    index = {}
    for k in range(len(summary["mean"])):
        index[
            (
                summary["condition"][k],
                summary["method"][k],
                summary["measure"][k],
                summary["joint"][k],
                summary["side"][k],
                str(summary["component"][k]),
            )
        ] = (summary["mean"][k], summary["ci95_low"][k], summary["ci95_high"][k])
    xs = [0.0] + [100 * float(d) for d in offsets_m]
    with style():
        fig, axes = plt.subplots(len(rows), 3, figsize=(10, 7.5), sharex=True, squeeze=False)
        for r, (measure, joint, comp, ylabel) in enumerate(rows):
            for c, a in enumerate("xyz"):
                ax = axes[r][c]
                conds = ["none"] + [f"{a}+{100 * float(d):g}cm" for d in offsets_m]
                curves = {
                    m: np.array(
                        [index.get((cond, m, measure, joint, side, comp), (np.nan, np.nan, np.nan)) for cond in conds],
                        dtype=float,
                    )
                    for m in labels
                }
                constant = {
                    m for m, v in curves.items() if np.ptp(v[:, 0]) == 0
                }  # a method the offset does not reach (GOM+SCoRE)
                top = 1.15 * max(float(np.nanmax(v[:, 2])) for m, v in curves.items() if m not in constant)
                notes = []
                for method, lab in labels.items():
                    v = curves[method]
                    if method in constant:
                        if v[0, 0] > top:
                            notes.append(f"{lab}: {v[0, 0]:.1f} (off scale)")
                            ax.plot([], [], ls="--", color=colours[method], label=lab)
                        else:
                            ax.axhline(v[0, 0], ls="--", lw=1.0, color=colours[method], label=lab)
                        continue
                    ax.plot(xs, v[:, 0], marker="o", ms=3, color=colours[method], label=lab)
                    ax.fill_between(xs, v[:, 1], v[:, 2], color=colours[method], alpha=0.15, lw=0)
                ax.set_ylim(0, top)
                if notes:
                    ax.text(
                        0.98,
                        0.97,
                        "; ".join(notes),
                        transform=ax.transAxes,
                        ha="right",
                        va="top",
                        fontsize=7,
                        color="0.3",
                    )
                if r == 0:
                    ax.set_title(
                        f"offset along {a} ({'anterior' if a == 'x' else 'superior' if a == 'y' else 'lateral'})"
                    )
                if c == 0:
                    ax.set_ylabel(ylabel)
                if r == len(rows) - 1:
                    ax.set_xlabel("hip-centre offset (cm)")
        axes[0][0].legend(frameon=False, fontsize=8)
        fig.suptitle(title)
        fig.tight_layout()
    return fig


def fig_fidelity(table: dict[str, list], paper_cm: dict[tuple[str, str], float], default_reading: str) -> plt.Figure:
    """The fidelity stage's readings (:func:`bonepose.studies.fidelity.fidelity_table`): per method and joint, each reading's expected
    dislocation (± 1 SE) against the paper's (``paper_cm``, {(method, joint): cm}), the readings ordered by their largest
    relative difference from it; the reproduction's default (``default_reading``, its time-averaged row) and the closest
    reading marked."""
    order = np.argsort(np.asarray(table["max_abs_vs_paper"]), kind="stable")
    default = next(
        k
        for k in range(len(table["reading"]))
        if table["reading"][k] == default_reading and table["dislocation"][k] == "mean"
    )
    best = int(order[0])
    x = np.arange(order.size)
    rank = {int(k): r for r, k in enumerate(order)}
    with style():
        fig, axes = plt.subplots(2, 2, figsize=(10.5, 6.4), sharex=True)
        for ax, (m, j) in zip(axes.ravel(), paper_cm, strict=True):
            y = np.asarray(table[f"{m}_{j}_expected_cm"])[order]
            se = np.asarray(table[f"{m}_{j}_se_cm"])[order]
            ax.errorbar(x, y, yerr=se, fmt="o", ms=2.5, lw=0.6, color=COLOURS.get(m, "tab:blue"), alpha=0.7)
            ax.axhline(paper_cm[(m, j)], color="0.4", lw=1.0)
            for k, label, c in ((default, "default", "k"), (best, "closest", "tab:red")):
                ax.plot(rank[k], table[f"{m}_{j}_expected_cm"][k], "D", ms=6, mfc="none", color=c, label=label)
            ax.set_title(f"{m.upper()}, {j}: the paper's {paper_cm[(m, j)]} cm", fontsize=9)
            ax.set_ylabel("dislocation (cm)")
        for ax in axes[1]:
            ax.set_xlabel("readings, closest to the paper's first")
        axes[0][0].legend(fontsize=8, frameon=False)
        fig.suptitle(
            f"Which reading reproduces the paper's dislocations? Closest: {table['reading'][best]} ({table['dislocation'][best]}), {100 * table['max_abs_vs_paper'][best]:.0f}% off at worst",
            x=0.02,
            ha="left",
            fontsize=10,
        )
        fig.tight_layout(rect=(0, 0, 1, 0.95))
    return fig


def fig_conformance(table: dict[str, list], tolerance_max_deg: float, tolerance_mean_deg: float) -> plt.Figure:
    """Each trial's largest |difference| from Nexus per output (the worst of its sides and components), log scale, with the
    tolerance; ``table`` is :func:`bonepose.cohort.summary.cohort_conformance`'s."""
    keys = list(dict.fromkeys(zip(table["subject"], table["trial"], strict=True)))
    outputs = list(dict.fromkeys(table["output"]))
    worst: dict[tuple, float] = {}
    for subject, trial, output, value in zip(
        table["subject"], table["trial"], table["output"], table["max_abs_deg"], strict=True
    ):
        key = (subject, trial, output)
        worst[key] = max(worst.get(key, 0.0), float(value))
    with style():
        fig, ax = plt.subplots(figsize=(max(5.0, 1.1 * len(outputs) + 2), 3.6), layout="constrained")
        x = np.arange(len(outputs))
        for k, (subject, trial) in enumerate(keys):
            y = [max(worst.get((subject, trial, o), np.nan), 1e-9) for o in outputs]
            ax.plot(x + 0.08 * (k - (len(keys) - 1) / 2), y, "o", ms=4, label=f"{subject} {trial}")
        ax.axhline(tolerance_max_deg, color="black", lw=0.8, ls="--", label=f"tolerance (max {tolerance_max_deg:g}°)")
        ax.axhline(tolerance_mean_deg, color="grey", lw=0.8, ls=":", label=f"mean {tolerance_mean_deg:g}°")
        ax.set_yscale("log")
        ax.set_xticks(x, [o.replace("Angles", "") for o in outputs], fontsize=8)
        ax.set_ylabel("largest |bonepose − Nexus| (deg)")
        ax.set_title("CGM1 against Nexus's Plug-in Gait, per trial and output", fontsize=10)
        ax.legend(fontsize=7, frameon=False, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    return fig


def fig_osim_study(rules: dict[str, list], weighting: dict[str, list] | None) -> plt.Figure:
    """The OpenSim-models study: (a) per hip-centre rule, bonepose's knee-flexion offset from OpenSim IK on each
    subject's own model and its hip centre's distance from the model's (each trial and side a dot, the mean a bar);
    (b) OpenSim IK's RMS error under the paper's artefact with the setup's weights and with GOM's, per coordinate.
    ``rules`` and ``weighting`` are ``make osim-study``'s tables (columns as lists)."""
    order = [r for r in ("bell", "harrington", "hara", "given", "harrington+gom_sc") if r in set(rules["hip_centre"])]
    panels = 3 if weighting else 2
    with style():
        fig, axes = plt.subplots(1, panels, figsize=(4.0 * panels, 3.4), layout="constrained")
        for ax, key, ylabel in (
            (axes[0], "knee_flexion_offset_deg", "knee flexion, bonepose − OpenSim (deg)"),
            (axes[1], "hjc_distance_cm", "hip centre from the model's (cm)"),
        ):
            for k, rule in enumerate(order):
                v = np.array([float(x) for x, r in zip(rules[key], rules["hip_centre"], strict=True) if r == rule])
                ax.bar(k, np.nanmean(v), color=COLOURS.get("gom", "#4477aa") if rule == "given" else "#bbbbbb")
                ax.plot(k + 0.25 * (np.linspace(-1, 1, len(v)) if len(v) > 1 else 0), v, "k.", ms=3)
            ax.axhline(0.0, color="black", lw=0.6)
            ax.set_xticks(range(len(order)), order, rotation=30, ha="right", fontsize=8)
            ax.set_ylabel(ylabel, fontsize=8)
        axes[0].set_title("(a) bonepose's model on each subject", fontsize=9, loc="left")
        if weighting:
            ax = axes[2]
            names = [n for n in dict.fromkeys(weighting["coordinate"]) if any(j in n for j in ("hip", "knee", "ankle"))]
            for j, w in enumerate(("setup", "trial_mean")):
                y = [
                    float(e)
                    for n in names
                    for c, ww, e in zip(
                        weighting["coordinate"], weighting["weighting"], weighting["rms_error_mean"], strict=True
                    )
                    if c == n and ww == w
                ]
                ax.barh(np.arange(len(names)) + 0.4 * j - 0.2, y, height=0.4,
                        label="setup's weights" if w == "setup" else "GOM's weights")  # fmt: skip
            ax.set_yticks(range(len(names)), names, fontsize=7)
            ax.invert_yaxis()
            ax.set_xlabel("RMS error under the paper's artefact (deg)", fontsize=8)
            ax.set_xlim(0.0, 1.45 * max(float(e) for e in weighting["rms_error_mean"]))
            ax.legend(fontsize=7, frameon=False, loc="lower right")
            ax.set_title("(b) OpenSim IK, GOM's weights", fontsize=9, loc="left")
    return fig
