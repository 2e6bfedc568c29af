"""A Vicon lab's trial through CGM1: ``bonepose reconstruct --model cgm1`` (:mod:`bonepose.cgm1` on files).

It writes into ``--out``, as one set (:class:`bonepose.io.outset.OutputSet`):

- ``angles.csv``: per frame and output (``RHipAngles`` ...), Plug-in Gait's
  three components in its own order, sagittal, frontal, transverse (deg);
- ``angles.c3d``: the movement trial's markers, with the angles as points
  under Plug-in Gait's labels, to open beside Plug-in Gait's own;
- ``summary.json``: the subject's measurements, the hip centres in the
  pelvis frame (m), the static foot offsets (deg), the direction of
  progression, and the frames each output could not be computed for (a
  missing marker).
"""

from __future__ import annotations

import json
import logging
import math
from dataclasses import asdict
from pathlib import Path

import numpy as np

from .cgm1 import ANGLE_NAMES, Subject, calibrate_cgm1, cgm1_angles, cgm1_segments, progression_frame

__all__ = ["CGM1_OUTPUTS", "cgm1_files"]

log = logging.getLogger("bonepose")

CGM1_OUTPUTS = ("angles.csv", "angles.c3d", "summary.json")


def cgm1_files(*, static: Path, trial: Path, markers: Path, vsk: Path | None, out: Path, vertical: str | None = None) -> tuple[dict, dict[str, np.ndarray]]:
    """Calibrate CGM1 on ``static`` with the subject's ``vsk``, compute ``trial``'s angles frame by frame, write :data:`CGM1_OUTPUTS`;
    return the summary and the angles ({``RHipAngles``: (N, 3) deg, ...}) that were written."""
    from .exceptions import InputError
    from .io.atomic import atomic_write_text
    from .io.c3d import write_c3d
    from .io.markermap import load_markermap
    from .io.outset import OutputSet
    from .io.results import write_csv
    from .labtrial import MAX_TEXT_BYTES, MAX_TRIAL_BYTES, check_input_file, read_trial

    if vsk is None:
        raise InputError(None, "--vsk", "--model cgm1 needs the subject's .vsk (leg lengths, knee and ankle widths)")
    static = check_input_file(static, "static trial", MAX_TRIAL_BYTES)
    trial = check_input_file(trial, "movement trial", MAX_TRIAL_BYTES)
    markers = check_input_file(markers, "marker map", MAX_TEXT_BYTES)
    vsk = check_input_file(vsk, ".vsk", MAX_TEXT_BYTES)
    outputs = OutputSet(out, CGM1_OUTPUTS)
    outputs.check([static, trial, markers, vsk])
    subject = Subject.from_vsk(vsk)
    mmap = load_markermap(markers)
    cal = calibrate_cgm1(read_trial(static, vertical=vertical), mmap, subject)
    tr = read_trial(trial, vertical=vertical)
    segs = cgm1_segments(tr, cal)
    progression = progression_frame(segs)
    ang = cgm1_angles(segs, progression)
    names = [p + n for p in "RL" for n in ANGLE_NAMES]
    n = tr.n_frames
    missing = {k: int((~np.all(np.isfinite(ang[k]), axis=1)).sum()) for k in names}
    if all(v == n for v in missing.values()):
        raise InputError(trial, "markers", "no frame has every marker CGM1 needs for any output")
    summary = {
        "model": "CGM1 (Plug-in Gait lower body), frame by frame",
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
        "progression_lab_axis": [float(x) for x in progression[:, 0]],
        "components": "sagittal, frontal, transverse: Plug-in Gait's X, Y, Z of each output",
    }
    frame = np.arange(n)
    cols: dict[str, list] = {"frame": [], "time_s": [], "output": [], "sagittal_deg": [], "frontal_deg": [], "transverse_deg": []}
    for k in names:
        cols["frame"] += frame.tolist()
        cols["time_s"] += tr.time_s.tolist()
        cols["output"] += [k] * n
        for j, c in enumerate(("sagittal_deg", "frontal_deg", "transverse_deg")):
            cols[c] += ang[k][:, j].tolist()
    with outputs as stage:
        write_csv(stage / "angles.csv", cols)
        # the trial's own markers in its own axes (a C3D's vertical as read, a TRC's Y), then the angles
        write_c3d(stage / "angles.c3d", tr, vertical=tr.meta.get("vertical_axis", "Z") if tr.meta.get("format") == "c3d" else "Y", angles={k: ang[k] for k in names})
        atomic_write_text(stage / "summary.json", json.dumps(summary, indent=2, allow_nan=False) + "\n")
        outputs.commit()
    for k, v in missing.items():
        if v:
            log.warning("warning: %s: %d of %d frames lack a marker it needs (empty in angles.csv, a gap in angles.c3d)", k, v, n)
    log.info("wrote %s into %s: CGM1 angles of %d frames", ", ".join(CGM1_OUTPUTS), outputs.out, n)
    return summary, {k: ang[k] for k in names}
