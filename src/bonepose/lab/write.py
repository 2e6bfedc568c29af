"""A lab trial's outputs, written from its :class:`~bonepose.lab.run.TrialRun`: the tables, the poses, the model,
the summary, the report figure and the recording, and the warnings that go with them.

:func:`write_trial` writes into a staging folder of an
:class:`~bonepose.io.outset.OutputSet`; :func:`bonepose.lab.pipeline.reconstruct_files`
commits it as one set.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from bonepose._shared.atomic import atomic_write_text
from bonepose._shared.extras import require_extra
from bonepose.io.mot import FLAG_COLUMN, GAIT2354, MotMap, mapped_columns, write_mot
from bonepose.io.poses import read_model_markers, read_poses, write_markers, write_poses
from bonepose.io.tables import read_table, write_clinical_angles, write_csv
from bonepose.lab.run import TrialRun, json_safe, load_model
from bonepose.lab.sidejob import SideJob
from bonepose.methods.registry import spec
from bonepose.model import Model
from bonepose.viz.recording import MethodResult, record_trial

__all__ = [
    "write_trial",
    "submit_side_jobs",
    "record_files",
    "quality_table",
    "warn",
    "fits_poorly",
    "QUALITY_COLUMNS",
    "MARKER_WARN_RMS_MM",
    "MARKER_WARN_MAX_MM",
]

log = logging.getLogger(__name__)

#: A marker is named in a warning when its residual's RMS or its largest value passes these (mm).
MARKER_WARN_RMS_MM = 20.0
MARKER_WARN_MAX_MM = 50.0
#: ``markers_quality.csv``'s columns.
QUALITY_COLUMNS = (
    "marker",
    "segment",
    "residual_rms_mm",
    "residual_max_mm",
    "frames_outlier",
    "frames_missing",
    "frames_filled",
)


def quality_table(
    model: Model, per_marker: dict[str, dict], outliers: NDArray[np.bool_], filled: NDArray[np.bool_]
) -> dict[str, list]:
    """``markers_quality.csv``: per marker (:data:`QUALITY_COLUMNS`), its segment, its residual's RMS and largest
    value (mm), and its frames flagged as outliers, missing and filled."""
    seg = model.marker_segment
    out: dict[str, list] = {c: [] for c in QUALITY_COLUMNS}
    for k, lab in enumerate(model.marker_labels):
        q = per_marker[lab]
        row = (
            lab,
            model.names[seg[k]],
            q["residual_rms_mm"],
            q["residual_max_mm"],
            int(outliers[:, k].sum()),
            q["frames_missing"],
            int(filled[:, k].sum()),
        )
        for c, v in zip(QUALITY_COLUMNS, row, strict=True):
            out[c].append(v)
    return out


def submit_side_jobs(
    run: TrialRun, stage: Path, figure: SideJob | None, recording: SideJob | None, band: dict | None
) -> None:
    """Hand the report figure and the recording to their side jobs (:mod:`bonepose.lab.sidejob`)."""
    assert run.gait is not None and run.inputs is not None
    trial, method = Path(run.inputs.trial), run.options.method
    if figure is not None:
        spatio = run.gait.tables["spatiotemporal.csv"]
        toe_off = {sd: spatio["stance_pct"][k] for k, sd in enumerate(spatio["side"])}
        figure.submit(
            "bonepose.viz.kinematics:write_kinematics",
            stage / "kinematics",
            run.gait.tables["cycles_mean.csv"],
            toe_off,
            title=f"{trial.name}: {spec(method).label}, mean ± SD over each side's cycles",
            normative=band,
            spatiotemporal=spatio,
        )
    if recording is not None:
        recording.submit(
            "bonepose.viz.recording:record_trial",
            stage / "recording.rrd",
            recording_id=trial.stem,
            model=run.model,
            time_s=run.time_s,
            measured_markers=run.markers,
            methods={method: MethodResult(run.reconstruction.poses, run.flags)},
            clinical_deg={k: np.degrees(v) for k, v in run.gait.angles.items()},
        )


def write_trial(run: TrialRun, stage: Path, columns: MotMap | None = None, *, keep_markers: bool = False) -> None:
    """Write the run's tables, poses, ``angles.mot`` (its columns by ``columns``, a :mod:`bonepose.io.mot` map;
    Gait2354's when None), model and summary into ``stage`` (the figure and the recording are the side jobs');
    ``keep_markers`` adds ``markers.parquet``."""
    assert run.gait is not None and run.inputs is not None
    trial, method = Path(run.inputs.trial), run.options.method
    columns_map = columns if columns is not None else GAIT2354
    write_poses(stage / "poses.parquet", run.reconstruction.poses, run.time_s, run.flags)
    flagged = run.flagged
    write_clinical_angles(stage / "angles.csv", run.gait.angles, run.time_s, flagged)
    write_mot(
        stage / "angles.mot",
        run.time_s,
        {**mapped_columns(run.gait.angles, columns_map), FLAG_COLUMN: flagged.astype(float)},
        name=f"bonepose {method} {trial.name}",
    )
    for name, table in run.gait.tables.items():
        write_csv(stage / name, table)
    write_csv(stage / "markers_quality.csv", quality_table(run.model, run.summary["markers"], run.outliers, run.filled))
    if keep_markers:
        write_markers(stage / "markers.parquet", run.model.marker_labels, run.markers, run.time_s)
    run.model.save(stage / "model.json")
    atomic_write_text(stage / "summary.json", json.dumps(json_safe(run.summary), indent=2, allow_nan=False) + "\n")


def record_files(folder: Path, out: Path) -> None:
    """Write ``out`` (an .rrd), the recording :func:`bonepose.lab.pipeline.reconstruct_files` writes, from what it
    wrote into ``folder`` with ``keep_markers``.

    It reads ``model.json``, ``markers.parquet``, ``poses.parquet`` (and its
    flags), ``angles.csv`` and ``summary.json``'s method: the same recording,
    made in a later job.
    """

    require_extra("rerun", "the recording")

    folder = Path(folder)
    model = load_model(folder / "model.json")
    markers, time_s = read_model_markers(folder / "markers.parquet", model)
    poses, _, flags = read_poses(folder / "poses.parquet")
    with open(folder / "summary.json", encoding="utf-8") as f:
        summary = json.load(f)
    t = read_table(folder / "angles.csv")
    n = time_s.shape[0]
    clinical: dict[tuple[str, str], NDArray[np.float64]] = {}
    comps = np.column_stack([np.asarray(t[c], dtype=float) for c in ("sagittal_deg", "frontal_deg", "transverse_deg")])
    for k in range(0, len(t["joint"]), n):
        clinical[(str(t["joint"][k]), str(t["side"][k]))] = comps[k : k + n]
    record_trial(
        out,
        recording_id=Path(summary["trial"]).stem,
        model=model,
        time_s=time_s,
        measured_markers=markers,
        methods={summary["method"]: MethodResult(poses, flags)},
        clinical_deg=clinical,
    )


def fits_poorly(marker: dict) -> bool:
    """Whether a marker's residuals (``summary.json``'s ``markers`` entry) pass :data:`MARKER_WARN_RMS_MM` or
    :data:`MARKER_WARN_MAX_MM`: one to warn about."""
    return marker["residual_rms_mm"] > MARKER_WARN_RMS_MM or marker["residual_max_mm"] > MARKER_WARN_MAX_MM


def warn(summary: dict, max_iter: int) -> None:
    """Log a warning for each count in ``summary`` that says which frames or markers to doubt."""
    if summary["frames_flagged"]:
        log.warning(
            "warning: %d frames flagged (no pose, not converged in %d iterations, an implausible fit, or an outlying marker); see summary.json and poses.parquet's flags",
            summary["frames_flagged"],
            max_iter,
        )
    if summary["frames_undetermined"]:
        segs = ", ".join(f"{k} {v}" for k, v in summary["frames_undetermined_per_segment"].items() if v)
        log.warning(
            "warning: %d frames have segments that their markers do not determine (NaN, not filled): %s",
            summary["frames_undetermined"],
            segs,
        )
    if summary["frames_with_outliers"]:
        worst = sorted(((v, k) for k, v in summary["outliers_per_marker"].items() if v), reverse=True)[:3]
        log.warning(
            "warning: %d frames had outlying markers, dropped and solved again: %s",
            summary["frames_with_outliers"],
            ", ".join(f"{k} ({v} frames)" for v, k in worst),
        )
    poor = sorted(
        (
            (v["residual_rms_mm"], k, v["residual_max_mm"])
            for k, v in summary.get("markers", {}).items()
            if fits_poorly(v)
        ),
        reverse=True,
    )
    if poor:
        log.warning(
            "warning: %d markers fit poorly (residual RMS above %g mm or max above %g mm), worst first: %s; see markers_quality.csv",
            len(poor), MARKER_WARN_RMS_MM, MARKER_WARN_MAX_MM, ", ".join(f"{k} (RMS {r:.0f} mm, max {m:.0f} mm)" for r, k, m in poor[:3]),
        )  # fmt: skip
    if summary["frames_implausible_fit"]:
        log.warning(
            "warning: %d frames fit implausibly (residual RMS above 5 cm, or a segment's markers 5 cm nearer or farther "
            "apart than in the static: %d frames): flagged as not converged",
            summary["frames_implausible_fit"],
            summary.get("frames_cluster_deformed", 0),
        )
    for msg in summary.get("joint_centres", {}).get("warnings", []):
        log.warning("warning: %s", msg)
    for msg in summary.get("gait_warnings", []):
        log.warning("warning: %s", msg)
    for side, msg in summary.get("static_check", {}).get("warnings", {}).items():
        log.warning("warning: static trial, %s: %s", side, msg)
