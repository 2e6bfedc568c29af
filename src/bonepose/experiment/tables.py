"""Per-trial error records and the ensemble result tables.

A trial's errors are a long table of records ``(measure, joint, side,
component, value)`` with the value in the unit the measure names:

=========================  ==========================================
measure                    value
=========================  ==========================================
``angle_mean_abs_deg``     time-averaged |estimated − true| angle
``angle_rms_deg``          RMS over time of the same
``dislocation_cm``         time-averaged joint dislocation
``joint_centre_error_cm``  time-averaged distance from the true centre
=========================  ==========================================

:func:`ensemble_tables` turns the records of all trials into the documented
tables (``results/tables/*.csv``): the mean and sample SD over trials.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np
from numpy.typing import NDArray

from bonepose.angles import COMPONENTS
from bonepose.experiment.metrics import measure_sides, summarise
from bonepose.experiment.stats import bootstrap_ci, bootstrap_indices
from bonepose.methods.registry import paper_methods
from bonepose.model import Model, Poses

__all__ = [
    "trial_records",
    "ensemble_tables",
    "paper_comparison",
    "convergence_table",
    "per_trial_values",
    "PAPER",
    "PAPER_METHODS",
    "RECORD_COLUMNS",
]

RECORD_COLUMNS = ("measure", "joint", "side", "component", "value")

#: Headline numbers stated in the text of Lu & O'Connor (1999), Results.
PAPER = {
    ("dislocation_cm", "dm", "hip"): 3.88,
    ("dislocation_cm", "dm", "knee"): 3.24,
    ("dislocation_cm", "som", "hip"): 1.33,
    ("dislocation_cm", "som", "knee"): 0.69,
    ("dislocation_cm", "ta", "hip"): 0.0,
    ("dislocation_cm", "ta", "knee"): 0.0,
    ("dislocation_cm", "gom", "hip"): 0.0,
    ("dislocation_cm", "gom", "knee"): 0.0,
}


def trial_records(model: Model, poses: Poses, truth: Poses, truth_model: Model | None = None) -> dict[str, list]:
    """One trial's error records, as columns (see the module docstring); ``truth_model`` as in :func:`~bonepose.experiment.metrics.summarise`."""
    s = summarise(model, poses, truth, truth_model)
    cols: dict[str, list] = {c: [] for c in RECORD_COLUMNS}
    where = measure_sides(model)

    def add(measure: str, name: str, component: str, value: float | NDArray) -> None:
        joint, side = where[name]
        cols["measure"].append(measure)
        cols["joint"].append(joint)
        cols["side"].append(side)
        cols["component"].append(component)
        cols["value"].append(float(value))

    for name, v in s["angle_mean_abs"].items():
        for k, c in enumerate(COMPONENTS):
            add("angle_mean_abs_deg", name, c, np.degrees(v[k]))
    for name, v in s["angle_rms"].items():
        for k, c in enumerate(COMPONENTS):
            add("angle_rms_deg", name, c, np.degrees(v[k]))
    for name, v in s["dislocation_mean"].items():
        add("dislocation_cm", name, "", 100.0 * v)
    for name, v in s["joint_centre_error_mean"].items():
        add("joint_centre_error_cm", name, "", 100.0 * v)
    return cols


def _mean_sd(values: list[float]) -> tuple[float, float]:
    v = np.asarray(values, dtype=float)
    return float(np.mean(v)), float(np.std(v, ddof=1)) if v.size > 1 else 0.0


def ensemble_tables(
    records: dict[str, list[dict[str, list]]], ci_seed: int | None = None
) -> dict[str, dict[str, list]]:
    """The documented tables from ``{method: [trial records, ...]}``.

    Returns columns for ``joint_angle_errors``, ``joint_dislocation`` and
    ``joint_centre_errors``, methods in the given order. With ``ci_seed``
    each mean also gets a 95% percentile-bootstrap interval over trials
    (``ci95_low``, ``ci95_high``); one set of 2,000 resamples of the
    trials, drawn from ``default_rng(ci_seed)``, serves every row.
    """

    rng = np.random.default_rng(ci_seed) if ci_seed is not None else None
    groups: dict[tuple, list[float]] = defaultdict(list)
    order: list[tuple] = []  # first-seen order, so the tables' row order is deterministic
    for method, trials in records.items():
        for rec in trials:
            for *key, value in zip(*(rec[c] for c in RECORD_COLUMNS), strict=True):
                full = (method, *key)
                if full not in groups:
                    order.append(full)
                groups[full].append(float(value))

    ci = ("ci95_low", "ci95_high") if rng is not None else ()
    resamples: dict[int, NDArray] = {}
    ang: dict[str, list] = {
        c: [] for c in ("method", "joint", "side", "component", "mean_abs_deg", *ci, "sd_deg", "rms_deg", "n_trials")
    }
    dis: dict[str, list] = {c: [] for c in ("method", "joint", "side", "mean_cm", *ci, "sd_cm", "n_trials")}
    jce: dict[str, list] = {c: [] for c in ("method", "joint_centre", "side", "mean_cm", *ci, "sd_cm", "n_trials")}
    for method, measure, joint, side, comp in order:
        vals = groups[(method, measure, joint, side, comp)]
        if measure not in ("angle_mean_abs_deg", "dislocation_cm", "joint_centre_error_cm"):
            continue
        mean, sd = _mean_sd(vals)
        if rng is not None and len(vals) not in resamples:
            resamples[len(vals)] = bootstrap_indices(rng, len(vals))
        bounds = bootstrap_ci(vals, indices=resamples[len(vals)]) if rng is not None else ()
        if measure == "angle_mean_abs_deg":
            rms = float(np.mean(groups[(method, "angle_rms_deg", joint, side, comp)]))
            for c, v in zip(ang, (method, joint, side, comp, mean, *bounds, sd, rms, len(vals)), strict=True):
                ang[c].append(v)
        elif measure == "dislocation_cm":
            for c, v in zip(dis, (method, joint, side, mean, *bounds, sd, len(vals)), strict=True):
                dis[c].append(v)
        else:
            for c, v in zip(jce, (method, joint, side, mean, *bounds, sd, len(vals)), strict=True):
                jce[c].append(v)
    return {"joint_angle_errors": ang, "joint_dislocation": dis, "joint_centre_errors": jce}


#: The methods of the paper (DM, SOM, TA, GOM) and the BA variant of TA.
PAPER_METHODS = paper_methods()


def paper_comparison(tables: dict[str, dict[str, list]], side: str = "right") -> dict[str, list]:
    """Our ensemble numbers beside the paper's stated figures and orderings.

    The orderings are taken among the paper's own methods (and BA); peers
    and methods beyond the paper are compared in their own tables.
    """
    out: dict[str, list] = {c: [] for c in ("quantity", "method", "joint", "ours", "paper", "unit", "note")}

    def row(q: str, m: str, j: str, ours: object, paper: object, unit: str, note: str) -> None:
        for c, v in zip(out, (q, m, j, ours, paper, unit, note), strict=True):
            out[c].append(v)

    dis = tables["joint_dislocation"]
    for i, (m, j, s) in enumerate(zip(dis["method"], dis["joint"], dis["side"], strict=True)):
        if s == side and ("dislocation_cm", m, j) in PAPER:
            row("dislocation", m, j, dis["mean_cm"][i], PAPER[("dislocation_cm", m, j)], "cm", "Results and Fig. 3a")
    ang = tables["joint_angle_errors"]
    for joint in ("hip", "knee"):
        for comp in ("adduction", "rotation"):
            errs = {
                m: v
                for m, j, s, c, v in zip(
                    ang["method"], ang["joint"], ang["side"], ang["component"], ang["mean_abs_deg"], strict=True
                )
                if j == joint and s == side and c == comp and m in PAPER_METHODS
            }
            if not errs:
                continue
            best, worst = min(errs, key=errs.__getitem__), max(errs, key=errs.__getitem__)
            row(
                f"{comp} error: smallest",
                best,
                joint,
                errs[best],
                "gom",
                "deg",
                "Fig. 2 gives bars, no numbers; the text says GOM is best",
            )
            row(
                f"{comp} error: largest",
                worst,
                joint,
                errs[worst],
                "dm",
                "deg",
                "Fig. 2 gives bars, no numbers; the text says DM is worst",
            )
    jce = tables["joint_centre_errors"]
    hjc = {
        m: v
        for m, c, s, v in zip(jce["method"], jce["joint_centre"], jce["side"], jce["mean_cm"], strict=True)
        if c == "HJC" and s == side and m in PAPER_METHODS
    }
    if hjc:
        best, worst = min(hjc, key=hjc.__getitem__), max(hjc, key=hjc.__getitem__)
        row(
            "HJC error: smallest",
            best,
            "hip",
            hjc[best],
            "gom",
            "cm",
            "Fig. 3b gives bars, no numbers; the text says GOM is best",
        )
        row(
            "HJC error: largest",
            worst,
            "hip",
            hjc[worst],
            "dm",
            "cm",
            "Fig. 3b gives bars, no numbers; the text says DM is worst",
        )
    return out


def convergence_table(flags: dict[str, list[dict[str, NDArray]]]) -> dict[str, list]:
    """Per method: frames, frames flagged (invalid or not converged), mean iterations, from per-frame flags.

    ``flags[m]`` holds one dict per trial with ``valid``, ``converged`` and
    ``iterations`` (N,) as :func:`bonepose.io.poses.read_poses` returns
    them; ``mean_iterations`` is the mean over trials of each trial's mean.
    """
    out: dict[str, list] = {c: [] for c in ("method", "frames", "frames_flagged", "mean_iterations", "n_trials")}
    for method, trials in flags.items():
        frames = flagged = it_mean = 0.0
        for f in trials:
            valid = np.asarray(f["valid"], dtype=bool)
            conv = np.asarray(f["converged"], dtype=bool)
            frames += float(valid.size)
            flagged += float(np.sum(~valid | ~conv))
            it_mean += float(np.asarray(f["iterations"], dtype=float).mean())
        out["method"].append(method)
        out["frames"].append(int(frames))
        out["frames_flagged"].append(int(flagged))
        out["mean_iterations"].append(it_mean / max(len(trials), 1))
        out["n_trials"].append(len(trials))
    return out


def per_trial_values(
    records: dict[str, list[dict[str, list]]],
    measures: tuple[str, ...] = ("angle_mean_abs_deg", "dislocation_cm", "joint_centre_error_cm"),
) -> dict[str, dict[tuple, NDArray]]:
    """{method: {(measure, joint, side, component): (n_trials,) values}} from trial records."""
    out: dict[str, dict[tuple, list]] = {}
    for method, trials in records.items():
        d: dict[tuple, list] = {}
        for rec in trials:
            for *key, value in zip(*(rec[c] for c in RECORD_COLUMNS), strict=True):
                if key[0] in measures:
                    d.setdefault(tuple(key), []).append(float(value))
        out[method] = d
    return {m: {k: np.asarray(v) for k, v in d.items()} for m, d in out.items()}
