"""Beyond the paper: GOM's variants under three artefact models, their tables, the amplitude sweep and the paired tests' report."""

from __future__ import annotations

import numpy as np

from bonepose.experiment.tables import RECORD_COLUMNS, per_trial_values

__all__ = ["beat_gom_report", "long_records", "split_records", "beyond_table", "sweep_points"]


def beat_gom_report(tests: dict[str, dict[str, list]], *, alpha: float = 0.05, side: str = "right") -> str:
    """ "Does anything beat GOM?": plain statements from the paired tests, per artefact model (Markdown).

    ``tests[artefact]`` are the columns of :func:`bonepose.experiment.stats.paired_tests`.
    A method beats GOM on a measure where its mean error is lower and the
    Holm-adjusted p-value is below ``alpha``; GOM beats it where the
    reverse holds; the rest are no different at that level.
    """
    lines = [
        "# Does anything beat GOM?",
        "",
        f"Paired Wilcoxon signed-rank tests over trials against GOM, Holm-adjusted within each artefact model, at {alpha}. Errors are the per-trial time averages; lower is better. {side} side.",
        "",
    ]
    for art, t in tests.items():
        n = int(t["n_trials"][0]) if t["n_trials"] else 0
        lines += [f"## Artefact model: {art} ({n} trials)", ""]
        rows = list(
            zip(
                t["method"],
                t["measure"],
                t["joint"],
                t["component"],
                t["mean_method"],
                t["mean_reference"],
                t["p_holm"],
                t["side"],
                strict=True,
            )
        )
        rows = [r for r in rows if r[7] in (side, "") and r[1] != "dislocation_cm"]
        for m in dict.fromkeys(r[0] for r in rows):
            mine = [r for r in rows if r[0] == m]
            better = [r for r in mine if r[6] < alpha and r[4] < r[5]]
            worse = [r for r in mine if r[6] < alpha and r[4] > r[5]]

            def fmt(r: tuple) -> str:
                unit = "deg" if r[1].startswith("angle") else "cm"
                what = f"{r[2]} {r[3]}".strip()
                return f"{what} {r[4]:.2f} vs {r[5]:.2f} {unit} (p_holm {r[6]:.2g})"

            lines.append(
                f"- **{m}**: beats GOM on {len(better)} of {len(mine)} measures"
                + (": " + "; ".join(fmt(r) for r in better) if better else "")
                + "."
            )
            lines.append(
                f"  GOM beats it on {len(worse)}" + (": " + "; ".join(fmt(r) for r in worse) if worse else "") + "."
            )
        lines.append("")
    return "\n".join(lines) + "\n"


def long_records(trials: list[dict[str, list]]) -> dict[str, list]:
    """Per-trial records as one table, with a 1-based ``trial`` column first."""
    out: dict[str, list] = {c: [] for c in ("trial", *RECORD_COLUMNS)}
    for k, r in enumerate(trials):
        out["trial"] += [k + 1] * len(r["measure"])
        for c in RECORD_COLUMNS:
            out[c] += r[c]
    return out


def split_records(long: dict[str, list]) -> list[dict[str, list]]:
    """The inverse of :func:`long_records`: one record dict per trial, in trial order."""
    trials: dict[str, dict[str, list]] = {}
    for i, t in enumerate(long["trial"]):
        d = trials.setdefault(str(t), {c: [] for c in RECORD_COLUMNS})
        for c in RECORD_COLUMNS:
            d[c].append(long[c][i])
    return [trials[k] for k in sorted(trials, key=lambda s: int(float(s)))]


def beyond_table(tables: dict[str, dict[str, list]]) -> dict[str, list]:
    """The three ensemble tables of :func:`ensemble_tables` (with CIs) in one long table.

    Columns: ``table``, ``method``, ``joint`` (the joint, or the joint
    centre), ``side``, ``component`` (empty for distances), ``mean``,
    ``ci95_low``, ``ci95_high``, ``sd``, ``unit`` (deg or cm), ``n_trials``.
    """
    rows: dict[str, list] = {
        c: []
        for c in (
            "table",
            "method",
            "joint",
            "side",
            "component",
            "mean",
            "ci95_low",
            "ci95_high",
            "sd",
            "unit",
            "n_trials",
        )
    }
    for name, unit, mean_col, sd_col, joint_col in (
        ("joint_angle_errors", "deg", "mean_abs_deg", "sd_deg", "joint"),
        ("joint_dislocation", "cm", "mean_cm", "sd_cm", "joint"),
        ("joint_centre_errors", "cm", "mean_cm", "sd_cm", "joint_centre"),
    ):
        t = tables[name]
        for i in range(len(t["method"])):
            comp = t["component"][i] if "component" in t else ""
            vals = (
                name,
                t["method"][i],
                t[joint_col][i],
                t["side"][i],
                comp,
                t[mean_col][i],
                t["ci95_low"][i],
                t["ci95_high"][i],
                t[sd_col][i],
                unit,
                t["n_trials"][i],
            )
            for c, v in zip(rows, vals, strict=True):
                rows[c].append(v)
    return rows


def sweep_points(
    sweep: dict[float, dict[str, list[dict[str, list]]]], *, side: str
) -> dict[str, dict[tuple, list[tuple[float, float]]]]:
    """The amplitude sweep's curves: {method: {(measure, joint, component): [(scale, mean over trials), ...]}}.

    ``sweep`` maps each amplitude scale to ``{method: [trial records]}``;
    rows of ``side`` (and side-less rows) are kept.
    """
    points: dict[str, dict[tuple, list]] = {}
    for scale, records in sweep.items():
        for m, vals in per_trial_values(records).items():
            for (measure, joint, s, comp), v in vals.items():
                if s in (side, ""):
                    points.setdefault(m, {}).setdefault((measure, joint, comp), []).append(
                        (float(scale), float(np.mean(v)))
                    )
    return points
