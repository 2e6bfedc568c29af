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
  under Plug-in Gait's labels, to open beside Plug-in Gait's own;
- ``summary.json``: the subject's measurements, the hip centres in the
  pelvis frame (m), the static foot offsets (deg), the sides calibrated
  from a KAD and their thigh and shank rotation offsets (deg), the direction of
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
from dataclasses import asdict
from pathlib import Path

import numpy as np

from bonepose.cgm1.gom import cgm1_model, cgm1_start, reconstruct_cgm1_gom
from bonepose.cgm1.model import ANGLE_NAMES, Subject, calibrate_cgm1, cgm1_angles, cgm1_segments, progression_frame
from bonepose.methods.gom import GomOptions

__all__ = ["CGM1_OUTPUTS", "CGM1_METHODS", "cgm1_files"]

log = logging.getLogger("bonepose")

CGM1_OUTPUTS = ("angles.csv", "angles.c3d", "summary.json")
#: The methods on the CGM1 model: Plug-in Gait's own frame by frame, and GOM.
CGM1_METHODS = ("pig", "gom")


def cgm1_files(
    *,
    static: Path,
    trial: Path,
    markers: Path,
    vsk: Path | None,
    out: Path,
    method: str = "pig",
    vertical: str | None = None,
    gom_options: GomOptions = GomOptions(),
) -> tuple[dict, dict[str, np.ndarray]]:
    """Calibrate CGM1 on ``static`` with the subject's ``vsk``, compute ``trial``'s angles by ``method`` (:data:`CGM1_METHODS`),
    write :data:`CGM1_OUTPUTS`; return the summary and the angles ({``RHipAngles``: (N, 3) deg, ...}) that were written."""
    from bonepose._shared.atomic import atomic_write_text
    from bonepose.exceptions import InputError
    from bonepose.io.c3d import write_c3d
    from bonepose.io.inputs import MAX_TEXT_BYTES, MAX_TRIAL_BYTES, check_input_file, read_trial
    from bonepose.io.markermap import load_markermap
    from bonepose.io.outset import OutputSet
    from bonepose.io.shipped import resolve_map
    from bonepose.io.tables import write_csv

    if method not in CGM1_METHODS:
        raise InputError(None, "--method", f"is {method}; with --model cgm1 expected one of {', '.join(CGM1_METHODS)}")
    if vsk is None:
        raise InputError(None, "--vsk", "--model cgm1 needs the subject's .vsk (leg lengths, knee and ankle widths)")
    static = check_input_file(static, "static trial", MAX_TRIAL_BYTES)
    trial = check_input_file(trial, "movement trial", MAX_TRIAL_BYTES)
    markers = check_input_file(resolve_map(markers, "marker map"), "marker map", MAX_TEXT_BYTES)
    vsk = check_input_file(vsk, ".vsk", MAX_TEXT_BYTES)
    outputs = OutputSet(out, CGM1_OUTPUTS)
    outputs.check([static, trial, markers, vsk])
    subject = Subject.from_vsk(vsk)
    mmap = load_markermap(markers)
    static_trial = read_trial(static, vertical=vertical)
    cal = calibrate_cgm1(static_trial, mmap, subject)
    model = cgm1_model(static_trial, cal)
    tr = read_trial(trial, vertical=vertical)
    per_segment = cgm1_segments(tr, cal)
    progression = progression_frame(per_segment)
    lab = tr.select(list(model.marker_labels), what="CGM1 marker")
    extra: dict = {}
    if method == "gom":
        rec, segs = reconstruct_cgm1_gom(model, tr, cal, gom_options)
        poses = rec.poses
        incomplete = ~np.all(np.isfinite(lab), axis=(1, 2))
        not_converged = ~rec.converged & ~incomplete
        extra = {
            "frames_converged": int(rec.converged.sum()),
            "frames_not_converged": int(not_converged.sum()),
            "iterations_max": int(rec.iterations.max(initial=0)),
        }
    else:
        segs, incomplete = per_segment, np.zeros(tr.n_frames, dtype=bool)
        not_converged = incomplete
        poses = model.forward(cgm1_start(model, per_segment))
    ang = cgm1_angles(segs, progression)
    names = [p + n for p in "RL" for n in ANGLE_NAMES]
    for k in names:
        ang[k][incomplete | not_converged] = np.nan
    resid = np.linalg.norm(model.markers(poses) - lab, axis=2)
    marker_rms = {m: float(1e3 * np.sqrt(np.nanmean(resid[:, j] ** 2))) for j, m in enumerate(model.marker_labels)}
    n = tr.n_frames
    missing = {k: int((~np.all(np.isfinite(ang[k]), axis=1)).sum()) for k in names}
    if all(v == n for v in missing.values()):
        raise InputError(trial, "markers", "no frame has every marker CGM1 needs for any output")
    summary = {
        "model": "CGM1 (Plug-in Gait lower body)",
        "method": {
            "pig": "frame by frame, as Plug-in Gait computes it",
            "gom": "GOM over CGM1's segments and joint centres",
        }[method],
        "static": str(static),
        "trial": str(trial),
        "vsk": str(vsk),
        "frames": int(n),
        "rate_hz": tr.rate_hz,
        "frames_missing_per_output": missing,
        "subject_m": {k: v for k, v in asdict(subject).items() if k != "tibial_torsion_rad"},
        "tibial_torsion_deg": {s: math.degrees(v) for s, v in subject.tibial_torsion_rad.items()},
        "inter_asis_m": cal.inter_asis_m,
        "hip_centres_pelvis_m": {s: [float(x) for x in c] for s, c in cal.hjc_pelvis_m.items()},
        "static_plantarflexion_deg": {s: math.degrees(v) for s, v in cal.static_plantarflexion_rad.items()},
        "static_rotation_offset_deg": {s: math.degrees(v) for s, v in cal.static_rotation_rad.items()},
        "kad_sides": [s for s, k in cal.markers.kad.items() if k is not None],
        "thigh_rotation_offset_deg": {s: math.degrees(v) for s, v in cal.thigh_rotation_rad.items()},
        "shank_rotation_offset_deg": {s: math.degrees(v) for s, v in cal.shank_rotation_rad.items()},
        "progression_lab_axis": [float(x) for x in progression[:, 0]],
        "components": "sagittal, frontal, transverse: Plug-in Gait's X, Y, Z of each output",
        "marker_rms_mm": marker_rms,
        **extra,
    }
    frame = np.arange(n)
    cols: dict[str, list] = {
        "frame": [],
        "time_s": [],
        "output": [],
        "sagittal_deg": [],
        "frontal_deg": [],
        "transverse_deg": [],
    }
    for k in names:
        cols["frame"] += frame.tolist()
        cols["time_s"] += tr.time_s.tolist()
        cols["output"] += [k] * n
        for j, c in enumerate(("sagittal_deg", "frontal_deg", "transverse_deg")):
            cols[c] += ang[k][:, j].tolist()
    with outputs as stage:
        write_csv(stage / "angles.csv", cols)
        # the trial's own markers in its own axes (a C3D's vertical as read, a TRC's Y), then the angles
        write_c3d(
            stage / "angles.c3d",
            tr,
            vertical=tr.meta.get("vertical_axis", "Z") if tr.meta.get("format") == "c3d" else "Y",
            angles={k: ang[k] for k in names},
        )
        atomic_write_text(stage / "summary.json", json.dumps(summary, indent=2, allow_nan=False) + "\n")
        outputs.commit()
    if not_converged.any():
        log.warning(
            "warning: GOM did not converge in %d of %d frames (empty in angles.csv, counted in summary.json)",
            int(not_converged.sum()),
            n,
        )
    for k, v in missing.items():
        if v:
            log.warning(
                "warning: %s: %d of %d frames lack a marker it needs (empty in angles.csv, a gap in angles.c3d)",
                k,
                v,
                n,
            )
    log.info("wrote %s into %s: CGM1 angles (%s) of %d frames", ", ".join(CGM1_OUTPUTS), outputs.out, method, n)
    return summary, {k: ang[k] for k in names}
