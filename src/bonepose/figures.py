"""The equivalents of the paper's Figs 1–3, drawn deterministically.

Agg backend, DejaVu Sans (shipped with matplotlib), a fixed SVG hash salt,
text as paths in SVG, and no date or software version in either file's
metadata: the same inputs give the same bytes on one machine.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import FixedLocator, MaxNLocator  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from bonepose.io.atomic import atomic_path  # noqa: E402
from bonepose.registry import REGISTRY  # noqa: E402

__all__ = ["STYLE", "LINES", "COLOURS", "COMPONENT_TITLES", "label", "fig1_typical_trial", "fig2_angle_errors", "fig3_joint_centres", "fig_amplitude_sweep", "fig_realdata_overlay", "fig_centre_study", "fig_cgm1_study", "fig_kinematics", "write_kinematics", "fig_subject_kinematics", "fig_fidelity", "KINEMATICS_ROWS", "SIDE_COLOURS", "save"]

STYLE = {
    "font.family": "DejaVu Sans",
    "font.size": 9,
    "svg.hashsalt": "bonepose",
    "svg.fonttype": "path",
    "axes.spines.top": False,
    "axes.spines.right": False,
    "figure.dpi": 100,
    "savefig.dpi": 100,
}

#: Line styles of Fig. 1, after the paper's caption: the truth, and every method the registry gives a line style.
LINES = {"truth": dict(color="black", lw=3.0, ls="-", label="True")} | {
    n: dict(color=s.colour, lw=s.line_width, ls=s.line_style, label=s.label) for n, s in REGISTRY.items() if s.line_style is not None
}
#: The colour of every method and peer, from the registry.
COLOURS = {"truth": "black"} | {n: s.colour for n, s in REGISTRY.items()}


def label(method: str) -> str:
    """A method's name in figures: the registry's label."""
    return REGISTRY[method].label if method in REGISTRY else method.upper()


COMPONENT_TITLES = {"flexion": "flexion(+)/extension", "adduction": "adduction(+)/abduction", "rotation": "internal(+)/external rotation"}


def save(fig: plt.Figure, stem: str | Path) -> list[Path]:
    """Write ``stem.png`` and ``stem.svg`` (atomically) and close the figure."""
    stem = Path(stem)
    out = []
    for ext, meta in (("png", {"Software": None}), ("svg", {"Date": None, "Creator": None, "Format": None, "Type": None})):
        path = stem.with_suffix(f".{ext}")
        with atomic_path(path) as tmp, plt.rc_context(STYLE):  # svg.hashsalt is read at save time
            fig.savefig(tmp, format=ext, metadata=meta)
        out.append(path)
    plt.close(fig)
    return out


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
    with plt.rc_context(STYLE):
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


def _bars(ax, groups: list[str], methods: list[str], mean: NDArray, sd: NDArray, ylabel: str) -> None:
    x = np.arange(len(groups))
    width = 0.8 / max(len(methods), 1)
    for k, m in enumerate(methods):
        ax.bar(x + (k - (len(methods) - 1) / 2) * width, mean[k], width, yerr=sd[k], capsize=2, color=COLOURS.get(m, "grey"), label=label(m), error_kw={"lw": 0.8})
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
    for m, j, s, c, v, e in zip(table["method"], table["joint"], table["side"], table["component"], table["mean_abs_deg"], table["sd_deg"], strict=True):
        if s == side and (j, c) in groups:
            mean[methods.index(m), groups.index((j, c))] = v
            sd[methods.index(m), groups.index((j, c))] = e
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(9, 4), layout="constrained")
        _bars(ax, [f"{j}\n{c}" for j, c in groups], methods, mean, sd, "mean |error| (deg)")
        ax.legend(ncols=len(methods), fontsize=8, frameon=False, loc="upper left")
        ax.set_title(title or f"Ensemble time-averaged joint-angle errors over {n_trials} trials (mean ± SD)", fontsize=10)
    return fig


#: The measures of the amplitude sweep: (measure, joint, component, panel title).
SWEEP_PANELS = (
    ("angle_mean_abs_deg", "hip", "adduction", "hip adduction error (deg)"),
    ("angle_mean_abs_deg", "hip", "rotation", "hip rotation error (deg)"),
    ("angle_mean_abs_deg", "knee", "adduction", "knee adduction error (deg)"),
    ("angle_mean_abs_deg", "knee", "rotation", "knee rotation error (deg)"),
    ("joint_centre_error_cm", "HJC", "", "HJC error (cm)"),
    ("joint_centre_error_cm", "KJC", "", "KJC error (cm)"),
)


def fig_amplitude_sweep(points: dict[str, dict[tuple, list[tuple[float, float]]]], *, side: str, n_trials: int) -> plt.Figure:
    """Mean error against the artefact amplitude limit (scale of the config's), per method.

    ``points[method][(measure, joint, component)]`` is [(scale, mean over trials), ...].
    """
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(2, 3, figsize=(10, 5.6), layout="constrained", sharex=True)
        for ax, (measure, joint, comp, title) in zip(axes.ravel(), SWEEP_PANELS, strict=True):
            for m, by in points.items():
                pts = sorted(by.get((measure, joint, comp), []))
                if pts:
                    ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", ms=3, lw=1.2, color=COLOURS.get(m, "grey"), label=label(m))
            ax.set_title(title, fontsize=9)
            ax.set_ylim(bottom=0)
        for ax in axes[1]:
            ax.set_xlabel("artefact amplitude limit (× the paper's)")
        axes[0, 0].legend(fontsize=7, frameon=False)
        fig.suptitle(f"Error against the sinusoid's amplitude limit ({side} side, {n_trials} trials per point)", fontsize=10)
    return fig


def fig3_joint_centres(dislocation: dict[str, list], centres: dict[str, list], *, side: str, n_trials: int) -> plt.Figure:
    """(a) Dislocation at hip and knee for DM and SOM; (b) HJC/KJC/AJC errors, every method."""
    with plt.rc_context(STYLE):
        fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4), layout="constrained", width_ratios=(1, 1.6))
        dm_som = [m for m in dict.fromkeys(dislocation["method"]) if m in REGISTRY and not REGISTRY[m].linked]
        joints = ["hip", "knee"]
        mean = np.zeros((len(dm_som), 2))
        sd = np.zeros_like(mean)
        for m, j, s, v, e in zip(dislocation["method"], dislocation["joint"], dislocation["side"], dislocation["mean_cm"], dislocation["sd_cm"], strict=True):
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
        for m, c, s, v, e in zip(centres["method"], centres["joint_centre"], centres["side"], centres["mean_cm"], centres["sd_cm"], strict=True):
            if s == side and c in names:
                mean[methods.index(m), names.index(c)] = v
                sd[methods.index(m), names.index(c)] = e
        _bars(b, names, methods, mean, sd, "distance from the true centre (cm)")
        b.legend(ncols=len(methods), fontsize=8, frameon=False)
        b.set_title("(b) joint-centre position errors", fontsize=10)
        fig.suptitle(f"Ensemble time-averaged values over {n_trials} trials (mean ± SD)", fontsize=10)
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
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(len(sides), len(keys), figsize=(2.6 * len(keys), 2.4 * len(sides) + 0.6), squeeze=False, layout="constrained")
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


#: The kinematics report's rows: (joint, its three panels' titles and their positive/negative directions; None: no panel).
KINEMATICS_ROWS = (
    ("pelvis", (("Pelvic tilt", "Ant", "Post"), ("Pelvic obliquity", "Up", "Down"), ("Pelvic rotation", "Int", "Ext"))),
    ("hip", (("Hip flexion", "Flex", "Ext"), ("Hip adduction", "Add", "Abd"), ("Hip rotation", "Int", "Ext"))),
    ("knee", (("Knee flexion", "Flex", "Ext"), ("Knee adduction", "Var", "Val"), ("Knee rotation", "Int", "Ext"))),
    ("ankle", (("Ankle dorsiflexion", "Dors", "Plan"), ("Ankle inversion", "Inv", "Eve"), ("Ankle rotation", "Int", "Ext"))),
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
        with plt.rc_context(STYLE):
            fig, ax = plt.subplots(figsize=(10.5, 2.0))
            ax.set_axis_off()
            ax.text(0.5, 0.5, "no complete gait cycle on either side: no heel and toe markers, or no two heel strikes with a pose between them", ha="center", va="center")
            fig.suptitle(title, x=0.02, ha="left", fontsize=10)
        return fig
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(len(rows), 3, figsize=(10.5, 2.15 * len(rows) + 0.8), squeeze=False, sharex=True)
        for r, (joint, panels) in enumerate(rows):
            for c, panel in enumerate(panels):
                ax = axes[r][c]
                if panel is None:
                    ax.set_axis_off()
                    if c == 0 and spatiotemporal is not None:
                        ax.text(0.0, 1.0, _spatiotemporal_text(spatiotemporal), transform=ax.transAxes, va="top", ha="left", fontsize=8, family="DejaVu Sans Mono")
                    continue
                name, up, down = panel
                if normative is not None:
                    keep = [k for k in range(len(normative["joint"])) if normative["joint"][k] == joint and normative["component"][k] == comps[c]]
                    if keep:
                        x = np.asarray([normative["percent"][k] for k in keep], dtype=float)
                        m = np.asarray([normative["mean_deg"][k] for k in keep], dtype=float)
                        sd = np.asarray([normative["sd_deg"][k] for k in keep], dtype=float)
                        ax.fill_between(x, m - sd, m + sd, color="0.85", lw=0, label="normative ±1 SD")
                for side, colour in SIDE_COLOURS.items():
                    keep = [k for k in range(len(mean["joint"])) if mean["joint"][k] == joint and mean["side"][k] == side]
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


def write_kinematics(stem: str | Path, mean: dict[str, list], toe_off_pct: dict[str, float], *, title: str, normative: dict[str, list] | None = None, spatiotemporal: dict[str, list] | None = None) -> list[Path]:
    """Draw :func:`fig_kinematics` and :func:`save` it as ``stem.png`` and ``stem.svg``: the report ``bonepose reconstruct`` writes."""
    return save(fig_kinematics(mean, toe_off_pct, title=title, normative=normative, spatiotemporal=spatiotemporal), stem)


def _spatiotemporal_text(st: dict[str, list]) -> str:
    rows = (("cycles", "cycles", "{:.0f}"), ("cadence (steps/min)", "cadence_steps_per_min", "{:.1f}"), ("stride time (s)", "stride_time_s", "{:.2f}"),
            ("stance (%)", "stance_pct", "{:.1f}"), ("step length (m)", "step_length_m", "{:.2f}"), ("speed (m/s)", "walking_speed_m_per_s", "{:.2f}"))
    sides = list(st["side"])
    lines = [f"{'':20s}" + "".join(f"{s:>8s}" for s in sides)]
    for label, key, fmt in rows:
        cells = []
        for k in range(len(sides)):
            v = st[key][k]
            cells.append(f"{fmt.format(v):>8s}" if v is not None and np.isfinite(float(v)) else f"{'–':>8s}")
        lines.append(f"{label:20s}" + "".join(cells))
    return "\n".join(lines)


def fig_cgm1_study(summary: dict[str, list], *, labels: dict[str, str], colours: dict[str, str], side: str = "right", title: str = "") -> plt.Figure:
    """The CGM1 study: per artefact model (rows), the mean RMS angle errors of each Plug-in Gait output component and the joint-centre errors
    (two panels), one bar per method with its 95% interval."""
    index = {}
    for k in range(len(summary["mean"])):
        if summary["side"][k] == side:
            index[(summary["artefact"][k], summary["method"][k], summary["output"][k], summary["component"][k])] = (summary["mean"][k], summary["ci95_low"][k], summary["ci95_high"][k])
    arts = list(dict.fromkeys(summary["artefact"]))
    angle_keys = list(dict.fromkeys((o, c) for a, _m, o, c in index if c != "distance"))
    centre_keys = list(dict.fromkeys((o, c) for a, _m, o, c in index if c == "distance"))
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(len(arts), 2, figsize=(11, 3.0 * len(arts) + 0.6), squeeze=False, gridspec_kw={"width_ratios": [3, 1]})
        for r, art in enumerate(arts):
            for c, (keys, ylabel) in enumerate(((angle_keys, "RMS angle error (deg)"), (centre_keys, "joint-centre error (cm)"))):
                ax = axes[r][c]
                x = np.arange(len(keys))
                width = 0.8 / len(labels)
                for j, (m, lab) in enumerate(labels.items()):
                    v = np.array([index.get((art, m, *key), (np.nan,) * 3) for key in keys], dtype=float)
                    ax.bar(x + (j - (len(labels) - 1) / 2) * width, v[:, 0], width, color=colours[m], label=lab, yerr=np.abs(v[:, 1:].T - v[:, 0]), capsize=2, error_kw={"lw": 0.8})
                ax.set_xticks(x, [f"{o.removesuffix('Angles').lower()}\n{comp}" if comp != "distance" else o for o, comp in keys], fontsize=7)
                ax.set_ylabel(ylabel)
                ax.set_title(f"{art} artefact, {side} side", fontsize=9)
        axes[0][0].legend(frameon=False, fontsize=8)
        if title:
            fig.suptitle(title)
        fig.tight_layout()
    return fig


def fig_centre_study(summary: dict[str, list], *, side: str, offsets_m: list[float], labels: dict[str, str], colours: dict[str, str], title: str) -> plt.Figure:
    """The centre study: HJC error and the hip's angle errors (rows) against the hip centre's offset along x, y, z (columns), one line per method."""
    rows = (("joint_centre_error_cm", "HJC", "", "HJC error (cm)"), ("angle_rms_deg", "hip", "adduction", "hip adduction RMS (deg)"), ("angle_rms_deg", "hip", "rotation", "hip rotation RMS (deg)"))
    index = {}
    for k in range(len(summary["mean"])):
        index[(summary["condition"][k], summary["method"][k], summary["measure"][k], summary["joint"][k], summary["side"][k], str(summary["component"][k]))] = (summary["mean"][k], summary["ci95_low"][k], summary["ci95_high"][k])
    xs = [0.0] + [100 * float(d) for d in offsets_m]
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(len(rows), 3, figsize=(10, 7.5), sharex=True, squeeze=False)
        for r, (measure, joint, comp, ylabel) in enumerate(rows):
            for c, a in enumerate("xyz"):
                ax = axes[r][c]
                conds = ["none"] + [f"{a}+{100 * float(d):g}cm" for d in offsets_m]
                curves = {m: np.array([index.get((cond, m, measure, joint, side, comp), (np.nan, np.nan, np.nan)) for cond in conds], dtype=float) for m in labels}
                constant = {m for m, v in curves.items() if np.ptp(v[:, 0]) == 0}  # a method the offset does not reach (GOM+SCoRE)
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
                    ax.text(0.98, 0.97, "; ".join(notes), transform=ax.transAxes, ha="right", va="top", fontsize=7, color="0.3")
                if r == 0:
                    ax.set_title(f"offset along {a} ({'anterior' if a == 'x' else 'superior' if a == 'y' else 'lateral'})")
                if c == 0:
                    ax.set_ylabel(ylabel)
                if r == len(rows) - 1:
                    ax.set_xlabel("hip-centre offset (cm)")
        axes[0][0].legend(frameon=False, fontsize=8)
        fig.suptitle(title)
        fig.tight_layout()
    return fig


def fig_subject_kinematics(cycles: dict[str, list], spatiotemporal: dict[str, list], *, subject: str, condition: str) -> plt.Figure:
    """A cohort subject's kinematics report for one condition: :func:`fig_kinematics` of the condition's rows of
    ``cycles`` (:func:`bonepose.cohort.summary.subject_cycles`) and of ``spatiotemporal``
    (:func:`bonepose.cohort.summary.subject_spatiotemporal`), the mean over every cycle of the condition's trials."""
    rows = [k for k, c in enumerate(cycles["condition"]) if c == condition]
    mean = {c: [v[k] for k in rows] for c, v in cycles.items() if c not in ("condition", "trials")}
    srows = [k for k, c in enumerate(spatiotemporal["condition"]) if c == condition]
    st = {c: [v[k] for k in srows] for c, v in spatiotemporal.items()}
    toe_off = {sd: st["stance_pct"][k] for k, sd in enumerate(st["side"])}
    trials = int(max((cycles["trials"][k] for k in rows), default=0))
    return fig_kinematics(mean, toe_off, title=f"{subject}, {condition}: mean ± SD over each side's cycles ({trials} trials)", spatiotemporal=st)


def fig_fidelity(table: dict[str, list], paper_cm: dict[tuple[str, str], float], default_reading: str) -> plt.Figure:
    """The fidelity stage's readings (:func:`bonepose.fidelity.fidelity_table`): per method and joint, each reading's expected
    dislocation (± 1 SE) against the paper's (``paper_cm``, {(method, joint): cm}), the readings ordered by their largest
    relative difference from it; the reproduction's default (``default_reading``, its time-averaged row) and the closest
    reading marked."""
    order = np.argsort(np.asarray(table["max_abs_vs_paper"]), kind="stable")
    default = next(k for k in range(len(table["reading"])) if table["reading"][k] == default_reading and table["dislocation"][k] == "mean")
    best = int(order[0])
    x = np.arange(order.size)
    rank = {int(k): r for r, k in enumerate(order)}
    with plt.rc_context(STYLE):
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
        fig.suptitle(f"Which reading reproduces the paper's dislocations? Closest: {table['reading'][best]} ({table['dislocation'][best]}), {100 * table['max_abs_vs_paper'][best]:.0f}% off at worst", x=0.02, ha="left", fontsize=10)
        fig.tight_layout(rect=(0, 0, 1, 0.95))
    return fig
