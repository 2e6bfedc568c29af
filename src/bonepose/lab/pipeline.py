"""Real trials in, results out: what ``bonepose reconstruct`` and the workflow's real-data stage run."""

from __future__ import annotations

import json
import logging
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from bonepose._shared.extras import require_extra
from bonepose.calibration.hip_centre import ANKLE_AXES, KNEE_AXES, REGRESSIONS, HipCentre
from bonepose.exceptions import InputError
from bonepose.io.inputs import MAX_TEXT_BYTES, MAX_TRIAL_BYTES, check_input_file, read_trial
from bonepose.io.markermap import MarkerMap
from bonepose.io.shipped import resolve_map
from bonepose.io.trial import MarkerTrial
from bonepose.methods.base import Reconstruction
from bonepose.methods.checks import check_determined
from bonepose.methods.gom.options import GomOptions, Weighting
from bonepose.model import Model
from bonepose.so3 import finite_points

__all__ = [
    "reconstruct_files",
    "calibrate_files",
    "record_files",
    "fits_poorly",
    "CALIBRATION_OUTPUTS",
    "TrialRun",
    "OUTPUTS",
    "GAIT_OUTPUTS",
    "QUALITY_COLUMNS",
    "MARKER_WARN_RMS_MM",
    "MARKER_WARN_MAX_MM",
    "MAX_FILL_FRAMES",
    "MAX_ITER_LIMIT",
    "MAX_CHUNK_FRAMES",
]

log = logging.getLogger("bonepose")

#: The gait outputs (:mod:`bonepose.gait.trial`), among :data:`OUTPUTS`.
GAIT_OUTPUTS = ("events.csv", "cycles.csv", "cycles_mean.csv", "spatiotemporal.csv", "kinematics.png", "kinematics.svg")
OUTPUTS = (
    "poses.parquet",
    "angles.csv",
    "angles.mot",
    "recording.rrd",
    "summary.json",
    "model.json",
    "markers_quality.csv",
    *GAIT_OUTPUTS,
)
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


@dataclass
class TrialRun:
    """What :func:`reconstruct_files` calibrated, reconstructed and summarised (what it wrote, in memory)."""

    model: Model
    reconstruction: Reconstruction
    time_s: NDArray[np.float64]
    summary: dict
    #: the gait events of every source (:class:`bonepose.gait.events.GaitEvent`), as written to events.csv
    events: list = field(default_factory=list)


#: The range of --max-iter and of --chunk-frames.
MAX_ITER_LIMIT = 10_000
MAX_CHUNK_FRAMES = 10_000_000
#: The longest gap --fill-gaps fills (frames).
MAX_FILL_FRAMES = 10_000


def _check_model_options(side: str, feet: str | None, vertical: str | None) -> None:
    """Refuse, by option, a side, feet or vertical axis outside their choices (calibrating and reconstructing alike)."""
    from bonepose.model import SIDES

    if side not in SIDES:
        raise InputError(None, "--side", f"expected one of {', '.join(SIDES)}, got {side!r}")
    if feet not in (None, "ball", "hinge"):
        raise InputError(None, "--feet", f"expected ball or hinge, got {feet!r}")
    if vertical not in (None, "Z", "Y"):
        raise InputError(None, "--vertical", f"expected Z or Y, got {vertical!r}")


def _check_ranges(
    method: str, side: str, feet: str | None, vertical: str | None, weighting: str, max_iter: int, chunk_frames: int
) -> None:
    from bonepose.methods.gom.options import WEIGHTINGS
    from bonepose.methods.registry import method_names

    for name, value, allowed in (("--method", method, method_names()), ("--weighting", weighting, WEIGHTINGS)):
        if value not in allowed:
            raise InputError(None, name, f"expected one of {', '.join(allowed)}, got {value!r}")
    _check_model_options(side, feet, vertical)
    if not isinstance(max_iter, int) or not 1 <= max_iter <= MAX_ITER_LIMIT:
        raise InputError(None, "--max-iter", f"expected a whole number from 1 to {MAX_ITER_LIMIT}, got {max_iter!r}")
    if not isinstance(chunk_frames, int) or not 1 <= chunk_frames <= MAX_CHUNK_FRAMES:
        raise InputError(
            None, "--chunk-frames", f"expected a whole number from 1 to {MAX_CHUNK_FRAMES}, got {chunk_frames!r}"
        )


def _json_safe(x: Any) -> Any:
    """``x`` with every non-finite float replaced by None (RFC 8259 has no NaN or Infinity)."""
    if isinstance(x, dict):
        return {k: _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _quality(model: Model, rec: Reconstruction, mk: NDArray[np.float64]) -> tuple[dict, NDArray[np.bool_]]:
    """Per-marker and per-segment quality of a result: the summary's blocks, and the frames to flag (N,)."""
    from bonepose.methods.quality import implausible, residuals

    r = residuals(model, rec.poses, mk)
    bad_fit = implausible(r)
    seg = model.marker_segment
    present = finite_points(mk)
    undetermined = ~finite_points(rec.poses.p)  # (N, S)
    with (
        np.errstate(all="ignore"),
        warnings.catch_warnings(),
    ):  # a marker never seen: its NaN is reported, numpy's warning is noise
        warnings.simplefilter("ignore", RuntimeWarning)
        rms = {s.name: float(1000 * np.sqrt(np.nanmean(r[:, seg == i] ** 2))) for i, s in enumerate(model.segments)}
        per_marker = {
            lab: {
                "residual_rms_mm": float(1000 * np.sqrt(np.nanmean(r[:, k] ** 2))),
                "residual_max_mm": float(1000 * np.nanmax(r[:, k])) if np.isfinite(r[:, k]).any() else math.nan,
                "frames_missing": int(np.sum(~present[:, k])),
            }
            for k, lab in enumerate(model.marker_labels)
        }
    blocks = {
        "residual_rms_mm": rms,
        "frames_implausible_fit": int(bad_fit.sum()),
        "frames_undetermined_per_segment": {
            s.name: int(undetermined[:, i].sum()) for i, s in enumerate(model.segments)
        },
        "markers": per_marker,
        "missing_frames_per_marker": {lab: v["frames_missing"] for lab, v in per_marker.items()},
    }
    return blocks, bad_fit


def _quality_table(
    model: Model, per_marker: dict[str, dict], outliers: NDArray[np.bool_], filled: NDArray[np.bool_]
) -> dict[str, list]:
    """``markers_quality.csv``: per marker (:data:`QUALITY_COLUMNS`), its segment, its residual's RMS and largest value (mm), and its
    frames flagged as outliers, missing and filled."""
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


def _gom_with_outlier_rule(
    model: Model, mk: NDArray[np.float64], options: GomOptions, chunk_frames: int
) -> tuple[Reconstruction, NDArray[np.bool_]]:
    """GOM, then the outlier rule (:func:`bonepose.methods.quality.marker_outliers`): outliers dropped, the trial solved again."""
    from bonepose.methods import gom
    from bonepose.methods.quality import marker_outliers, residuals

    def solve(m: NDArray[np.float64]) -> Reconstruction:
        return gom.reconstruct_chunked(
            model,
            m,
            options,
            chunk_frames=chunk_frames,
            progress=lambda done, total: log.info("  %d/%d frames", done, total),
        )

    rec = solve(mk)
    out = marker_outliers(residuals(model, rec.poses, mk))
    if out.any():
        log.info(
            "  %d marker samples are outliers (residual above the rule's limit): dropped, solving again", int(out.sum())
        )
        rec = solve(np.where(out[..., None], np.nan, mk))
    return rec, out


def _determined(model: Model, rec: Reconstruction, mk: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Set to NaN every segment pose the present markers do not determine; return that (N, S) mask."""
    from bonepose.methods.checks import undetermined_segments

    und = undetermined_segments(model, finite_points(mk))
    if und.any():
        rec.poses.R[und] = np.nan
        rec.poses.p[und] = np.nan
        rec.valid &= ~und.any(axis=1)
    return und


def _check_calibration_options(
    hip: HipCentre, knee: str, ankle: str, feet: str | None, functional: Path | None, functional_fallback: str | None
) -> bool:
    """Refuse, by option, calibration options that do not go together; whether a functional trial is wanted."""
    if knee not in KNEE_AXES:
        raise InputError(None, "--knee-axis", f"expected one of {', '.join(KNEE_AXES)}, got {knee!r}")
    if ankle not in ANKLE_AXES:
        raise InputError(None, "--ankle-axis", f"expected one of {', '.join(ANKLE_AXES)}, got {ankle!r}")
    if ankle == "sara" and feet is None:
        raise InputError(
            None, "--ankle-axis", "a functional ankle axis needs the feet (--feet ball|hinge): the foot's own markers"
        )
    if functional_fallback is not None and functional_fallback not in REGRESSIONS:
        raise InputError(
            None, "--functional-fallback", f"expected one of {', '.join(REGRESSIONS)}, got {functional_fallback!r}"
        )
    functional_wanted = hip.method == "functional" or knee == "sara" or ankle == "sara"
    if functional is not None and not functional_wanted:
        raise InputError(
            None,
            "--functional",
            "a functional trial is used only with --hip-centre functional, --knee-axis sara or --ankle-axis sara",
        )
    return functional_wanted


def _calibrate(
    st: MarkerTrial,
    mmap: MarkerMap,
    sides: tuple[str, ...],
    moving: MarkerTrial | None,
    *,
    feet: str | None,
    hip: HipCentre,
    knee: str,
    ankle: str,
    functional_fallback: str | None,
    functional_wanted: bool,
) -> tuple[Model, list[str]]:
    """The model of static trial ``st``, its joint centres from ``moving`` (a MarkerTrial) where functional ones are wanted; and the centres' warnings."""
    from bonepose.calibration.static import calibrate

    if functional_wanted:
        from bonepose.lab.calibrate import calibrate_functional

        fallback = HipCentre(functional_fallback) if functional_fallback else None
        assert moving is not None  # the functional trial, or the movement trial itself
        model, _, warnings = calibrate_functional(
            st, mmap, sides, moving, hip=hip, knee=knee, fallback=fallback, feet=feet, ankle=ankle
        )
        return model, warnings
    model = calibrate(st, mmap, sides, feet=feet, hip=hip)
    check_determined(model, st.source)
    return model, []


#: What :func:`calibrate_files` writes.
CALIBRATION_OUTPUTS = ("model.json", "calibration.json")


def calibrate_files(
    *,
    static: Path,
    markers: Path,
    out: Path,
    side: str = "both",
    feet: str | None = None,
    vsk: Path | None = None,
    vertical: str | None = None,
    hip: HipCentre | None = None,
    knee: str = "epicondyles",
    functional: Path | None = None,
    functional_fallback: str | None = None,
    ankle: str = "malleoli",
) -> Model:
    """Calibrate a subject once, for :func:`reconstruct_files`'s ``calibrated``: write :data:`CALIBRATION_OUTPUTS` into ``out`` as one set.

    ``model.json`` is the model (:meth:`bonepose.model.Model.save`);
    ``calibration.json`` says what it was made from (the static, the map, the
    functional trial) and its joint centres, static-trial check and warnings.
    The options are :func:`reconstruct_files`'; a functional hip centre, knee
    or ankle axis needs ``functional`` here, there being no movement trial
    to take it from. Bad input is an InputError and leaves ``out`` as it was.
    """
    from bonepose._shared.atomic import atomic_write_text
    from bonepose.io.markermap import load_markermap
    from bonepose.io.outset import OutputSet
    from bonepose.model import sides_of

    hip = hip if hip is not None else HipCentre("harrington")
    _check_model_options(side, feet, vertical)
    functional_wanted = _check_calibration_options(hip, knee, ankle, feet, functional, functional_fallback)
    if functional_wanted and functional is None:
        raise InputError(
            None,
            "--functional",
            "a functional hip centre, knee or ankle axis is fitted to a functional trial; give one",
        )
    static = check_input_file(static, "static trial", MAX_TRIAL_BYTES)
    markers = check_input_file(resolve_map(markers, "marker map"), "marker map", MAX_TEXT_BYTES)
    vsk = check_input_file(vsk, ".vsk", MAX_TEXT_BYTES) if vsk else None
    functional = check_input_file(functional, "functional trial", MAX_TRIAL_BYTES) if functional else None
    outputs = OutputSet(out, CALIBRATION_OUTPUTS)
    outputs.check([static, markers, vsk, functional])
    mmap = load_markermap(markers)
    if vsk:
        from bonepose.io.vsk import joint_widths

        mmap = mmap.with_widths(joint_widths(vsk))
    moving = read_trial(functional, vertical=vertical) if functional else None
    model, warnings = _calibrate(
        read_trial(static, vertical=vertical),
        mmap,
        sides_of(side),
        moving,
        feet=feet,
        hip=hip,
        knee=knee,
        ankle=ankle,
        functional_fallback=functional_fallback,
        functional_wanted=functional_wanted,
    )
    info = {
        "static": str(static),
        "marker_map": mmap.name,
        "functional": str(functional) if functional else None,
        "segments": list(model.names),
        "markers": len(model.marker_labels),
        "joint_centres": _centres(model, warnings),
        "static_check": model.meta.get("static_check", {}),
    }
    with outputs as stage:
        model.save(stage / "model.json")
        atomic_write_text(stage / "calibration.json", json.dumps(_json_safe(info), indent=2, allow_nan=False) + "\n")
        outputs.commit()
    log.info("calibrated %s from %s into %s", ", ".join(model.names), static, outputs.out)
    for msg in warnings:
        log.warning("warning: %s", msg)
    for sd, msg in info["static_check"].get("warnings", {}).items():
        log.warning("warning: static trial, %s: %s", sd, msg)
    return model


def _centres(model: Model, warnings: list[str]) -> dict:
    return {
        "hip_rule": model.meta["hip_joint_centre"],
        "hip_centres_pelvis_m": model.meta["hip_joint_centres_m"],
        "knee_axis": model.meta["knee_axis"],
        "ankle_axis": model.meta["ankle_axis"],
        **({"functional": model.meta["functional"]} if "functional" in model.meta else {}),
        **({"self_calibration": model.meta["self_calibration"]} if "self_calibration" in model.meta else {}),
        "warnings": warnings,
    }


def _load_model(path: Path) -> Model:
    """A model that :func:`calibrate_files` wrote, or an InputError saying why not."""
    try:
        return Model.load(path)
    except (ValueError, KeyError, TypeError, IndexError, AttributeError) as e:
        raise InputError(
            path,
            "model",
            f"not a bonepose model.json ({type(e).__name__}: {str(e)[:120]}); write one with bonepose.lab.pipeline.calibrate_files",
        ) from None


def _model_sides(model: Model) -> str:
    sides = {s.side for s in model.segments if s.side in ("right", "left")}
    return "both" if sides == {"right", "left"} else sides.pop()


def reconstruct_files(
    *,
    trial: Path,
    markers: Path,
    out: Path,
    static: Path | None = None,
    calibrated: Path | None = None,
    method: str = "gom",
    side: str | None = None,
    feet: str | None = None,
    vsk: Path | None = None,
    vertical: str | None = None,
    weighting: Weighting = "trial_mean",
    max_iter: int = 50,
    chunk_frames: int = 5000,
    hip: HipCentre | None = None,
    knee: str = "epicondyles",
    functional: Path | None = None,
    functional_fallback: str | None = None,
    gom_sc_centres: tuple[str, ...] | None = None,
    ankle: str = "malleoli",
    progression: str = "auto",
    grf: Path | None = None,
    events: str = "auto",
    mot_map: Path | None = None,
    normative: Path | None = None,
    filter_hz: float | None = None,
    fill_gaps: int | None = None,
    report: bool = True,
    record: bool = True,
    keep_markers: bool = False,
    side_jobs: bool = False,
) -> TrialRun:
    """Calibrate on ``static``, reconstruct ``trial``, write :data:`OUTPUTS` into ``out`` as one set; return what was written.

    ``calibrated`` instead of ``static`` takes a subject's model as
    :func:`calibrate_files` wrote it (then the calibration options, ``vsk``
    and ``feet`` are the model's and may not be given, and ``side``, None
    by default, the model's sides: both without a model).

    Every input is checked before any work, and ``out`` before anything is
    written (:class:`bonepose.io.outset.OutputSet`): a bad input is an
    :class:`~bonepose.exceptions.InputError` and leaves ``out`` as it was.
    Frames whose segments the markers do not determine are NaN and flagged;
    outlying marker samples (:mod:`bonepose.methods.quality`) are dropped and their
    frames flagged; every count is in ``summary.json`` and warned about.

    The hip centres follow ``hip`` (Harrington's by default,
    :mod:`bonepose.calibration.hip_centre`); ``HipCentre("functional")`` fits them by
    SCoRE to the ``functional`` trial (the movement trial when None), and
    refuses a trial that does not determine them unless
    ``functional_fallback`` names a regression to use instead.
    ``knee="sara"`` takes each knee's axis and centre from the same trial by
    SARA (:mod:`bonepose.calibration.functional`), and ``ankle="sara"`` (with ``feet``)
    each ankle's. ``method="gom_sc"`` estimates the
    centres of ``gom_sc_centres`` (the hips when None) with the trial
    (:mod:`bonepose.methods.selfcal`) and writes its recalibrated model.

    The gait outputs (:mod:`bonepose.gait.trial`): the clinical angles
    relative to the direction of ``progression`` (``auto``, or ``+x`` ...),
    the events (from the markers, the C3D's force plates or ``grf``, and its
    EVENT section; the cycles from ``events``), the cycles and the
    spatio-temporal parameters, and the kinematics report figure
    (:func:`bonepose.viz.kinematics.fig_kinematics`, with ``normative``'s band when
    given). ``mot_map`` names the ``.mot``'s columns (:mod:`bonepose.io.mot`;
    OpenSim's Gait2354 by default).

    On request the movement trial's markers are first gap-filled (gaps of at
    most ``fill_gaps`` frames) and low-passed at ``filter_hz``
    (:mod:`bonepose.signal`); filled samples are counted per marker in
    ``markers_quality.csv`` and per frame in ``poses.parquet``'s
    ``markers_filled``. Without ``report`` the kinematics figure is not
    drawn (``kinematics.png`` and ``.svg`` are not written): it costs more
    than the rest of a short trial's outputs together. Without ``record``
    ``recording.rrd`` is not written (:func:`bonepose.viz.recording.record_trial`
    can write it later from the outputs: the cohort workflow records a
    subject's trials in one job, rerun's import costing more than a trial);
    ``keep_markers`` writes the markers it reconstructed from as
    ``markers.parquet`` (:func:`bonepose.io.poses.write_markers`, the
    model's markers after any gap-filling and low-pass), from which
    :func:`record_files` records the trial. With ``side_jobs`` (as the
    command line runs it) the figure and the recording are written by
    child processes forked at the start (:mod:`bonepose.lab.sidejob`), beside
    the solve and the other outputs: the same bytes, in less time on more
    than one core. Leave it off in a process that runs threads of its own.

    Examples
    --------
    ``tmp`` below is a scratch folder:

    >>> run = reconstruct_files(static="resources/opensim_subject01/subject01_static.trc", trial="resources/opensim_subject01/subject01_walk1.trc",
    ...                         markers="src/bonepose/data/markermaps/opensim_gait2354.yaml", out=tmp + "out", report=False, record=False)
    >>> run.summary["frames"], run.summary["frames_converged"]
    (151, 151)
    >>> sorted(p.name for p in Path(tmp, "out").iterdir())[:4]
    ['angles.csv', 'angles.mot', 'cycles.csv', 'cycles_mean.csv']
    """
    from bonepose.lab.sidejob import SideJob

    # forked before the solver's imports: each child imports its writer's libraries while this process solves
    if report:
        require_extra("matplotlib", "the kinematics report (kinematics.png/.svg; --no-report leaves it out)")
    if record:
        require_extra("rerun", "the recording (recording.rrd; --no-recording leaves it out)")
    figure = SideJob("kinematics figure", ("bonepose.viz.kinematics",), fork=side_jobs) if report else None
    recording = SideJob("recording", ("bonepose.viz.recording", "rerun"), fork=side_jobs) if record else None
    try:
        from bonepose._shared.atomic import atomic_write_text
        from bonepose.gait.trial import EVENT_SOURCES, gait_markers, gait_outputs, read_normative
        from bonepose.io.markermap import load_markermap
        from bonepose.io.mot import GAIT2354, load_mot_map, mapped_columns, write_mot
        from bonepose.io.outset import OutputSet
        from bonepose.io.poses import write_markers, write_poses
        from bonepose.io.tables import write_clinical_angles, write_csv
        from bonepose.methods import check_clusters, gom, spec
        from bonepose.methods import reconstruct as run_method
        from bonepose.model import sides_of

        if (static is None) == (calibrated is None):
            raise InputError(
                None,
                "--static",
                "give a static trial to calibrate on, or a calibrated model, not both"
                if static is not None
                else "a static trial (or a calibrated model) is required",
            )
        if calibrated is not None:
            given = [
                name
                for name, v in (
                    ("--hip-centre", hip),
                    ("--knee-axis", knee != "epicondyles"),
                    ("--ankle-axis", ankle != "malleoli"),
                    ("--functional", functional),
                    ("--functional-fallback", functional_fallback),
                    ("--vsk", vsk),
                    ("--feet", feet),
                )
                if v
            ]
            if given:
                raise InputError(
                    calibrated, given[0], "is a calibration option; the calibrated model already holds its calibration"
                )
            if method == "gom_sc":
                raise InputError(
                    calibrated,
                    "--method",
                    "gom_sc calibrates its own joint centres from the static trial's model; give the static trial",
                )
        hip = hip if hip is not None else HipCentre("harrington")
        _check_ranges(method, side or "both", feet, vertical, weighting, max_iter, chunk_frames)
        functional_wanted = _check_calibration_options(hip, knee, ankle, feet, functional, functional_fallback)
        if gom_sc_centres is not None and method != "gom_sc":
            raise InputError(None, "--gom-sc-centres", "used only with --method gom_sc")
        if fill_gaps is not None and (not isinstance(fill_gaps, int) or not 1 <= fill_gaps <= MAX_FILL_FRAMES):
            raise InputError(
                None, "--fill-gaps", f"expected a whole number of frames from 1 to {MAX_FILL_FRAMES}, got {fill_gaps!r}"
            )
        if events not in EVENT_SOURCES:
            raise InputError(None, "--events", f"expected one of {', '.join(EVENT_SOURCES)}, got {events!r}")
        if progression != "auto":
            from bonepose.gait.progression import parse_direction

            parse_direction(progression)
        static = check_input_file(static, "static trial", MAX_TRIAL_BYTES) if static is not None else None
        calibrated = (
            check_input_file(calibrated, "calibrated model", MAX_TEXT_BYTES) if calibrated is not None else None
        )
        trial = check_input_file(trial, "movement trial", MAX_TRIAL_BYTES)
        grf = check_input_file(grf, "GRF file", MAX_TRIAL_BYTES) if grf else None
        if events == "c3d" and trial.suffix.lower() != ".c3d":
            raise InputError(trial, "--events", "c3d events asked for, but the trial is not a C3D")
        if events == "force_plate" and grf is None and trial.suffix.lower() != ".c3d":
            raise InputError(
                trial,
                "--events",
                "force_plate events asked for, but the trial is not a C3D (with its plates) and no --grf is given",
            )
        mot_map = check_input_file(resolve_map(mot_map, "mot map"), "mot map", MAX_TEXT_BYTES) if mot_map else None
        normative = check_input_file(normative, "normative band", MAX_TEXT_BYTES) if normative else None
        if normative is not None and not report:
            raise InputError(None, "--normative", "is drawn in the kinematics report, which --no-report turns off")
        functional = check_input_file(functional, "functional trial", MAX_TRIAL_BYTES) if functional else None
        markers = check_input_file(resolve_map(markers, "marker map"), "marker map", MAX_TEXT_BYTES)
        vsk = check_input_file(vsk, ".vsk", MAX_TEXT_BYTES) if vsk else None
        names = tuple(
            f for f in OUTPUTS if (report or not f.startswith("kinematics.")) and (record or f != "recording.rrd")
        )
        outputs = OutputSet(out, names + (("markers.parquet",) if keep_markers else ()))
        outputs.check([static, calibrated, trial, markers, vsk, functional, grf, mot_map, normative])
        columns_map = load_mot_map(mot_map) if mot_map else GAIT2354
        band = read_normative(normative) if normative else None
        mmap = load_markermap(markers)
        if vsk:
            from bonepose.io.vsk import joint_widths

            mmap = mmap.with_widths(joint_widths(vsk))
        subject = _load_model(calibrated) if calibrated is not None else None
        modelled = _model_sides(subject) if subject is not None else "both"
        if subject is not None and side is not None and side != modelled:
            raise InputError(calibrated, "--side", f"the model is of {modelled} legs, not {side}")
        sides = sides_of(side or modelled)
        tr = read_trial(trial, vertical=vertical)
        filled_all = np.zeros(tr.positions.shape[:2], dtype=bool)
        unfiltered = 0
        if filter_hz is not None:
            from bonepose.signal import check_filter

            check_filter(filter_hz, tr.rate_hz, trial)
        if fill_gaps is not None:
            from bonepose.signal import fill_gaps as fill

            tr.positions, filled_all = fill(tr.positions, fill_gaps)
            log.info("filled %d marker samples in gaps of at most %d frames", int(filled_all.sum()), fill_gaps)
        if filter_hz is not None:
            from bonepose.signal import FILTER_ORDER, lowpass_markers

            tr.positions, unfiltered = lowpass_markers(tr.positions, tr.rate_hz, filter_hz)
            log.info(
                "low-passed the markers at %g Hz (Butterworth, order %d, forward and backward)", filter_hz, FILTER_ORDER
            )
        centre_warnings: list[str] = []
        if subject is not None:
            model = subject
            log.info(
                "the model of %s (%d markers; hip centres: %s; knee axes: %s)",
                calibrated,
                len(model.marker_labels),
                model.meta["hip_joint_centre"],
                model.meta["knee_axis"],
            )
        else:
            assert static is not None  # given, when no calibrated model is (checked above)
            moving = (read_trial(functional, vertical=vertical) if functional else tr) if functional_wanted else None
            st = read_trial(static, vertical=vertical)
            model, centre_warnings = _calibrate(
                st,
                mmap,
                sides,
                moving,
                feet=feet,
                hip=hip,
                knee=knee,
                ankle=ankle,
                functional_fallback=functional_fallback,
                functional_wanted=functional_wanted,
            )
            del moving, st
            log.info(
                "calibrated %s from %s (%d markers; hip centres: %s; knee axes: %s)",
                ", ".join(model.names),
                static,
                len(model.marker_labels),
                model.meta["hip_joint_centre"],
                model.meta["knee_axis"],
            )
        mk = np.ascontiguousarray(tr.select(list(model.marker_labels), what="movement-trial marker"))
        filled = filled_all[:, [tr.labels.index(lab) for lab in model.marker_labels]]
        del filled_all
        gm = gait_markers(tr, mmap, sides)
        tr.positions = np.empty(
            (0, *tr.positions.shape[1:])
        )  # the markers the model does not use are not needed again: free them
        check_clusters(model, method, str(markers))
        n = mk.shape[0]
        present = finite_points(mk)
        if not present.any():
            raise InputError(
                trial, "markers", f"none of the model's {len(model.marker_labels)} markers has a position in any frame"
            )
        pelvis = model.marker_segment == 0
        if not present[:, pelvis].any():
            raise InputError(
                trial,
                "pelvis markers",
                f"{', '.join(model.segments[0].markers)} have no position in any frame; the pelvis carries every other segment",
            )
        log.info("reconstructing %d frames of %s with %s", n, trial, spec(method).label)
        options = gom.GomOptions(weighting=weighting, max_iter=max_iter)
        outliers = np.zeros(mk.shape[:2], dtype=bool)
        if method == "gom":
            rec, outliers = _gom_with_outlier_rule(model, mk, options, chunk_frames)
        elif method == "gom_sc":
            from bonepose.methods.selfcal import CentrePrior, self_calibrate

            prior = CentrePrior(joints=gom_sc_centres or ("hip",))
            if "ankle" in prior.joints and feet == "hinge":
                raise InputError(
                    None,
                    "--gom-sc-centres",
                    "gom_sc estimates the centres of ball joints; with --feet hinge leave out the ankle",
                )
            rec, _ = self_calibrate(model, mk, options, prior)
        else:
            rec = run_method(method, model, mk, options)
        if rec.model is not None:  # gom_sc calibrated its own centres: the outputs are of its model
            model = rec.model
        und = _determined(model, rec, mk) if not spec(method).per_segment else ~finite_points(rec.poses.p)
        quality, bad_fit = _quality(model, rec, np.where(outliers[..., None], np.nan, mk))
        rec.converged &= ~bad_fit & np.isfinite(rec.cost)
        flagged = ~rec.valid | ~rec.converged | outliers.any(axis=1)
        flags = {
            "valid": rec.valid,
            "converged": rec.converged,
            "iterations": rec.iterations,
            "cost": rec.cost,
            "markers_used": rec.markers_used,
            "markers_filled": filled.sum(axis=1),
        }
        posed = np.all(np.isfinite(rec.poses.p), axis=(1, 2)) & rec.converged
        gait = gait_outputs(
            model,
            rec.poses,
            tr.time_s,
            tr.rate_hz,
            gm,
            posed=posed,
            trial_path=trial,
            trial_meta=tr.meta,
            progression=progression,
            grf=grf,
            events=events,
        )
        summary = {
            "method": method,
            "static": str(static) if static is not None else None,
            "calibrated": str(calibrated) if calibrated is not None else None,
            "trial": str(trial),
            "marker_map": mmap.name,
            "segments": list(model.names),
            "frames": int(n),
            "rate_hz": tr.rate_hz,
            "frames_valid": int(rec.valid.sum()),
            "frames_converged": int(rec.converged.sum()),
            "frames_flagged": int(flagged.sum()),
            "frames_undetermined": int(und.any(axis=1).sum()),
            "frames_with_outliers": int(outliers.any(axis=1).sum()),
            "outliers_per_marker": {lab: int(outliers[:, k].sum()) for k, lab in enumerate(model.marker_labels)},
            "mean_iterations": float(rec.iterations.mean()) if n else 0.0,
            "preprocessing": {
                "fill_gaps_frames": fill_gaps,
                "samples_filled": int(filled.sum()),
                "filter_hz": filter_hz,
                "samples_too_short_to_filter": int(unfiltered) if filter_hz is not None else None,
            },
            **quality,
            "joint_centres": _centres(model, centre_warnings),
            "static_check": model.meta.get("static_check", {}),
            **gait.summary,
            "normative_band": str(normative) if normative else None,
            "gait_warnings": gait.warnings,
            "nulls": "a null is a value that could not be computed (no frame to average over); JSON has no NaN",
        }
        text = json.dumps(_json_safe(summary), indent=2, allow_nan=False) + "\n"
        with outputs as stage:
            spatio = gait.tables["spatiotemporal.csv"]
            toe_off = {sd: spatio["stance_pct"][k] for k, sd in enumerate(spatio["side"])}
            if figure is not None:
                title = f"{trial.name}: {spec(method).label}, mean ± SD over each side's cycles"
                figure.submit(
                    "bonepose.viz.kinematics:write_kinematics",
                    stage / "kinematics",
                    gait.tables["cycles_mean.csv"],
                    toe_off,
                    title=title,
                    normative=band,
                    spatiotemporal=spatio,
                )
            if recording is not None:
                from bonepose.viz.recording import MethodResult

                recording.submit(
                    "bonepose.viz.recording:record_trial",
                    stage / "recording.rrd",
                    recording_id=trial.stem,
                    model=model,
                    time_s=tr.time_s,
                    measured_markers=mk,
                    methods={method: MethodResult(rec.poses, flags)},
                    clinical_deg={k: np.degrees(v) for k, v in gait.angles.items()},
                )
            write_poses(stage / "poses.parquet", rec.poses, tr.time_s, flags)
            write_clinical_angles(stage / "angles.csv", gait.angles, tr.time_s)
            write_mot(
                stage / "angles.mot",
                tr.time_s,
                mapped_columns(gait.angles, columns_map),
                name=f"bonepose {method} {trial.name}",
            )
            for name, table in gait.tables.items():
                write_csv(stage / name, table)
            write_csv(stage / "markers_quality.csv", _quality_table(model, quality["markers"], outliers, filled))
            if keep_markers:
                write_markers(stage / "markers.parquet", model.marker_labels, mk, tr.time_s)
            model.save(stage / "model.json")
            atomic_write_text(stage / "summary.json", text)
            for job in (figure, recording):
                if job is not None:
                    job.wait()
            outputs.commit()
        log.info(
            "wrote %s into %s: %d/%d frames converged",
            ", ".join(outputs.names),
            outputs.out,
            summary["frames_converged"],
            n,
        )
        _warn(summary, max_iter)
        return TrialRun(model=model, reconstruction=rec, time_s=tr.time_s, summary=summary, events=gait.events)
    finally:
        for job in (figure, recording):
            if job is not None:
                job.cancel()


def record_files(folder: Path, out: Path) -> None:
    """Write ``out`` (an .rrd), the recording :func:`reconstruct_files` writes, from what it wrote into ``folder`` with ``keep_markers``.

    It reads ``model.json``, ``markers.parquet``, ``poses.parquet`` (and its
    flags), ``angles.csv`` and ``summary.json``'s method: the same recording,
    made in a later job.
    """
    from bonepose.io.poses import read_model_markers, read_poses
    from bonepose.io.tables import read_table

    require_extra("rerun", "the recording")
    from bonepose.viz.recording import MethodResult, record_trial  # rerun: a second's import, for this job only

    folder = Path(folder)
    model = _load_model(folder / "model.json")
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
    """Whether a marker's residuals (``summary.json``'s ``markers`` entry) pass :data:`MARKER_WARN_RMS_MM` or :data:`MARKER_WARN_MAX_MM`: one to warn about."""
    return marker["residual_rms_mm"] > MARKER_WARN_RMS_MM or marker["residual_max_mm"] > MARKER_WARN_MAX_MM


def _warn(summary: dict, max_iter: int) -> None:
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
            "warning: %d frames fit implausibly (residual RMS above 5 cm): flagged as not converged",
            summary["frames_implausible_fit"],
        )
    for msg in summary.get("joint_centres", {}).get("warnings", []):
        log.warning("warning: %s", msg)
    for msg in summary.get("gait_warnings", []):
        log.warning("warning: %s", msg)
    for side, msg in summary.get("static_check", {}).get("warnings", {}).items():
        log.warning("warning: static trial, %s: %s", side, msg)
