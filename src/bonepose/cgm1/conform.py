"""Conformance with Nexus: bonepose's Plug-in Gait against Nexus's own outputs, on a lab's files (``bonepose conform``).

A C3D that Nexus processed holds Plug-in Gait's outputs as points (``LHipAngles`` ...; some
files label them ``LHipAnglesV`` or ``LViconHipAngles``) and the subject's measurements in its
``PROCESSING`` group. :func:`conform_trials` calibrates bonepose's CGM1 on the static
(:func:`bonepose.cgm1.pipeline.run_cgm1`, ``--method pig``), computes every movement trial's
angles, and compares them with Nexus's, output by output, side by side and component by
component: the frames both have, the mean and largest absolute difference (deg), the signed
mean and Pearson's r. Differences are taken modulo whole turns (Nexus, like bonepose, keeps
each output continuous over time, so the same rotation may be stored 360° apart).

It also compares the calibration with the values Nexus stored in the static's ``PROCESSING``
group (:meth:`bonepose.cgm1.model.CGM1Calibration.nexus_offsets`), and where the static foot
offsets differ it tries the other foot-flat setting and says whether that one matches.

The verdict holds when every angle output is within :data:`TOLERANCE_MEAN_DEG` (mean) and
:data:`TOLERANCE_MAX_DEG` (max). The map, where none is given, is Plug-in Gait's
(:func:`plugin_gait_map`), adapted to the static's labels: PSIS or SACR, a KAD, the medial
malleoli.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from bonepose._shared.atomic import atomic_write_text
from bonepose.cgm1.model import ANGLE_NAMES, KAD_LANDMARKS, MED_LANDMARK, calibrate_cgm1
from bonepose.cgm1.pipeline import run_cgm1
from bonepose.cgm1.subject import Subject
from bonepose.exceptions import InputError
from bonepose.io.c3d import c3d_labels, read_c3d_metadata, read_c3d_points
from bonepose.io.inputs import MAX_TEXT_BYTES, MAX_TRIAL_BYTES, check_input_file, read_trial
from bonepose.io.markermap import MarkerMap, load_markermap, load_yaml, markermap_from_dict
from bonepose.io.outset import OutputSet
from bonepose.io.shipped import resolve_map
from bonepose.io.tables import write_csv
from bonepose.model import LEGS, SIDE_PREFIX

__all__ = [
    "TOLERANCE_MEAN_DEG",
    "TOLERANCE_MAX_DEG",
    "COMPONENTS",
    "CONFORMANCE_COLUMNS",
    "Conformance",
    "conform_trials",
    "conform_files",
    "CONFORM_OUTPUTS",
    "nexus_angles",
    "nexus_label_variants",
    "plugin_gait_map",
]

#: The tolerance of the verdict: every angle output's mean and largest |difference| from Nexus (deg).
TOLERANCE_MEAN_DEG = 1e-3
TOLERANCE_MAX_DEG = 1e-2
#: The three components of each output, in Plug-in Gait's order.
COMPONENTS = ("sagittal", "frontal", "transverse")
#: The columns of ``conformance.csv``.
CONFORMANCE_COLUMNS = (
    "trial",
    "output",
    "side",
    "component",
    "nexus_label",
    "frames",
    "mean_abs_deg",
    "max_abs_deg",
    "signed_mean_deg",
    "r",
)
#: The calibration values compared, with their tolerance (rad): Nexus stores them to float precision.
_CALIBRATION_TOLERANCE_RAD = 1e-4


def nexus_label_variants(name: str) -> tuple[str, ...]:
    """The labels Nexus writes output ``name`` (``LHipAngles``) under: as is, with a ``V`` suffix, with ``Vicon`` after the side."""
    return (name, name + "V", name[0] + "Vicon" + name[1:])


def nexus_angles(path: Path, names: list[str]) -> dict[str, tuple[str, NDArray[np.float64]]]:
    """Nexus's angle outputs in a C3D: ``{name: (label found, (N, 3) deg, NaN in its gaps)}`` for each name whose label (or a
    variant, :func:`nexus_label_variants`) the file holds."""
    labels = set(c3d_labels(path))
    found = {n: next((v for v in nexus_label_variants(n) if v in labels), None) for n in names}
    wanted = [v for v in found.values() if v is not None]
    raw = read_c3d_points(path, wanted, gaps=True) if wanted else {}
    return {n: (v, raw[v]) for n, v in found.items() if v is not None}


def plugin_gait_map(static: Path, base: str | Path = "plugin_gait") -> MarkerMap:
    """Plug-in Gait's marker map adapted to a static trial's labels: the sacrum where the static has SACR and no PSIS, the
    KAD on each side whose static has its KAX, KD1 and KD2, the medial malleolus where it also has MED."""
    path = resolve_map(base, "marker map")
    raw = load_yaml(path.read_text(encoding="utf-8"))
    assert isinstance(raw, dict)
    labels = set(c3d_labels(static)) if static.suffix.lower() == ".c3d" else set(read_trial(static).labels)
    pelvis = raw["pelvis"]
    if "SACR" in labels and not {"RPSI", "LPSI"} <= labels:
        pelvis["cluster"] = [m for m in pelvis["cluster"] if m not in ("RPSI", "LPSI")] + ["SACR"]
        pelvis["landmarks"] = {k: v for k, v in pelvis["landmarks"].items() if not k.startswith("psis")} | {
            "sacrum": "SACR"
        }
    adapted = []
    for side in LEGS:
        p = SIDE_PREFIX[side]
        kad = [p + m for m in ("KAX", "KD1", "KD2")]
        if all(m in labels for m in kad):
            raw[side]["thigh"]["landmarks"].update(dict(zip(KAD_LANDMARKS, kad, strict=True)))
            adapted.append(f"{side} KAD")
            if p + "MED" in labels:
                raw[side]["shank"]["landmarks"][MED_LANDMARK] = p + "MED"
                adapted.append(f"{side} medial malleolus")
    name = f"{path.stem} for {static.name}" + (f" ({', '.join(adapted)})" if adapted else "")
    raw["name"] = name
    return markermap_from_dict(raw, source=f"{path} adapted to {static.name}")


@dataclass
class Conformance:
    """What :func:`conform_trials` found: the rows of ``conformance.csv`` (:data:`CONFORMANCE_COLUMNS`), one row per trial
    (frames, outputs compared, the worst mean and max, seconds), the calibration against Nexus's stored values, notes,
    and the verdict."""

    rows: list[dict] = field(default_factory=list)
    trials: list[dict] = field(default_factory=list)
    calibration: list[dict] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    markers: str = ""

    @property
    def within(self) -> bool:
        return bool(self.rows) and all(_within(r) for r in self.rows)

    def verdict(self) -> str:
        """One line: how many outputs were compared, and whether every one is within the tolerance."""
        if not self.rows:
            return "conform: no Nexus angle output in the trials to compare with"
        worst = max(self.rows, key=lambda r: (r["max_abs_deg"], r["mean_abs_deg"]))
        n_out = len({(r["trial"], r["output"], r["side"]) for r in self.rows})
        bad = sorted({(r["trial"], r["side"][0].upper() + r["output"]) for r in self.rows if not _within(r)})
        head = (
            f"conform: {len(self.trials)} trial(s), {n_out} outputs compared with Nexus; worst "
            f"{worst['side'][0].upper()}{worst['output']} {worst['component']} in {worst['trial']}: "
            f"mean {worst['mean_abs_deg']:.2g}, max {worst['max_abs_deg']:.2g} deg"
        )
        if not bad:
            return f"{head}; all within mean {TOLERANCE_MEAN_DEG:g}, max {TOLERANCE_MAX_DEG:g} deg: CONFORMS"
        listed = ", ".join(f"{o} in {t}" for t, o in bad[:4]) + (" ..." if len(bad) > 4 else "")
        return f"{head}; {len(bad)} beyond mean {TOLERANCE_MEAN_DEG:g} or max {TOLERANCE_MAX_DEG:g} deg ({listed}): DIFFERS"


def _within(row: dict) -> bool:
    return row["frames"] > 0 and row["mean_abs_deg"] <= TOLERANCE_MEAN_DEG and row["max_abs_deg"] <= TOLERANCE_MAX_DEG


def _compare(trial: str, ours: dict[str, NDArray], theirs: dict[str, tuple[str, NDArray]]) -> list[dict]:
    rows = []
    for name, a in ours.items():
        if name not in theirs:
            continue
        label, b = theirs[name]
        if b.shape != a.shape:
            raise InputError(trial, label, f"has {b.shape[0]} frames; the trial's markers have {a.shape[0]}")
        for k, component in enumerate(COMPONENTS):
            ok = np.isfinite(a[:, k]) & np.isfinite(b[:, k])
            d = (a[ok, k] - b[ok, k] + 180.0) % 360.0 - 180.0  # the same rotation a whole turn apart is no difference
            sd = (np.std(a[ok, k]), np.std(b[ok, k]))
            r = float(np.corrcoef(a[ok, k], b[ok, k])[0, 1]) if ok.sum() > 1 and min(sd) > 0 else float("nan")
            rows.append(
                {
                    "trial": trial,
                    "output": name[1:],
                    "side": "right" if name[0] == "R" else "left",
                    "component": component,
                    "nexus_label": label,
                    "frames": int(ok.sum()),
                    "mean_abs_deg": float(np.mean(np.abs(d))) if ok.any() else float("nan"),
                    "max_abs_deg": float(np.max(np.abs(d))) if ok.any() else float("nan"),
                    "signed_mean_deg": float(np.mean(d)) if ok.any() else float("nan"),
                    "r": r,
                }
            )
    return rows


def _calibration_rows(stored: dict[str, float], ours: dict[str, float]) -> list[dict]:
    """Each calibration value of ``ours`` that Nexus stored too, against it (rad; the difference in deg)."""
    rows = []
    for name, value in ours.items():
        if name in stored:
            rows.append(
                {
                    "parameter": name,
                    "bonepose_rad": value,
                    "nexus_rad": stored[name],
                    "difference_deg": math.degrees(value - stored[name]),
                    "within": abs(value - stored[name]) <= _CALIBRATION_TOLERANCE_RAD,
                }
            )
    return rows


def _foot_flat_note(
    static: Path, mmap: MarkerMap, vsk: Path | None, vertical: str | None, foot_flat: bool, stored: dict
) -> str | None:
    """Whether Nexus's stored static foot offsets match the other foot-flat setting (the lab's option, not recorded in the
    C3D), as a note for the user."""
    subject = Subject.from_sources(vsk=vsk, c3d=static, map_marker_diameter_m=mmap.marker_diameter_m)
    other = calibrate_cgm1(
        read_trial(static, vertical=vertical), mmap, subject, foot_flat=not foot_flat
    ).nexus_offsets()
    names = [p + "StaticPlantFlex" for p in "RL"]
    if all(n in stored and abs(other[n] - stored[n]) <= _CALIBRATION_TOLERANCE_RAD for n in names):
        return (
            f"{static.name}: Nexus's static plantarflexion offsets match bonepose's {'without' if foot_flat else 'with'} "
            f"foot flat: run with{'out' if foot_flat else ''} --foot-flat"
        )
    return None


def conform_trials(
    static: Path,
    trials: list[Path],
    *,
    markers: str | Path | None = None,
    vsk: Path | None = None,
    foot_flat: bool = False,
    vertical: str | None = None,
    references: list[Path] | None = None,
) -> Conformance:
    """Run bonepose's Plug-in Gait (``--model cgm1 --method pig``) on each of ``trials`` calibrated on ``static``, and compare
    it with Nexus's outputs in the trials, or in ``references`` (one C3D per trial; see the module). ``markers`` None:
    :func:`plugin_gait_map` of the static."""
    if references is not None and len(references) != len(trials):
        raise InputError(None, "references", f"{len(references)} for {len(trials)} trials: expected one per trial")
    mmap = plugin_gait_map(static) if markers is None else load_markermap(markers)
    out = Conformance(markers=mmap.name)
    names = [p + n for p in "RL" for n in ANGLE_NAMES]
    stored = read_c3d_metadata(static).groups.get("PROCESSING", {}) if static.suffix.lower() == ".c3d" else {}
    for k, trial in enumerate(trials):
        started = time.perf_counter()
        run = run_cgm1(static=static, trial=trial, markers=mmap, vsk=vsk, vertical=vertical, foot_flat=foot_flat)
        rows = _compare(trial.name, run.angles, nexus_angles(trial if references is None else references[k], names))
        seconds = time.perf_counter() - started
        out.rows += rows
        out.trials.append(
            {
                "trial": trial.name,
                "frames": run.trial.n_frames,
                "outputs": len({(r["output"], r["side"]) for r in rows}),
                "worst_mean_abs_deg": max((r["mean_abs_deg"] for r in rows), default=float("nan")),
                "worst_max_abs_deg": max((r["max_abs_deg"] for r in rows), default=float("nan")),
                "within": bool(rows) and all(_within(r) for r in rows),
                "seconds": seconds,
            }
        )
        if not out.calibration:
            out.calibration = _calibration_rows(stored, run.summary["nexus_parameters"])
    if not out.rows:
        out.notes.append("no trial holds Nexus's angle outputs (LHipAngles, LHipAnglesV or LViconHipAngles ...)")
    plant = [r for r in out.calibration if r["parameter"].endswith("StaticPlantFlex")]
    if plant and not all(r["within"] for r in plant):
        note = _foot_flat_note(static, mmap, vsk, vertical, foot_flat, stored)
        if note:
            out.notes.append(note)
    return out


#: The files ``bonepose conform`` writes into ``--out``.
CONFORM_OUTPUTS = ("conformance.csv", "conformance_trials.csv", "calibration.csv", "summary.json")


def conform_files(
    *,
    static: Path,
    trials: list[Path],
    out: Path | str,
    markers: str | Path | None = None,
    vsk: Path | None = None,
    foot_flat: bool = False,
    vertical: str | None = None,
    references: list[Path] | None = None,
) -> Conformance:
    """:func:`conform_trials` on checked files, its tables written into ``out`` as one set (:data:`CONFORM_OUTPUTS`):
    ``conformance.csv`` (:data:`CONFORMANCE_COLUMNS`), ``conformance_trials.csv`` (per trial: frames, outputs, the worst
    mean and max |difference| in deg, whether within), ``calibration.csv`` (each calibration value against the
    one Nexus stored: rad, and the difference in deg) and ``summary.json`` (the verdict, the tolerance, the map, notes)."""
    static = check_input_file(static, "static trial", MAX_TRIAL_BYTES)
    trials = [check_input_file(t, "movement trial", MAX_TRIAL_BYTES) for t in trials]
    if not trials:
        raise InputError(None, "--trial", "give at least one movement trial that holds Nexus's outputs")
    vsk = None if vsk is None else check_input_file(vsk, ".vsk", MAX_TEXT_BYTES)
    if references is not None:
        references = [check_input_file(r, "reference", MAX_TRIAL_BYTES) for r in references]
    if markers is not None:
        markers = check_input_file(resolve_map(markers, "marker map"), "marker map", MAX_TEXT_BYTES)
    outputs = OutputSet(out, CONFORM_OUTPUTS)
    outputs.check([static, *trials, *(references or []), vsk, None if markers is None else Path(markers)])
    result = conform_trials(
        static, trials, markers=markers, vsk=vsk, foot_flat=foot_flat, vertical=vertical, references=references
    )
    with outputs as stage:
        write_csv(stage / "conformance.csv", {c: [r[c] for r in result.rows] for c in CONFORMANCE_COLUMNS})
        columns = [c for c in (result.trials[0] if result.trials else {}) if c != "seconds"]  # the same bytes each run
        write_csv(stage / "conformance_trials.csv", {c: [t[c] for t in result.trials] for c in columns})
        cal_columns = ("parameter", "bonepose_rad", "nexus_rad", "difference_deg", "within")
        write_csv(stage / "calibration.csv", {c: [r[c] for r in result.calibration] for c in cal_columns})
        summary = {
            "verdict": result.verdict(),
            "conforms": result.within,
            "tolerance_deg": {"mean": TOLERANCE_MEAN_DEG, "max": TOLERANCE_MAX_DEG},
            "static": str(static),
            "trials": [str(t) for t in trials],
            "markers": result.markers,
            "foot_flat": foot_flat,
            "notes": result.notes,
            "differences": "bonepose minus Nexus, modulo whole turns (deg)",
        }
        atomic_write_text(stage / "summary.json", json.dumps(summary, indent=2, allow_nan=False) + "\n")
        outputs.commit()
    return result
