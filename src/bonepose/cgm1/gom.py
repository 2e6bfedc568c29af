"""GOM on the CGM1 model: Plug-in Gait's segments and joint centres, every frame solved as one linked chain.

Plug-in Gait (:mod:`bonepose.cgm1.model`) builds each segment from two of its own
markers and the joint centre of the segment above: the femur from the HJC,
THI and KNE, the tibia from the KJC, TIB and ANK. An error in the pelvis or
the femur therefore passes unchecked down the leg, and the shank's markers
never inform the femur. :func:`cgm1_model` turns a CGM1 calibration into a
bonepose :class:`~bonepose.model.Model` of the same segments and centres,
and :func:`reconstruct_cgm1_gom` solves it by GOM (Lu & O'Connor 1999):
every marker of the pelvis, the thighs and the shanks pulls on every segment
through ball joints at the hips and the knees.

- **The model**: the pelvis (the ASIS and PSIS or sacrum markers), and per
  side the thigh (THI, KNE) on a ball joint at Davis's HJC and the shank
  (TIB, ANK) on a ball joint at the KJC; the AJC is a point of the shank.
  Each segment's frame is Plug-in Gait's (the torsioned tibia for the
  shank; with a KAD, the thigh and shank wands turned by their offsets) with its axes in ISB order (X anterior, Y the segment's long axis,
  Z to the right: Plug-in Gait's X, Z and −Y), and its origin at its
  proximal joint centre, as bonepose's models have. The marker positions
  and the centres are their means in those frames over the static trial.
- **The start** is Plug-in Gait's own frame-by-frame solution (what SOM is
  to the paper's GOM): the thigh and the shank have two markers each, too
  few for SOM. Frames where it is undefined start from the nearest frame
  where it is.
- **The weights** are equal: GOM's ``W_i = I / e_i`` needs a SOM residual
  per segment, and a two-marker segment has none.
- **The feet** are not solved: Plug-in Gait's dynamic foot has one marker
  of its own (the toe; the heel is a static marker) and takes its rotation
  about its long axis from the (untorsioned) tibia. Each foot is built from GOM's AJC and
  tibia by Plug-in Gait's definition (:func:`bonepose.cgm1.model.foot_frames`),
  with the static offsets.

The angles are then Plug-in Gait's, by :func:`bonepose.cgm1.model.cgm1_angles`,
so they compare cell by cell with its output.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from bonepose.cgm1.model import (
    SIDES,
    CGM1Calibration,
    CGM1Segments,
    cgm1_segments,
    cgm1_static_positions,
    cgm1_static_segments,
    foot_frames,
    untorsioned,
)
from bonepose.exceptions import InputError
from bonepose.io.trial import MarkerTrial
from bonepose.methods import gom
from bonepose.methods.base import Reconstruction
from bonepose.model import SIDE_SUFFIX, BallJoint, Coordinates, FreeJoint, Model, Poses, Segment

Array = NDArray[np.float64]

__all__ = ["PIG_TO_ISB", "cgm1_model", "cgm1_start", "reconstruct_cgm1_gom", "segments_from_poses"]

#: ``R_isb = R_pig @ PIG_TO_ISB``: ISB's X, Y, Z are Plug-in Gait's X, Z, −Y.
PIG_TO_ISB = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def _model_frames(segs: CGM1Segments) -> dict[str, tuple[Array, Array]]:
    """Each model segment's (R (N, 3, 3) in ISB order, origin (N, 3) m) from CGM1's segments."""
    out = {"pelvis": (segs.R["pelvis"] @ PIG_TO_ISB, segs.origin["pelvis"])}
    for side in SIDES:
        s = SIDE_SUFFIX[side]
        out["thigh" + s] = (segs.R["femur" + s] @ PIG_TO_ISB, segs.centres["HJC" + s])
        out["shank" + s] = (segs.R["tibia" + s] @ PIG_TO_ISB, segs.centres["KJC" + s])
    return out


def _local_mean(R: Array, origin: Array, x: Array, ok: NDArray) -> Array:
    """The mean over the frames ``ok`` of ``x`` (N, 3) m in the frame (R, origin): (3,) m."""
    return np.einsum("nji,nj->ni", R[ok], x[ok] - origin[ok]).mean(axis=0)


def cgm1_model(static: MarkerTrial, cal: CGM1Calibration) -> Model:
    """The CGM1 model of ``cal`` as a bonepose Model (see the module), its positions the static trial's means."""
    segs = cgm1_static_segments(static, cal, feet=False)
    frames = _model_frames(segs)
    mk = cal.markers
    labels = {"pelvis": [mk.rasi, mk.lasi, *mk.back]}
    for side in SIDES:
        labels["thigh" + SIDE_SUFFIX[side]] = [mk.side[side]["THI"], mk.side[side]["KNE"]]
        labels["shank" + SIDE_SUFFIX[side]] = [mk.side[side]["TIB"], mk.side[side]["ANK"]]
    at = cgm1_static_positions(static, cal)  # a KAD side's KNE is the KAD's vertex, where the movement trials' KNE goes
    pos = np.stack([at[lab] for v in labels.values() for lab in v], axis=1)
    ok = np.all(np.isfinite(pos), axis=(1, 2)) & np.all(
        [np.all(np.isfinite(segs.centres[c]), axis=1) for c in segs.centres], axis=0
    )
    if not ok.any():
        raise InputError(static.source, "markers", "no static frame has every marker CGM1 needs")
    segments = [
        Segment(
            "pelvis",
            None,
            FreeJoint(),
            "root",
            np.zeros(3),
            tuple(labels["pelvis"]),
            np.stack([_local_mean(*frames["pelvis"], at[m], ok) for m in labels["pelvis"]]),
        )
    ]
    points = {}
    for side in SIDES:
        s = SIDE_SUFFIX[side]
        for kind, parent, joint in (("thigh", "pelvis", "hip"), ("shank", "thigh" + s, "knee")):
            name = kind + s
            R, o = frames[name]
            local = np.stack([_local_mean(R, o, at[m], ok) for m in labels[name]])
            centre = _local_mean(*frames[parent], o, ok)
            segments.append(
                Segment(name, parent, BallJoint(), joint + s, centre, tuple(labels[name]), local, side=side, kind=kind)
            )
        points["AJC" + s] = ("shank" + s, _local_mean(*frames["shank" + s], segs.centres["AJC" + s], ok))
    meta = {"model": "cgm1", "static_trial": str(static.source), "static_frames_used": int(ok.sum())}
    return Model(segments=tuple(segments), points=points, meta=meta)


def segments_from_poses(
    model: Model, poses: Poses, cal: CGM1Calibration, toe: dict[str, Array] | None = None
) -> CGM1Segments:
    """Plug-in Gait's segments (:class:`~bonepose.cgm1.model.CGM1Segments`) of the CGM1 model's poses.

    ``toe`` gives each side's toe marker (N, 3) m for the feet (built from
    the pose's AJC and tibia by Plug-in Gait's definition, with the static
    offsets); without it the feet are NaN.
    """
    i = {n: poses.index(n) for n in model.names}
    back = PIG_TO_ISB.T
    R = {"pelvis": poses.R[:, i["pelvis"]] @ back}
    origin = {"pelvis": poses.p[:, i["pelvis"]]}
    centres = {}
    for side in SIDES:
        s = SIDE_SUFFIX[side]
        hjc, kjc, ajc = poses.p[:, i["thigh" + s]], poses.p[:, i["shank" + s]], model.point(poses, "AJC" + s)
        Rt = poses.R[:, i["shank" + s]] @ back
        R["femur" + s], origin["femur" + s] = poses.R[:, i["thigh" + s]] @ back, kjc
        R["tibia" + s], origin["tibia" + s] = Rt, ajc
        Ru = untorsioned(Rt, cal.tibial_torsion_rad[side], side)
        R["tibia_untorsioned" + s], origin["tibia_untorsioned" + s] = Ru, ajc
        if toe is not None:  # a movement trial's foot on the untorsioned tibia, as Plug-in Gait's
            R["foot" + s] = foot_frames(ajc, toe[side], Ru, side, cal.offsets[side])
        else:
            R["foot" + s] = np.full_like(Rt, np.nan)
        origin["foot" + s] = ajc
        centres["HJC" + s], centres["KJC" + s], centres["AJC" + s] = hjc, kjc, ajc
    return CGM1Segments(R=R, origin=origin, centres=centres)


def cgm1_start(model: Model, per_segment: CGM1Segments) -> Coordinates:
    """GOM's start: Plug-in Gait's own frame-by-frame segments as the model's coordinates, unplaced frames filled."""
    frames = _model_frames(per_segment)
    R = np.stack([frames[n][0] for n in model.names], axis=1)
    p = np.stack([frames[n][1] for n in model.names], axis=1)
    q0 = model.coordinates(Poses(R=R, p=p, segments=model.names))
    return gom.fill_unplaced(model, q0)


def reconstruct_cgm1_gom(
    model: Model,
    trial: MarkerTrial,
    cal: CGM1Calibration,
    options: gom.GomOptions = gom.GomOptions(),
    *,
    feet: bool = True,
) -> tuple[Reconstruction, CGM1Segments]:
    """GOM on the CGM1 model for a movement trial: the reconstruction, and Plug-in Gait's segments of its poses.

    Missing markers drop their residuals, as in GOM; a frame without any
    marker of a segment's chain keeps the nearest frame's start and is
    reported by ``Reconstruction.markers_used``. Without ``feet`` the toe
    markers are not read and the feet are NaN.
    """
    markers = trial.select(list(model.marker_labels), what="CGM1 marker")
    per_segment = cgm1_segments(trial, cal, feet=False)
    q0 = cgm1_start(model, per_segment)
    w = np.ones(markers.shape[:2])
    q, info = gom.solve(gom.Problem(model), markers, q0, w, options)
    rec = gom.result(
        model, q, info, markers, w, np.full((markers.shape[0], model.n_segments), np.nan), method="gom_cgm1"
    )
    if not feet:
        return rec, segments_from_poses(model, rec.poses, cal)
    toes = trial.select([cal.markers.side[s]["TOE"] for s in SIDES], what="CGM1 marker")
    return rec, segments_from_poses(model, rec.poses, cal, {s: toes[:, k] for k, s in enumerate(SIDES)})
