"""A Vicon lab's trial through CGM1: ``bonepose reconstruct --model cgm1`` (:mod:`bonepose.cgm1.model` on files).

Two methods: ``pig``, CGM1 frame by frame as Plug-in Gait computes it, and
``gom``, GOM over the same segments and joint centres
(:mod:`bonepose.cgm1.gom`). With ``gom``, every output of a frame where a
marker of the pelvis, a thigh or a shank is missing is left empty, because
the whole chain is solved at once; a frame that does not converge is
flagged, counted and warned about.

It writes into ``--out``, as one set (:class:`bonepose.io.outset.OutputSet`):

- ``angles.csv``: per frame and output (``RHipAngles`` ...), Plug-in Gait's
  three components in its own order, sagittal, frontal, transverse (deg);
- ``angles.c3d``: the movement trial's markers, with the angles as points
  under Plug-in Gait's labels (each label once: outputs the trial already
  held under those labels, Nexus's, are kept renamed with the suffix
  ``_Nexus``, and ``BONEPOSE:NEXUS_RENAMED`` lists them), the trial's first
  frame and its EVENT section, to open beside Plug-in Gait's own;
- ``summary.json``: the subject's measurements, each with where it was read
  (``subject_measurements``: the ``.vsk``, the static C3D's ``PROCESSING``
  group, the marker map), the hip centres in the pelvis frame (m), each side's
  calibration variant (``wand``, ``kad``, ``kad_med``) and foot flat, the
  calibration as Nexus stores it (``nexus_parameters``, rad, Nexus's names and
  signs), the static foot offsets (deg), the thigh and shank rotation offsets
  (deg), the tibial torsion used (deg, + external), the direction of
  progression, the frames each output could not be computed for (a
  missing marker), and ``marker_rms_mm``: each marker's RMS distance (mm)
  from where the rigid CGM1 model puts it at the method's poses (Plug-in
  Gait's segments are rebuilt every frame, so this shows how far its chain
  departs from the static's geometry). With ``gom`` also
  ``frames_converged``, ``frames_not_converged`` and ``iterations_max``.
"""

from __future__ import annotations

import json
import logging
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from bonepose._shared.atomic import atomic_write_text
from bonepose.cgm1.gom import cgm1_model, cgm1_start, reconstruct_cgm1_gom
from bonepose.cgm1.model import (
    ANGLE_NAMES,
    SIDES,
    CGM1Calibration,
    calibrate_cgm1,
    cgm1_angles,
    cgm1_segments,
    progression_frame,
)
from bonepose.cgm1.subject import Subject
from bonepose.exceptions import InputError
from bonepose.io.c3d import trial_metadata, write_c3d
from bonepose.io.inputs import MAX_TEXT_BYTES, MAX_TRIAL_BYTES, check_input_file, read_trial
from bonepose.io.markermap import MarkerMap, load_markermap
from bonepose.io.outset import OutputSet
from bonepose.io.shipped import resolve_map
from bonepose.io.tables import write_csv
from bonepose.io.trial import MarkerTrial
from bonepose.methods.gom import GomOptions
from bonepose.methods.gom.options import Weighting
from bonepose.model import Model, Poses

__all__ = ["CGM1_OUTPUTS", "CGM1_METHODS", "Cgm1Run", "cgm1_files", "run_cgm1", "write_cgm1"]

log = logging.getLogger(__name__)

CGM1_OUTPUTS = ("angles.csv", "angles.c3d", "summary.json")
#: The suffix ``angles.c3d`` gives the angle outputs a trial already held under Plug-in Gait's labels (Nexus's own).
NEXUS_SUFFIX = "_Nexus"
#: The methods on the CGM1 model: Plug-in Gait's own frame by frame, and GOM.
CGM1_METHODS = ("pig", "gom")


#: GOM's options on CGM1: every marker weighed alike (CGM1's markers sit on bony landmarks, not in clusters).
CGM1_GOM_WEIGHTING: Weighting = "equal"
#: Plug-in Gait's outputs, right then left (``RHipAngles`` ...).
OUTPUT_NAMES = tuple(p + n for p in "RL" for n in ANGLE_NAMES)
#: The summary's words for each method.
_METHOD_TEXT = {
    "pig": "frame by frame, as Plug-in Gait computes it",
    "gom": "GOM over CGM1's segments and joint centres",
}


@dataclass
class Cgm1Run:
    """What :func:`run_cgm1` computed: the summary, the angles ({``RHipAngles``: (N, 3) deg, ...}; NaN where an
    output could not be computed), the movement trial, and the frames GOM did not converge in (N,)."""

    summary: dict
    angles: dict[str, NDArray[np.float64]]
    trial: MarkerTrial
    not_converged: NDArray[np.bool_]


def _angles(
    method: str, tr: MarkerTrial, cal: CGM1Calibration, model: Model, options: GomOptions
) -> tuple[dict[str, NDArray[np.float64]], NDArray[np.bool_], Poses, dict]:
    """The method's angles (NaN in a frame without every marker, with GOM, or not converged), the frames GOM did not
    converge in, its poses and its counts."""
    per_segment = cgm1_segments(tr, cal)
    progression = progression_frame(per_segment)
    if method == "gom":
        lab = tr.select(list(model.marker_labels), what="CGM1 marker")
        rec, segs = reconstruct_cgm1_gom(model, tr, cal, options)
        poses = rec.poses
        incomplete = ~np.all(np.isfinite(lab), axis=(1, 2))
        not_converged = ~rec.converged & ~incomplete
        counts: dict = {
            "frames_converged": int(rec.converged.sum()),
            "frames_not_converged": int(not_converged.sum()),
            "iterations_max": int(rec.iterations.max(initial=0)),
        }
    else:
        segs, incomplete, counts = per_segment, np.zeros(tr.n_frames, dtype=bool), {}
        not_converged = incomplete
        poses = model.forward(cgm1_start(model, per_segment))
    ang = cgm1_angles(segs, progression)
    for k in OUTPUT_NAMES:
        ang[k][incomplete | not_converged] = np.nan
    counts["progression_lab_axis"] = [float(x) for x in progression[:, 0]]  # taken out by run_cgm1
    return ang, not_converged, poses, counts


def run_cgm1(
    *,
    static: Path,
    trial: Path,
    markers: Path | MarkerMap,
    vsk: Path | None = None,
    method: str = "pig",
    vertical: str | None = None,
    gom_options: GomOptions = GomOptions(),
    foot_flat: bool = False,
) -> Cgm1Run:
    """Calibrate CGM1 on ``static`` (checked files) with the subject's measurements (the ``vsk``'s, else the static C3D's
    ``PROCESSING`` group's: :meth:`~bonepose.cgm1.subject.Subject.from_sources`), the static foot levelled with
    ``foot_flat``, and compute ``trial``'s angles by ``method`` (:data:`CGM1_METHODS`), in memory."""
    mmap = markers if isinstance(markers, MarkerMap) else load_markermap(markers)
    static_trial = read_trial(static, vertical=vertical)
    subject = Subject.from_sources(vsk=vsk, c3d=static_trial, map_marker_diameter_m=mmap.marker_diameter_m)
    cal = calibrate_cgm1(static_trial, mmap, subject, foot_flat=foot_flat)
    model = cgm1_model(static_trial, cal)
    tr = read_trial(trial, vertical=vertical)
    ang, not_converged, poses, counts = _angles(method, tr, cal, model, gom_options)
    lab = tr.select(list(model.marker_labels), what="CGM1 marker")
    resid = np.linalg.norm(model.markers(poses) - lab, axis=2)
    n = tr.n_frames
    missing = {k: int((~np.all(np.isfinite(ang[k]), axis=1)).sum()) for k in OUTPUT_NAMES}
    if all(v == n for v in missing.values()):
        absent = [m for j, m in enumerate(model.marker_labels) if not np.isfinite(lab[:, j]).any()]
        if absent and method == "gom":
            raise InputError(
                trial,
                f"markers {', '.join(absent)}",
                "missing in every frame: GOM solves the whole chain at once, so no frame has an output "
                "(--method pig computes each side from its own markers)",
            )
        raise InputError(trial, "markers", "no frame has every marker CGM1 needs for any output")
    progression_axis = counts.pop("progression_lab_axis")
    summary = {
        "model": "CGM1 (Plug-in Gait lower body)",
        "method": _METHOD_TEXT[method],
        "static": str(static),
        "trial": str(trial),
        "vsk": None if vsk is None else str(vsk),
        "markers": mmap.source,
        "frames": int(n),
        "rate_hz": tr.rate_hz,
        "frames_missing_per_output": missing,
        "subject_measurements": subject.measurements(),
        "subject_m": {
            k: v for k, v in asdict(subject).items() if k not in ("tibial_torsion_rad", "sources", "body_mass_kg")
        },
        **_calibration_block(cal),
        "progression_lab_axis": progression_axis,
        "components": "sagittal, frontal, transverse: Plug-in Gait's X, Y, Z of each output",
        "marker_rms_mm": {  # None for a marker the trial never has
            m: float(1e3 * np.sqrt(np.mean(resid[np.isfinite(resid[:, j]), j] ** 2)))
            if np.isfinite(resid[:, j]).any()
            else None
            for j, m in enumerate(model.marker_labels)
        },
        **counts,
    }
    return Cgm1Run(summary=summary, angles={k: ang[k] for k in OUTPUT_NAMES}, trial=tr, not_converged=not_converged)


def _calibration_block(cal: CGM1Calibration) -> dict:
    """The summary's calibration: the pelvis, the hip centres, the static offsets, the KAD sides and offsets."""

    def deg(values: dict[str, float]) -> dict[str, float]:
        return {s: math.degrees(v) for s, v in values.items()}

    return {
        "inter_asis_m": cal.inter_asis_m,
        "hip_centres_pelvis_m": {s: [float(x) for x in c] for s, c in cal.hjc_pelvis_m.items()},
        "calibration_variant": {s: cal.markers.variant(s) for s in SIDES},
        "foot_flat": dict(cal.foot_flat),
        "static_plantarflexion_deg": deg(cal.static_plantarflexion_rad),
        "static_rotation_offset_deg": deg(cal.static_rotation_rad),
        "kad_sides": [s for s, k in cal.markers.kad.items() if k is not None],
        "thigh_rotation_offset_deg": deg(cal.thigh_rotation_rad),
        "shank_rotation_offset_deg": deg(cal.shank_rotation_rad),
        "tibial_torsion_deg": deg(cal.tibial_torsion_rad),
        "ankle_abduction_offset_deg": deg(cal.ankle_abduction_rad),
        "nexus_parameters": cal.nexus_offsets(),
        "static_outlier_frames": dict(cal.static_outlier_frames),
    }


def write_cgm1(run: Cgm1Run, stage: Path) -> None:
    """Write :data:`CGM1_OUTPUTS` of ``run`` into ``stage``."""
    tr, n = run.trial, run.trial.n_frames
    frame = np.arange(n)
    cols: dict[str, list] = {
        c: [] for c in ("frame", "time_s", "output", "sagittal_deg", "frontal_deg", "transverse_deg")
    }
    for k in OUTPUT_NAMES:
        cols["frame"] += frame.tolist()
        cols["time_s"] += tr.time_s.tolist()
        cols["output"] += [k] * n
        for j, c in enumerate(("sagittal_deg", "frontal_deg", "transverse_deg")):
            cols[c] += run.angles[k][:, j].tolist()
    write_csv(stage / "angles.csv", cols)
    # the trial's own markers in its own axes (a C3D's vertical as read, a TRC's Y), then the angles; a C3D's first
    # frame and events kept, and the outputs it held under Plug-in Gait's labels renamed
    is_c3d = tr.meta.get("format") == "c3d"
    meta = trial_metadata(tr) if is_c3d else None
    renamed = {k: k + NEXUS_SUFFIX for k in run.angles if k in tr.labels}
    kept = MarkerTrial(
        tuple(renamed.get(k, k) for k in tr.labels), tr.positions, tr.rate_hz, tr.time_s, tr.source, tr.meta
    )
    write_c3d(
        stage / "angles.c3d",
        kept,
        vertical=tr.meta.get("vertical_axis", "Z") if is_c3d else "Y",
        angles=run.angles,
        first_frame=1 if meta is None else meta.first_frame,
        events=() if meta is None else meta.events,
        note={"NEXUS_RENAMED": list(renamed.values())},
    )
    if meta is not None and meta.untimed_events:
        log.warning(
            "warning: %s: %d event(s) without a finite time left out of angles.c3d", tr.source, meta.untimed_events
        )
    atomic_write_text(stage / "summary.json", json.dumps(run.summary, indent=2, allow_nan=False) + "\n")


def cgm1_files(
    *,
    static: Path,
    trial: Path,
    markers: Path | str,
    vsk: Path | None,
    out: Path | str,
    method: str = "pig",
    vertical: str | None = None,
    max_iter: int = 50,
    foot_flat: bool = False,
    family: tuple[str, ...] = CGM1_OUTPUTS,
) -> Cgm1Run:
    """Calibrate CGM1 on ``static`` with the subject's measurements (``vsk``, else the static C3D's), compute ``trial``'s angles by ``method``
    (:data:`CGM1_METHODS`; GOM with :data:`CGM1_GOM_WEIGHTING` weights and at most ``max_iter`` iterations a
    frame), write :data:`CGM1_OUTPUTS` into ``out`` as one set, removing an earlier run's files of ``family`` that
    it does not write (:class:`~bonepose.io.outset.OutputSet`); return the run."""
    if method not in CGM1_METHODS:
        raise InputError(None, "--method", f"is {method}; with --model cgm1 expected one of {', '.join(CGM1_METHODS)}")
    static = check_input_file(static, "static trial", MAX_TRIAL_BYTES)
    trial = check_input_file(trial, "movement trial", MAX_TRIAL_BYTES)
    markers = check_input_file(resolve_map(markers, "marker map"), "marker map", MAX_TEXT_BYTES)
    vsk = None if vsk is None else check_input_file(vsk, ".vsk", MAX_TEXT_BYTES)
    outputs = OutputSet(out, CGM1_OUTPUTS, family=family)
    outputs.check([static, trial, markers, vsk])
    run = run_cgm1(
        static=static,
        trial=trial,
        markers=markers,
        vsk=vsk,
        method=method,
        vertical=vertical,
        gom_options=GomOptions(weighting=CGM1_GOM_WEIGHTING, max_iter=max_iter),
        foot_flat=foot_flat,
    )
    with outputs as stage:
        write_cgm1(run, stage)
        outputs.commit()
    n = run.trial.n_frames
    left_out = run.summary["static_outlier_frames"]
    if left_out:
        log.warning(
            "warning: static trial: frames of outlying markers left out of the calibration: %s (in summary.json)",
            ", ".join(f"{m} in {k}" for m, k in left_out.items()),
        )
    if run.not_converged.any():
        log.warning(
            "warning: GOM did not converge in %d of %d frames (empty in angles.csv, counted in summary.json)",
            int(run.not_converged.sum()),
            n,
        )
    for k, v in run.summary["frames_missing_per_output"].items():
        if v:
            log.warning(
                "warning: %s: %d of %d frames lack a marker it needs (empty in angles.csv, a gap in angles.c3d)",
                k,
                v,
                n,
            )
    log.info("wrote %s into %s: CGM1 angles (%s) of %d frames", ", ".join(CGM1_OUTPUTS), outputs.out, method, n)
    return run
