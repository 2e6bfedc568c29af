"""A cohort's summaries: each subject's cycles averaged per condition, and the cohort's tables.

From each trial's outputs (:func:`bonepose.lab.pipeline.reconstruct_files`):

- :func:`subject_cycles` pools a subject's ``cycles.csv`` by condition:
  per condition, side, joint and percent of the cycle, the mean and SD
  (over every cycle of the condition's trials, each cycle counting once)
  of each component, in degrees. Its columns: condition, side, percent,
  joint, cycles, trials, then ``{sagittal,frontal,transverse}_{mean,sd}_deg``
  (the SD NaN with one cycle).
- :func:`subject_spatiotemporal` pools a subject's ``spatiotemporal.csv``
  by condition and side: each parameter's mean over the trials, weighted by
  their cycles (so a mean over every cycle for stride time, stance and step
  length), and ``cycles`` and ``trials`` summed. Columns: subject,
  condition, side, trials, then :data:`bonepose.gait.cycles.SPATIOTEMPORAL_COLUMNS`
  without the SDs.
- :func:`kinematic_summary` reads each mean curve's extremes: per subject,
  condition, side, joint and component, its minimum and maximum (deg),
  where in the cycle each falls (%), and its range (deg). Columns:
  :data:`KINEMATIC_COLUMNS`.

- :func:`cohort_conformance` puts together the trials' conformance with Nexus
  (those with a ``reference``, :mod:`bonepose.cgm1.conform`): subject and trial,
  then :data:`bonepose.cgm1.conform.CONFORMANCE_COLUMNS` (its ``trial``, the
  file's name, as ``file``).

Rows come in the order of the trials sheet (conditions in their first
appearance), then side (right, left) and the joints' order.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np

from bonepose.gait.cycles import SPATIOTEMPORAL_COLUMNS
from bonepose.io.tables import read_table
from bonepose.lab.write import fits_poorly

__all__ = [
    "subject_cycles",
    "subject_spatiotemporal",
    "kinematic_summary",
    "cohort_tables",
    "cohort_conformance",
    "trial_row",
    "concat",
    "KINEMATIC_COLUMNS",
    "TRIAL_COLUMNS",
    "COMPONENTS",
]

COMPONENTS = ("sagittal", "frontal", "transverse")
KINEMATIC_COLUMNS = (
    "subject",
    "condition",
    "side",
    "joint",
    "component",
    "cycles",
    "min_deg",
    "min_at_pct",
    "max_deg",
    "max_at_pct",
    "range_deg",
)


def _conditions(trials: Sequence[tuple[str, str, Path]]) -> list[str]:
    return list(dict.fromkeys(c for _, c, _ in trials))


def _runs(keys: list[tuple]) -> Iterator[tuple[int, int]]:
    """(start, end) of each run of equal consecutive ``keys``: a table's block of rows per curve."""
    start = 0
    while start < len(keys):
        end = start
        while end < len(keys) and keys[end] == keys[start]:
            end += 1
        yield start, end
        start = end


def subject_cycles(trials: Sequence[tuple[str, str, Path]]) -> dict[str, list]:
    """The per-condition cycle averages (see the module) of ``trials``: (trial id, condition, its output folder) each."""

    out: dict[str, list] = {
        c: []
        for c in (
            "condition",
            "side",
            "percent",
            "joint",
            "cycles",
            "trials",
            *(f"{c}_{m}_deg" for c in COMPONENTS for m in ("mean", "sd")),
        )
    }
    for condition in _conditions(trials):
        curves: dict[tuple[str, str], list[np.ndarray]] = {}
        sources: dict[tuple[str, str], set[str]] = {}
        pct: np.ndarray | None = None
        for tid, cond, folder in trials:
            if cond != condition:
                continue
            t = read_table(Path(folder) / "cycles.csv")
            if not t.get("side"):
                continue
            keys = list(zip(t["side"], t["cycle"], t["joint"], strict=True))
            values = np.column_stack([np.asarray(t[f"{c}_deg"], dtype=float) for c in COMPONENTS])
            for start, end in _runs(keys):  # one block of POINTS rows per (side, cycle, joint)
                side, _, joint = keys[start]
                curves.setdefault((side, joint), []).append(values[start:end])
                sources.setdefault((side, joint), set()).add(tid)
                pct = np.asarray(t["percent"][start:end], dtype=float)
        for side in ("right", "left"):
            for joint in dict.fromkeys(j for s, j in curves if s == side):
                c = np.stack(curves[(side, joint)])
                m = c.mean(axis=0)
                sd = c.std(axis=0, ddof=1) if len(c) > 1 else np.full_like(m, np.nan)
                n = m.shape[0]
                out["condition"] += [condition] * n
                out["side"] += [side] * n
                out["percent"] += list(pct) if pct is not None else []
                out["joint"] += [joint] * n
                out["cycles"] += [len(c)] * n
                out["trials"] += [len(sources[(side, joint)])] * n
                for k, comp in enumerate(COMPONENTS):
                    out[f"{comp}_mean_deg"] += m[:, k].tolist()
                    out[f"{comp}_sd_deg"] += sd[:, k].tolist()
    return out


def subject_spatiotemporal(subject: str, trials: Sequence[tuple[str, str, Path]]) -> dict[str, list]:
    """A subject's spatio-temporal parameters per condition and side (see the module)."""

    params = [c for c in SPATIOTEMPORAL_COLUMNS[2:] if "_sd_" not in c]
    out: dict[str, list] = {c: [] for c in ("subject", "condition", "side", "trials", "cycles", *params)}
    for condition in _conditions(trials):
        tables = [read_table(Path(f) / "spatiotemporal.csv") for _, c, f in trials if c == condition]
        for side in ("right", "left"):
            rows = [{c: t[c][k] for c in t} for t in tables for k, s in enumerate(t["side"]) if s == side]
            rows = [r for r in rows if r["cycles"] > 0]
            w = np.asarray([r["cycles"] for r in rows], dtype=float)
            out["subject"].append(subject)
            out["condition"].append(condition)
            out["side"].append(side)
            out["trials"].append(len(rows))
            out["cycles"].append(int(w.sum()))
            for p in params:
                v = np.asarray([r[p] for r in rows], dtype=float)
                ok = np.isfinite(v)
                out[p].append(float(np.sum(w[ok] * v[ok]) / np.sum(w[ok])) if ok.any() else float("nan"))
    return out


def kinematic_summary(subject: str, cycles: dict[str, list]) -> dict[str, list]:
    """The extremes of each of ``cycles``' mean curves (:func:`subject_cycles`' table) for ``subject`` (see the module)."""
    out: dict[str, list] = {c: [] for c in KINEMATIC_COLUMNS}
    keys = list(zip(cycles["condition"], cycles["side"], cycles["joint"], strict=True))
    pct = np.asarray(cycles["percent"], dtype=float)
    for start, end in _runs(keys):
        condition, side, joint = keys[start]
        for comp in COMPONENTS:
            m = np.asarray(cycles[f"{comp}_mean_deg"][start:end], dtype=float)
            if not np.isfinite(m).any():
                continue
            lo, hi = int(np.nanargmin(m)), int(np.nanargmax(m))
            row = (
                subject,
                condition,
                side,
                joint,
                comp,
                cycles["cycles"][start],
                float(m[lo]),
                float(pct[start + lo]),
                float(m[hi]),
                float(pct[start + hi]),
                float(m[hi] - m[lo]),
            )
            for c, v in zip(KINEMATIC_COLUMNS, row, strict=True):
                out[c].append(v)
    return out


def concat(tables: Sequence[dict[str, list]]) -> dict[str, list]:
    """Tables with the same columns, one after another."""
    if not tables:
        return {}
    out: dict[str, list] = {c: [] for c in tables[0]}
    for t in tables:
        for c in out:
            out[c] += list(t[c])
    return out


#: ``trials.csv``'s columns: each trial's counts, from its ``summary.json``.
TRIAL_COLUMNS = (
    "subject", "trial", "condition", "file", "frames", "frames_converged", "frames_flagged", "frames_undetermined",
    "frames_with_outliers", "events_from", "cycles_right", "cycles_left", "markers_fit_poorly", "warnings",
)  # fmt: skip


def trial_row(subject: str, trial: str, condition: str, file: str, summary: dict) -> tuple:
    """One row of ``trials.csv`` (:data:`TRIAL_COLUMNS`) from a trial's ``summary.json``."""

    poor = sum(1 for v in summary.get("markers", {}).values() if fits_poorly(v))
    warnings = len(summary.get("gait_warnings", [])) + len(summary.get("joint_centres", {}).get("warnings", []))
    cycles = summary.get("cycles", {})
    return (
        subject, trial, condition, file, summary["frames"], summary["frames_converged"], summary["frames_flagged"], summary["frames_undetermined"],
        summary["frames_with_outliers"], summary["events"]["cycles_from"], cycles.get("right", 0), cycles.get("left", 0), poor, warnings,
    )  # fmt: skip


def cohort_tables(
    results: str | Path, subjects: Sequence[str], trials: Sequence[tuple[str, str, str, str]]
) -> dict[str, dict[str, list]]:
    """The cohort's three tables from ``results``' subject folders: ``spatiotemporal`` and ``kinematics`` (every subject's, one after
    another) and ``trials`` (a row per trial of ``trials``: subject, trial id, condition, file; :data:`TRIAL_COLUMNS`)."""

    root = Path(results)
    out = {
        name: concat([read_table(root / s / f"{name}.csv") for s in subjects])
        for name in ("spatiotemporal", "kinematics")
    }
    for table in out.values():  # counts read back as floats
        for c in ("trials", "cycles"):
            if c in table:
                table[c] = [int(v) for v in table[c]]
    rows: dict[str, list] = {c: [] for c in TRIAL_COLUMNS}
    for subject, trial, condition, file in trials:
        with open(root / subject / trial / "summary.json", encoding="utf-8") as f:
            row = trial_row(subject, trial, condition, file, json.load(f))
        for c, v in zip(TRIAL_COLUMNS, row, strict=True):
            rows[c].append(v)
    out["trials"] = rows
    return out


def cohort_conformance(trials: Sequence[tuple[str, str, Path]]) -> dict[str, list]:
    """The trials' conformance tables, one after another (see the module): ``trials`` is (subject, trial, the folder holding
    its ``conformance.csv``)."""
    tables = []
    for subject, trial, folder in trials:
        t = read_table(Path(folder) / "conformance.csv")
        n = len(next(iter(t.values()), []))
        t = {"subject": [subject] * n, "trial": [trial] * n, "file": t.pop("trial"), **t}
        t["frames"] = [int(v) for v in t["frames"]]
        tables.append(t)
    return concat(tables)
