"""How a hip-centre error spreads through each method: the centre-study stage, beside ``beyond``.

The truth is the paper's simulation (the calibrated model with Bell's hip
centre, its true motion and its artefact draws). Each reconstruction model
is the same static calibration with the hip centre moved away from the
truth's (:func:`bonepose.calibration.static.recalibrate`, so its thigh frame is
rebuilt from the moved centre, as a lab's would be):

- ``none``: the true centre;
- ``harrington_sd``: per trial and per axis N(0, σ) with σ Harrington et
  al. (2007)'s leave-one-out errors (:data:`~bonepose.calibration.hip_centre.HARRINGTON_SD_M`),
  drawn from the study's own stream, ``SeedSequence([seed, STREAM])``;
- ``x+2cm`` ...: a fixed offset along one pelvis axis, + anterior (x),
  superior (y) or lateral (z, so mirrored on the left).

The methods (:data:`STUDY_METHODS`): DM, SOM and GOM with the moved centre;
``gom_score``, GOM with the hip centre SCoRE finds in the same trial's SOM
poses (it does not depend on the condition: the pelvis frame, and so the
SCoRE centre in it, is the same in every model); and ``gom_sc``
(:mod:`bonepose.methods.selfcal`), which starts from the moved centre with
its regression prior.

Every trial is scored as in the paper's tables
(:func:`bonepose.experiment.tables.trial_records`) against the truth's own model, and
:func:`summary_table` and :func:`tests_table` give the means with 95%
bootstrap intervals and the paired tests against GOM, Holm-corrected over
each condition's family.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from bonepose.calibration.functional import functional_centres
from bonepose.calibration.hip_centre import HARRINGTON_SD_M
from bonepose.calibration.static import recalibrate, static_frames
from bonepose.experiment.settings import SimulationSettings
from bonepose.experiment.simulation import simulate_trials
from bonepose.experiment.stats import bootstrap_ci, bootstrap_indices, paired_tests, summary_cell
from bonepose.experiment.tables import trial_records
from bonepose.experiment.truth import Truth
from bonepose.methods import reconstruct, reconstruct_trials
from bonepose.methods.gom import GomOptions
from bonepose.model import SIDE_SIGN, SIDE_SUFFIX, Model, Poses

Array = NDArray[np.float64]

__all__ = [
    "Condition",
    "conditions",
    "displaced",
    "score_model",
    "study_records",
    "summary_table",
    "tests_table",
    "score_sweep",
    "study_report",
    "STUDY_METHODS",
    "STUDY_LABELS",
    "STREAM",
    "RECORD_COLUMNS",
]

#: The study's methods, in table order.
STUDY_METHODS = ("dm", "som", "gom", "gom_score", "gom_sc")
#: Their labels in figures and text.
STUDY_LABELS = {"dm": "DM", "som": "SOM", "gom": "GOM", "gom_score": "GOM+SCoRE", "gom_sc": "GOM_SC"}
#: The second word of the study's seed sequence, so its draws are its own.
STREAM = 18
#: The measures kept from each trial's records.
MEASURES = ("angle_rms_deg", "joint_centre_error_cm")
RECORD_COLUMNS = ("condition", "axis", "offset_cm", "method", "trial", "measure", "joint", "side", "component", "value")


@dataclass(frozen=True)
class Condition:
    """A displacement of the hip centre: ``offset_m`` (3,) in the pelvis frame (z lateral), or None for a random draw per trial."""

    name: str
    axis: str
    offset_m: tuple[float, float, float] | None

    @property
    def offset_cm(self) -> float:
        return float("nan") if self.offset_m is None else round(100.0 * float(np.linalg.norm(self.offset_m)), 6)


def conditions(offsets_m: list[float], axes: str = "xyz") -> list[Condition]:
    """``none``, ``harrington_sd``, then each offset along each axis (``x+1cm`` ...)."""
    out = [Condition("none", "", (0.0, 0.0, 0.0)), Condition("harrington_sd", "xyz", None)]
    for a in axes:
        for d in offsets_m:
            v = [0.0, 0.0, 0.0]
            v["xyz".index(a)] = float(d)
            out.append(Condition(f"{a}+{100 * float(d):g}cm", a, (v[0], v[1], v[2])))
    return out


def displaced(model: Model, offset_m: Array) -> Model:
    """``model`` with every hip centre moved by ``offset_m`` (3,) in the pelvis frame (z lateral on each side), frames rebuilt."""
    frames = static_frames(model)
    centres = {}
    for side in model.meta["sides"]:
        sfx = SIDE_SUFFIX[side]
        d = np.asarray(offset_m, dtype=float) * np.array([1.0, 1.0, SIDE_SIGN[side]])
        centres[f"HJC{sfx}"] = frames[f"thigh{sfx}"].origin_m + frames["pelvis"].R @ d
    return recalibrate(model, centres)


def score_model(model: Model, markers: Array) -> Model:
    """``model`` with the hip centres SCoRE finds in this trial's SOM poses (whether or not they are determined)."""

    som = reconstruct("som", model, markers)
    fits = functional_centres(model, som.poses, hips=True)
    pelvis = static_frames(model)["pelvis"]
    return recalibrate(
        model, {f"HJC{SIDE_SUFFIX[side]}": pelvis.R @ fit.parent_m + pelvis.origin_m for side, fit in fits.hips.items()}
    )


def _keep(rec: dict[str, list]) -> list[tuple]:
    return [
        row
        for row in zip(*(rec[c] for c in ("measure", "joint", "side", "component", "value")), strict=True)
        if row[0] in MEASURES
    ]


def study_records(
    model: Model,
    truth: Truth,
    sim: SimulationSettings,
    conds: list[Condition],
    *,
    methods: tuple[str, ...] = STUDY_METHODS,
    gom_options: GomOptions = GomOptions(),
    progress: Callable[[int, int], object] | None = None,
) -> dict[str, list]:
    """Every method on every trial of ``sim`` under every condition: the long records (:data:`RECORD_COLUMNS`)."""
    trials = [t.markers for t in simulate_trials(model, truth, sim)]
    n = len(trials)
    rng = np.random.default_rng(np.random.SeedSequence([int(sim.seed), STREAM]))
    draws = rng.standard_normal((n, 3)) * HARRINGTON_SD_M
    out: dict[str, list] = {c: [] for c in RECORD_COLUMNS}

    def add(cond: Condition, method: str, k: int, rec_model: Model, poses: Poses) -> None:
        for measure, joint, side, comp, value in _keep(trial_records(rec_model, poses, truth.poses, model)):
            for c, v in zip(
                RECORD_COLUMNS,
                (cond.name, cond.axis, cond.offset_cm, method, k, measure, joint, side, comp, value),
                strict=True,
            ):
                out[c].append(v)

    score_recs = None
    if "gom_score" in methods:
        score_recs = []
        for m in trials:
            sm = score_model(model, m)
            score_recs.append((sm, reconstruct("gom", sm, m, gom_options).poses))
    for ci, cond in enumerate(conds):
        if cond.offset_m is None:
            models = [displaced(model, draws[k]) for k in range(n)]
        else:
            one = (
                displaced(model, np.asarray(cond.offset_m)) if np.any(cond.offset_m) else model
            )  # no offset: the truth's own model
            models = [one] * n
        for method in methods:
            if method == "gom_score":
                assert score_recs is not None
                for k, (sm, poses) in enumerate(score_recs):
                    add(cond, method, k, sm, poses)
                continue
            if cond.offset_m is None:
                recs = [reconstruct(method, models[k], trials[k], gom_options) for k in range(n)]
            else:
                recs = reconstruct_trials(method, models[0], trials, gom_options)
            for k, rec in enumerate(recs):
                add(cond, method, k, rec.model or models[k], rec.poses)
        if progress is not None:
            progress(ci + 1, len(conds))
    return out


def _groups(records: dict[str, list]) -> tuple[dict[tuple, dict[str, dict[tuple, list[float]]]], list[tuple]]:
    """records → {(condition, axis, offset): {method: {(measure, joint, side, component): [value per trial]}}}, conditions in order."""
    by: dict[tuple, dict[str, dict[tuple, list[float]]]] = defaultdict(lambda: defaultdict(lambda: defaultdict(list)))
    order: list[tuple] = []
    for cond, axis, off, method, _k, measure, joint, side, comp, value in zip(
        *(records[c] for c in RECORD_COLUMNS), strict=True
    ):
        offset = (
            None if off in ("", None) or not np.isfinite(float(off)) else float(off)
        )  # a random draw has none (NaN is no dict key)
        key = (cond, axis, offset)
        if key not in by:
            order.append(key)
        by[key][method][(measure, joint, side, comp)].append(float(value))
    return by, order


def _written(key: tuple) -> tuple:
    """A condition's key as the tables write it: no offset (a random draw) as NaN, an empty cell."""
    return (key[0], key[1], float("nan") if key[2] is None else key[2])


def summary_table(records: dict[str, list], ci_seed: int) -> dict[str, list]:
    """Per condition, method and measure: the mean over trials with its 95% percentile-bootstrap interval, and the SD.

    One set of resamples of the trials, from ``default_rng(ci_seed)``, serves every row.
    """

    rng = np.random.default_rng(ci_seed)
    by, order = _groups(records)
    cols: dict[str, list] = {
        c: []
        for c in (
            "condition",
            "axis",
            "offset_cm",
            "method",
            "measure",
            "joint",
            "side",
            "component",
            "mean",
            "ci95_low",
            "ci95_high",
            "sd",
            "n_trials",
        )
    }
    idx: dict[int, NDArray] = {}
    for key in order:
        for method, measures in by[key].items():
            for mkey, vals in measures.items():
                row = (*_written(key), method, *mkey, *summary_cell(vals, rng, idx))
                for c, x in zip(cols, row, strict=True):
                    cols[c].append(x)
    return cols


def tests_table(records: dict[str, list]) -> dict[str, list]:
    """Per condition, the Wilcoxon signed-rank test of every method against GOM, trial by trial, Holm-corrected over the condition's tests."""

    by, order = _groups(records)
    cols: dict[str, list] = defaultdict(list)
    for key in order:
        values = {m: {k: np.asarray(v) for k, v in measures.items()} for m, measures in by[key].items()}
        if "gom" not in values:
            continue
        t = paired_tests(values, reference="gom")
        n = len(t["method"])
        for c, x in zip(("condition", "axis", "offset_cm"), _written(key), strict=True):
            cols[c] += [x] * n
        for c, v in t.items():
            cols[c] += v
    return dict(cols)


def score_sweep(
    model: Model, truth: Truth, sim: SimulationSettings, scales: list[float], ci_seed: int
) -> dict[str, list]:
    """SCoRE's hip centre from each simulated trial's SOM poses, with the artefact's amplitude limits scaled.

    Per scale and side: the mean distance from the true centre (cm) with its
    95% bootstrap interval, the median, the median sensitivity (cm, see
    :mod:`bonepose.calibration.functional`) and the trials whose fit counts as
    determined. Scale 0 is the artefact-free check (the error is then 0).
    """

    rng = np.random.default_rng(ci_seed)
    cols: dict[str, list] = {
        c: []
        for c in (
            "scale",
            "side",
            "n_trials",
            "mean_error_cm",
            "ci95_low",
            "ci95_high",
            "median_error_cm",
            "median_sensitivity_cm",
            "determined_trials",
        )
    }
    true_local = {side: np.array(c) for side, c in model.meta["hip_joint_centres_m"].items()}
    idx = None
    for scale in scales:
        if scale > 0:
            trials = [
                t.markers
                for t in simulate_trials(model, truth, replace(sim, artefact=sim.artefact.scaled(float(scale))))
            ]
        else:
            trials = [truth.markers] * int(sim.trials)
        err: dict[str, list[float]] = defaultdict(list)
        sens: dict[str, list[float]] = defaultdict(list)
        det: dict[str, int] = defaultdict(int)
        for markers in trials:
            fits = functional_centres(model, reconstruct("som", model, markers).poses, hips=True)
            for side, f in fits.hips.items():
                err[side].append(100.0 * float(np.linalg.norm(f.parent_m - true_local[side])))
                sens[side].append(100.0 * f.sensitivity_m)
                det[side] += int(f.determined)
        for side in err:
            v = np.asarray(err[side])
            if idx is None:
                idx = bootstrap_indices(rng, v.size)
            lo, hi = bootstrap_ci(v, indices=idx)
            for c, x in zip(
                cols,
                (
                    float(scale),
                    side,
                    int(v.size),
                    float(v.mean()),
                    lo,
                    hi,
                    float(np.median(v)),
                    float(np.median(sens[side])),
                    det[side],
                ),
                strict=True,
            ):
                cols[c].append(x)
    return cols


def _row(
    table: dict[str, list], condition: str, method: str, measure: str, joint: str, side: str, component: str
) -> int | None:
    """The index of one (condition, method, measure, joint, side, component) row of a summary or tests table, None if absent."""
    want = (condition, method, measure, joint, side, component)
    keys = zip(
        table["condition"],
        table["method"],
        table["measure"],
        table["joint"],
        table["side"],
        table["component"],
        strict=True,
    )
    return next((k for k, (*head, comp) in enumerate(keys) if (*head, str(comp)) == want), None)


def _cell(summary: dict[str, list], *key: str) -> tuple[float, float, float]:
    """(mean, CI low, CI high) of one summary row (NaN if absent)."""
    k = _row(summary, *key)
    return (
        (float("nan"),) * 3
        if k is None
        else (float(summary["mean"][k]), float(summary["ci95_low"][k]), float(summary["ci95_high"][k]))
    )


def _test(tests: dict[str, list], *key: str) -> tuple[float, float]:
    """(mean difference method − GOM, Holm p) of one test (NaN if absent)."""
    k = _row(tests, *key)
    return (float("nan"),) * 2 if k is None else (float(tests["mean_difference"][k]), float(tests["p_holm"][k]))


#: What the report follows: (measure, joint, component, label).
_QUANTITIES = (
    ("joint_centre_error_cm", "HJC", "", "HJC error (cm)"),
    ("angle_rms_deg", "hip", "flexion", "hip flexion RMS (deg)"),
    ("angle_rms_deg", "hip", "adduction", "hip adduction RMS (deg)"),
    ("angle_rms_deg", "hip", "rotation", "hip rotation RMS (deg)"),
    ("angle_rms_deg", "knee", "flexion", "knee flexion RMS (deg)"),
)


def study_report(
    summaries: dict[str, dict[str, list]],
    tests: dict[str, dict[str, list]],
    sweep: dict[str, list],
    *,
    offsets_m: list[float],
    hip_range_deg: tuple[float, float, float],
    side: str = "right",
    alpha: float = 0.05,
) -> str:
    """The study's answers in words, from its tables: per artefact model, how each method degrades, GOM against SOM, SCoRE, and gom_sc.

    ``hip_range_deg``: the true motion's range of hip flexion, adduction and rotation (deg).
    """
    worst = f"{100 * max(offsets_m):g}cm"
    two = f"{100 * sorted(offsets_m, key=lambda d: abs(d - 0.02))[0]:g}cm"
    lines = ["# How hip-centre error spreads through each method", ""]
    lines.append(
        f"The {side} hip centre of the reconstruction model is moved from the truth's, its thigh frame rebuilt from the static trial; "
        "every method then reconstructs the same simulated trials. Means over trials with 95% bootstrap intervals are in "
        "`results/tables/centre_study_<artefact>.csv`, the paired tests against GOM (Wilcoxon, Holm over each condition) in "
        "`centre_study_<artefact>_vs_gom.csv`. Offsets are along the pelvis's axes: x anterior, y superior, z lateral."
    )
    for art, summ in summaries.items():
        tt = tests[art]
        n = int(summ["n_trials"][0]) if summ["n_trials"] else 0
        lines += [
            "",
            f"## {art} artefact ({n} trials per condition)",
            "",
            f"**How fast each method degrades** (at the true centre → at {worst} along each axis):",
            "",
        ]
        lines.append("| method | axis | " + " | ".join(q[3] for q in _QUANTITIES) + " |")
        lines.append("|---|---|" + "---|" * len(_QUANTITIES))
        for method in STUDY_METHODS:
            if method == "gom_score":
                continue
            for a in "xyz":
                cells = []
                for measure, joint, comp, _ in _QUANTITIES:
                    v0 = _cell(summ, "none", method, measure, joint, side, comp)[0]
                    v3 = _cell(summ, f"{a}+{worst}", method, measure, joint, side, comp)[0]
                    cells.append(f"{v0:.2f} → {v3:.2f}")
                lines.append(f"| {STUDY_LABELS[method]} | {a} | " + " | ".join(cells) + " |")
        # GOM against SOM
        som_wins = []
        margins = []
        conds = list(dict.fromkeys(summ["condition"]))
        for cond in conds:
            for measure, joint, comp, label in _QUANTITIES[1:]:
                d, p = _test(tt, cond, "som", measure, joint, side, comp)
                margins.append((-d, cond, label))
                if d < 0 and p < alpha:
                    som_wins.append(f"{label} at {cond} (SOM lower by {-d:.2f}, Holm p = {p:.2g})")
        lines.append("")
        if som_wins:
            lines.append("**GOM against SOM:** SOM is significantly better than GOM for " + "; ".join(som_wins) + ".")
        else:
            m, cond, label = min(margins)
            lines.append(
                f"**GOM against SOM:** GOM keeps its advantage in every condition and every angle; its narrowest lead is {-m:.2f} deg ({label}, {cond})."
            )
        # SCoRE from the same trial
        sc = _cell(summ, "none", "gom_score", "joint_centre_error_cm", "HJC", side, "")
        lines += [
            "",
            f"**SCoRE from the same trial:** GOM with SCoRE's centre is {sc[0]:.2f} cm (95% CI {sc[1]:.2f}–{sc[2]:.2f}) from the true hip centre on average, against the 1.5 cm asked; "
            + ("it recovers it." if sc[0] <= 1.5 else "it does not recover it (the sweep below says why)."),
        ]
        # gom_sc at 2 cm
        lines += ["", f"**gom_sc against GOM with the displaced centre, at {two}:**", ""]
        lines.append(
            "| offset | "
            + " | ".join(f"{q[3]}: GOM / GOM_SC (Holm p)" for q in (_QUANTITIES[0], _QUANTITIES[2], _QUANTITIES[3]))
            + " | gom_sc better on all three |"
        )
        lines.append("|---|---|---|---|---|")
        for a in "xyz":
            cond = f"{a}+{two}"
            cells, better = [], True
            for measure, joint, comp, _ in (_QUANTITIES[0], _QUANTITIES[2], _QUANTITIES[3]):
                g = _cell(summ, cond, "gom", measure, joint, side, comp)[0]
                s_ = _cell(summ, cond, "gom_sc", measure, joint, side, comp)[0]
                d, p = _test(tt, cond, "gom_sc", measure, joint, side, comp)
                better &= bool(d < 0 and p < alpha)
                cells.append(f"{g:.2f} / {s_:.2f} ({p:.2g})")
            lines.append(f"| {cond} | " + " | ".join(cells) + f" | {'yes' if better else 'no'} |")
    if sweep["scale"]:
        lines += [
            "",
            "## Why SCoRE cannot find the centre in one simulated gait cycle",
            "",
            "SCoRE on the SOM poses of the simulated trials, the artefact's amplitude limits scaled (scale 1 is the paper's):",
            "",
        ]
        lines.append(
            "| artefact scale | side | mean error (cm) | 95% CI | median sensitivity (cm) | trials determined |"
        )
        lines.append("|---|---|---|---|---|---|")
        for k in range(len(sweep["scale"])):
            lines.append(
                f"| {sweep['scale'][k]:g} | {sweep['side'][k]} | {sweep['mean_error_cm'][k]:.2f} | {sweep['ci95_low'][k]:.2f}–{sweep['ci95_high'][k]:.2f} | {sweep['median_sensitivity_cm'][k]:.1f} | {sweep['determined_trials'][k]}/{sweep['n_trials'][k]} |"
            )
        flex_deg, add_deg, rot_deg = hip_range_deg
        lines += [
            "",
            f"The error grows in proportion to the artefact. The true cycle moves the hip through {flex_deg:.0f} deg of flexion but only {add_deg:.0f} deg of adduction and {rot_deg:.0f} deg of rotation, "
            "so the system SCoRE solves is nearly singular in the directions gait barely explores (the sensitivity, the residual's effect on the centre, is tens of cm), "
            "and the thigh cluster's deformation, seen from the pelvis, moves the centre as much as a real shift would. A functional trial with a wide star arc is what SCoRE needs.",
        ]
    return "\n".join(lines) + "\n"
