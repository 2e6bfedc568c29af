"""Subject calibration from a static trial.

Anatomical frames from palpated landmarks, in the manner of Cappozzo et al.
(1995), oriented as ISB recommends (Wu et al. 2002): X anterior, Y superior,
Z to the right, on both sides.

- **Pelvis:** origin at mid-ASIS; Z along LASIS→RASIS; X the component of
  (mid-PSIS or sacrum → mid-ASIS) orthogonal to Z; Y = Z × X.
- **Hip joint centre**: by :class:`~bonepose.calibration.hip_centre.HipCentre`, a
  point in the pelvis frame from mid-ASIS: Bell et al. (1990) by default
  (the reproduction's), Harrington et al. (2007), Hara et al. (2016), or
  given (a functional centre is given by :mod:`bonepose.calibration.functional`).
- **Thigh:** origin at the HJC; Y from the knee joint centre (mid-epicondyles)
  to the HJC; Z the component of the epicondylar axis, pointing right,
  orthogonal to Y; X = Y × Z. A functional knee axis (SARA), when given,
  replaces the epicondylar axis and the knee centre.
- **Shank:** origin at the KJC; Y from the ankle joint centre (mid-malleoli,
  or on a functional ankle axis) to the KJC; Z from the malleoli like the
  thigh's; X = Y × Z. A hinge ankle turns about the shank's Z, or about the
  functional axis when one is given.

Each cluster marker is then expressed in its segment's frame (the paper's
P*), and each joint centre in its parent's frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.typing import NDArray

from bonepose.angles import grood_suntay
from bonepose.calibration.hip_centre import BELL_HJC, HipCentre, PelvisMeasures, hip_centre_local
from bonepose.exceptions import InputError
from bonepose.io.markermap import MarkerMap, SegmentMarkers
from bonepose.io.trial import MarkerTrial
from bonepose.model import JOINT_KINDS, SIDE_SIGN, SIDE_SUFFIX, BallJoint, FreeJoint, HingeJoint, Joint, Model, Segment
from bonepose.so3 import finite_points, frame_from_axes

Array = NDArray[np.float64]

__all__ = [
    "calibrate",
    "recalibrate",
    "static_frames",
    "StaticFrame",
    "static_positions",
    "static_inliers",
    "JointAxis",
    "BELL_HJC",
    "INTER_ASIS_RANGE_M",
    "SEGMENT_LENGTH_RANGE_M",
    "MARKER_TO_BONE_MAX_M",
    "MIN_FRAME_ANGLE_DEG",
    "STANDING_RANGE_DEG",
]


#: Static outlier rule: a frame's marker farther from the marker's median position than
#: max(STATIC_OUTLIER_FLOOR_M, STATIC_OUTLIER_K robust scales) is left out of its mean.
STATIC_OUTLIER_FLOOR_M = 0.01
STATIC_OUTLIER_K = 5.0

#: Plausible adult-to-child anthropometry (m), after Winter (2009), Biomechanics and Motor Control of
#: Human Movement, Table 4.1 (segment lengths as fractions of stature 0.245 H thigh, 0.246 H shank,
#: for H from 0.9 to 2.2 m, with margins) and the inter-ASIS widths reported for the Bell and Davis
#: regressions (about 0.15 to 0.33 m).
INTER_ASIS_RANGE_M = (0.12, 0.40)
SEGMENT_LENGTH_RANGE_M = (0.18, 0.65)
#: How far (m) a cluster marker may sit from its segment's bone line (origin to distal joint centre).
MARKER_TO_BONE_MAX_M = 0.25
#: The least angle (deg) between the two landmark directions that define a frame.
MIN_FRAME_ANGLE_DEG = 10.0
#: Standing ranges of the static pose's own angles (deg) outside which a warning is given. Quiet standing puts the
#: knee between some 10 deg of hyperextension and 15 deg of flexion, and the hip's ISB flexion near the pelvis's own
#: anterior tilt, which in healthy adults spans about 0 to 30 deg (ASIS-PSIS plane; more where the PSIS markers sit on
#: soft tissue), less a thigh's lean of a few degrees. On the corpus's Nexus statics (../shared/data/corpus: two adults
#: and four children, seven statics, with the Vicon sample) the default model reads hip flexion from -15.5 to 32.0 deg
#: and knee flexion from -7.4 to 6.6 deg over the Harrington, Bell and Hara rules: these ranges raise no alarm on
#: them (the earlier -10..25 and -5..15 did on 3 of 14 sides), and a swapped or misplaced landmark still falls far out.
STANDING_RANGE_DEG = {"knee": (-10.0, 15.0), "hip": (-20.0, 35.0)}


def static_inliers(xyz: Array) -> NDArray[np.bool_]:
    """The samples (N, M) of a static trial's positions (N, M, 3) m that are present and not outliers: a marker's sample
    is an outlier when it is farther from the marker's median position than ``max(STATIC_OUTLIER_FLOOR_M,
    STATIC_OUTLIER_K x 1.4826 x the median distance)``."""
    ok = finite_points(xyz)
    keep = np.zeros(ok.shape, dtype=bool)
    for k in range(xyz.shape[1]):  # per marker
        if ok[:, k].any():
            d = np.linalg.norm(xyz[:, k] - np.median(xyz[ok[:, k], k], axis=0), axis=-1)
            limit = max(STATIC_OUTLIER_FLOOR_M, STATIC_OUTLIER_K * 1.4826 * float(np.median(d[ok[:, k]])))
            keep[:, k] = ok[:, k] & (d <= limit)
    return keep


def static_positions(
    static: MarkerTrial, labels: list[str], rejected: dict[str, int] | None = None
) -> dict[str, Array]:
    """Mean position (3,) in m of each label over the static trial's frames, outlying frames left out
    (:func:`static_inliers`); ``rejected`` receives the count per marker. Without outliers this is the plain mean."""
    xyz = static.select(labels, what="static-trial marker")
    ok = finite_points(xyz)
    for k, lab in enumerate(labels):
        if not ok[:, k].any():
            raise InputError(static.source, f"marker {lab}", "missing in every frame of the static trial")
    keep = static_inliers(xyz)
    if rejected is not None:
        rejected.update({lab: int(n) for lab, n in zip(labels, (ok & ~keep).sum(axis=0), strict=True) if n})
    if ok.all():  # every marker in every frame: one sum for all markers
        mean = np.where(keep[..., None], xyz, 0.0).sum(axis=0) / keep.sum(axis=0)[:, None]
        return {lab: mean[k] for k, lab in enumerate(labels)}
    return {lab: xyz[keep[:, k], k].mean(axis=0) for k, lab in enumerate(labels)}


def _angle_deg(a: Array, b: Array) -> float:
    c = abs(float(np.dot(a, b))) / max(float(np.linalg.norm(a) * np.linalg.norm(b)), 1e-300)
    return float(np.degrees(np.arccos(min(c, 1.0))))


def _frame(source: str, where: str, primary: Array, secondary: Array, order: str) -> Array:
    """frame_from_axes, refusing two directions within MIN_FRAME_ANGLE_DEG of each other (near-collinear landmarks)."""
    if np.linalg.norm(primary) < 1e-3 or np.linalg.norm(secondary) < 1e-3:
        raise InputError(source, where, "the landmarks do not define a frame (coincident landmarks)")
    ang = _angle_deg(primary, secondary)
    if ang < MIN_FRAME_ANGLE_DEG:
        raise InputError(
            source,
            where,
            f"the landmarks are nearly collinear ({ang:.1f} deg between the frame's two directions; at least {MIN_FRAME_ANGLE_DEG:g} needed)",
        )
    return frame_from_axes(primary, secondary, order)


def _in_range(source: str, where: str, value: float, rng: tuple[float, float], what: str) -> None:
    lo, hi = rng
    if not lo <= value <= hi:
        hint = " (are the file's units right?)" if value > hi * 2 or value < lo / 2 else ""
        raise InputError(source, where, f"{what} is {value:.3f} m; a person's lies between {lo:g} and {hi:g} m{hint}")


def _local(R: Array, o: Array, x: Array) -> Array:
    return (x - o) @ R


@dataclass(frozen=True)
class JointAxis:
    """A functional joint axis (SARA) at the static pose: the axis's direction and the joint centre on it, both in the lab (m)."""

    axis: Array
    centre_m: Array


def calibrate(
    static: MarkerTrial,
    markermap: MarkerMap,
    sides: tuple[str, ...] = ("right",),
    *,
    feet: str | None = None,
    hip: HipCentre | None = None,
    knee_axes: dict[str, JointAxis] | None = None,
    ankle_axes: dict[str, JointAxis] | None = None,
) -> Model:
    """Build a calibrated pelvis–thigh–shank model from a static trial.

    Parameters
    ----------
    static : MarkerTrial
        The standing trial, averaged over its frames.
    markermap : MarkerMap
        Clusters and landmarks per segment.
    sides : tuple of str
        ``("right",)`` is the paper's model; ``("right", "left")`` the
        bilateral one.
    feet : {None, "ball", "hinge"}
        Add a foot on each side whose map has one, on a ball ankle or on a
        hinge about the shank's medio-lateral axis. The foot frame has its
        origin at the ankle centre, X from heel to toe, Z the shank's Z made
        orthogonal to it, Y = Z × X.
    hip : HipCentre, optional
        The hip-centre rule (:data:`~bonepose.calibration.hip_centre.DEFAULT_HIP_CENTRE`, Harrington's, when
        None; see :mod:`bonepose.calibration.hip_centre`).
    knee_axes : dict, optional
        Per side, a functional knee axis and centre (:class:`JointAxis`) that
        replace the epicondylar axis and the epicondyle midpoint.
    ankle_axes : dict, optional
        Per side, a functional ankle axis and centre (with ``feet``): the
        centre replaces the malleoli midpoint, and a hinge ankle turns about
        the axis (the shank frame keeps the malleoli's Z, as ISB defines it).

    Returns
    -------
    Model
        Root ``pelvis`` (free), then per side ``thigh_x`` on a ball hip and
        ``shank_x`` on a ball knee; points ``AJC_x`` on each shank.

    Examples
    --------
    >>> from bonepose.io import read_trc, load_markermap
    >>> from bonepose.calibration.static import calibrate
    >>> model = calibrate(read_trc("resources/opensim_subject01/subject01_static.trc"), load_markermap("src/bonepose/data/markermaps/opensim_gait2354.yaml"))
    >>> walk = read_trc("resources/opensim_subject01/subject01_walk1.trc")
    >>> markers = walk.select(list(model.marker_labels))
    >>> model.names, len(model.marker_labels)
    (('pelvis', 'thigh_r', 'shank_r'), 9)
    >>> both = calibrate(read_trc("resources/opensim_subject01/subject01_static.trc"), load_markermap("src/bonepose/data/markermaps/opensim_gait2354.yaml"), ("right", "left"))
    >>> both.names
    ('pelvis', 'thigh_r', 'shank_r', 'thigh_l', 'shank_l')
    """
    hip = hip if hip is not None else HipCentre()
    for side in sides:
        if side not in markermap.sides:
            raise InputError(markermap.source, side, f"side {side!r} is not in the marker map")
    if feet not in (None, "ball", "hinge"):
        raise InputError(markermap.source, "feet", f"expected None, 'ball' or 'hinge', got {feet!r}")
    if feet == "ball":
        for side in sides:
            foot = markermap.sides[side].get("foot")
            if foot is not None and len(foot.cluster) < 3:
                raise InputError(
                    markermap.source,
                    f"{side}.foot.cluster",
                    f"has {len(foot.cluster)} markers ({', '.join(foot.cluster)}): on a ball ankle they do not determine "
                    "the foot's rotation about their line (its inversion); name a third foot marker, or use --feet hinge "
                    "(the ankle's axis fixes that rotation)",
                )
    rejected: dict[str, int] = {}
    pos = static_positions(static, sorted(_labels(markermap, sides, feet)), rejected)

    def lm(seg_landmarks: dict[str, str], key: str) -> Array:
        return pos[seg_landmarks[key]]

    pl = markermap.pelvis.landmarks
    asis_r, asis_l = lm(pl, "asis_r"), lm(pl, "asis_l")
    back = lm(pl, "sacrum") if "sacrum" in pl else 0.5 * (lm(pl, "psis_r") + lm(pl, "psis_l"))
    mid_asis = 0.5 * (asis_r + asis_l)
    width = float(np.linalg.norm(asis_r - asis_l))
    _in_range(static.source, "pelvis landmarks", width, INTER_ASIS_RANGE_M, "the inter-ASIS width")
    R_pel = _frame(static.source, "pelvis landmarks", asis_r - asis_l, mid_asis - back, "zx")
    has_back = "sacrum" in pl or ("psis_r" in pl and "psis_l" in pl)
    if R_pel[1, 1] < 0.5:  # the pelvis's superior axis in the (Y-up) lab
        raise InputError(
            static.source, "pelvis landmarks",
            f"the pelvis is not upright in the static trial (its superior axis is {np.degrees(np.arccos(np.clip(R_pel[1, 1], -1, 1))):.0f} deg from the lab's vertical): "
            "are the right and left ASIS swapped, the sacrum/PSIS in front of them, or the lab's vertical not the one given (--vertical)?",
        )  # fmt: skip
    segments = [
        Segment(
            name="pelvis",
            parent=None,
            joint=FreeJoint(),
            joint_name="root",
            joint_centre=np.zeros(3),
            markers=markermap.pelvis.cluster,
            marker_local=np.array([_local(R_pel, mid_asis, pos[m]) for m in markermap.pelvis.cluster]),
            side="none",
            kind="pelvis",
        )
    ]
    points: dict[str, tuple[str, Array]] = {}
    frames: dict[str, dict[str, list]] = {"pelvis": _static_frame(R_pel, mid_asis)}
    hjcs: dict[str, Array] = {}
    standing: dict[str, tuple[Array, Array, Array]] = {}
    for side in sides:
        sfx, sign = SIDE_SUFFIX[side], SIDE_SIGN[side]
        thigh, shank = markermap.sides[side]["thigh"], markermap.sides[side]["shank"]
        # a marker set without medial landmarks gives the joint width instead:
        # the medial point is a width plus a marker diameter medial of the
        # lateral marker (so the centre is width/2 + radius in), along the
        # pelvis's medio-lateral axis
        medial = -sign * R_pel[:, 2]

        def med(seg: SegmentMarkers, lat_key: str, med_key: str, medial: Array = medial) -> Array:
            if med_key in seg.landmarks:
                return lm(seg.landmarks, med_key)
            return lm(seg.landmarks, lat_key) + (cast(float, seg.width_m) + markermap.marker_diameter_m) * medial

        e_lat, e_med = lm(thigh.landmarks, "epicondyle_lat"), med(thigh, "epicondyle_lat", "epicondyle_med")
        m_lat, m_med = lm(shank.landmarks, "malleolus_lat"), med(shank, "malleolus_lat", "malleolus_med")
        asis = asis_r if sign > 0 else asis_l
        measures = PelvisMeasures(
            width,
            float(np.linalg.norm(mid_asis - back)) if has_back else None,
            {side: float(np.linalg.norm(asis - m_med))},
        )
        hjc_local = hip_centre_local(hip, measures, side, sign, static.source)
        hjc = R_pel @ hjc_local + mid_asis
        hjcs[side] = hjc_local
        kjc = 0.5 * (e_lat + e_med)
        knee_axis = sign * (e_lat - e_med)
        if knee_axes is not None and side in knee_axes:
            ka = knee_axes[side]
            knee_axis = _sensed(ka.axis, knee_axis)  # the epicondyles' sense: + to the right
            kjc = np.asarray(ka.centre_m, dtype=float)
        ajc = 0.5 * (m_lat + m_med)
        ankle = None
        if ankle_axes is not None and side in ankle_axes:
            if feet is None:
                raise InputError(
                    markermap.source, f"{side} ankle", "a functional ankle axis needs the feet (--feet ball|hinge)"
                )
            ankle = ankle_axes[side]
            ajc = np.asarray(ankle.centre_m, dtype=float)
        for seg_name, top, bottom, what in (("thigh", hjc, kjc, "hip to knee"), ("shank", kjc, ajc, "knee to ankle")):
            length = float(np.linalg.norm(top - bottom))
            where = f"{seg_name}{sfx} landmarks"
            _in_range(static.source, where, length, SEGMENT_LENGTH_RANGE_M, f"the {seg_name}'s length ({what} centre)")
        R_th = _frame(static.source, f"thigh{sfx} landmarks", hjc - kjc, knee_axis, "yz")
        R_sh = _frame(static.source, f"shank{sfx} landmarks", kjc - ajc, sign * (m_lat - m_med), "yz")
        _check_side(
            static, markermap, side, pos, sign * R_pel[:, 2], mid_asis, (hjc, kjc, ajc), (e_lat, e_med, m_lat, m_med)
        )
        standing[side] = (R_pel, R_th, R_sh)
        frames[f"thigh{sfx}"] = _static_frame(R_th, hjc, knee_axis)
        frames[f"shank{sfx}"] = _static_frame(R_sh, kjc, sign * (m_lat - m_med))

        def child(
            kind: str,
            parent: str,
            joint: Joint,
            centre_in_parent: Array,
            cluster: tuple[str, ...],
            R: Array,
            origin: Array,
            sfx: str = sfx,
            side: str = side,
        ) -> Segment:
            local = np.array([_local(R, origin, pos[m]) for m in cluster])
            return Segment(
                f"{kind}{sfx}", parent, joint, f"{JOINT_KINDS[kind]}{sfx}", centre_in_parent, cluster, local, side, kind
            )

        segments.append(child("thigh", "pelvis", BallJoint(), hjc_local, thigh.cluster, R_th, hjc))
        segments.append(child("shank", f"thigh{sfx}", BallJoint(), _local(R_th, hjc, kjc), shank.cluster, R_sh, kjc))
        points[f"AJC{sfx}"] = (f"shank{sfx}", _local(R_sh, kjc, ajc))
        foot = markermap.sides[side].get("foot")
        if feet is not None and foot is not None:
            heel, toe = lm(foot.landmarks, "heel"), lm(foot.landmarks, "toe")
            R_ft = _frame(static.source, f"foot{sfx} landmarks", toe - heel, R_sh[:, 2], "xz")
            if not np.all(np.isfinite(R_ft)):
                raise InputError(static.source, f"foot{sfx} landmarks", "the heel and toe coincide")
            rel0 = R_sh.T @ R_ft
            hinge_lab = None if ankle is None else _sensed(ankle.axis, sign * (m_lat - m_med))
            hinge_axis = (0.0, 0.0, 1.0) if hinge_lab is None else _triple(R_sh.T @ hinge_lab)
            joint = BallJoint() if feet == "ball" else HingeJoint(axis=hinge_axis, offset=_matrix(rel0))
            segments.append(child("foot", f"shank{sfx}", joint, _local(R_sh, kjc, ajc), foot.cluster, R_ft, ajc))
            frames[f"foot{sfx}"] = _static_frame(R_ft, ajc, toe - heel)
            if hinge_lab is not None:
                frames[f"foot{sfx}"]["hinge_axis"] = [float(x) for x in hinge_lab]
            points[f"TOE{sfx}"] = (f"foot{sfx}", _local(R_ft, ajc, toe))
    model_meta_check = _standing_check(standing)
    _check_distinct(segments, static.source)
    model = Model(
        segments=tuple(segments),
        points=points,
        meta={
            "static_trial": static.source,
            "marker_map": markermap.name,
            "sides": list(sides),
            "inter_asis_width_m": width,
            "hip_joint_centre": hip.label(),
            "hip_joint_centres_m": {side: [float(x) for x in c] for side, c in hjcs.items()},
            "knee_axis": "functional (SARA)" if knee_axes else "epicondyles",
            "ankle_axis": "functional (SARA)" if ankle_axes else "malleoli",
            "static_frames": frames,
        },
    )
    if rejected:
        model.meta["static_outlier_frames"] = rejected
    model.meta["static_check"] = model_meta_check
    return model


def _labels(markermap: MarkerMap, sides: tuple[str, ...], feet: str | None) -> set[str]:
    """Every marker the static must hold: the pelvis's, and each side's segments' (the feet's with ``feet``)."""
    labels: set[str] = set(markermap.pelvis.cluster) | set(markermap.pelvis.landmarks.values())
    for side in sides:
        for kind, seg in markermap.sides[side].items():
            if kind == "foot" and feet is None:
                continue
            labels |= set(seg.cluster) | set(seg.landmarks.values())
    return labels


def _check_side(
    static: MarkerTrial,
    markermap: MarkerMap,
    side: str,
    pos: dict[str, Array],
    lateral: Array,
    mid_asis: Array,
    centres: tuple[Array, Array, Array],
    landmarks: tuple[Array, Array, Array, Array],
) -> None:
    """Refuse, in one line, a side whose clusters sit on the other side of the pelvis, whose lateral and medial
    landmarks are swapped, or a cluster marker far from its bone line (``lateral``: the pelvis's axis towards
    ``side``; ``centres``: hip, knee and ankle; ``landmarks``: the epicondyles' and malleoli's lateral, medial)."""
    sfx, sign = SIDE_SUFFIX[side], SIDE_SIGN[side]
    thigh, shank = markermap.sides[side]["thigh"], markermap.sides[side]["shank"]
    hjc, kjc, ajc = centres
    e_lat, e_med, m_lat, m_med = landmarks
    for seg_name, seg in (("thigh", thigh), ("shank", shank)):
        centroid = np.mean([pos[m] for m in seg.cluster], axis=0)
        if float(np.dot(centroid - mid_asis, lateral)) <= 0:
            raise InputError(
                markermap.source,
                f"{side}.{seg_name}",
                f"its cluster sits on the {'left' if sign > 0 else 'right'} of the pelvis in the static trial: are the right and left segments swapped in the map?",
            )
    for where, a_lat, a_med, key in (
        ("thigh", e_lat, e_med, "epicondyle_med"),
        ("shank", m_lat, m_med, "malleolus_med"),
    ):
        seg = thigh if where == "thigh" else shank
        if key in seg.landmarks and float(np.dot(a_lat - a_med, lateral)) <= 0:
            lat_key = key.replace("_med", "_lat")
            raise InputError(
                markermap.source,
                f"{side}.{where}.landmarks",
                f"{seg.landmarks[lat_key]} ({lat_key}) is medial of {seg.landmarks[key]} ({key}) in the static trial: are the lateral and medial markers swapped?",
            )
    for seg_name, seg, top, bottom in (("thigh", thigh, hjc, kjc), ("shank", shank, kjc, ajc)):
        for m in seg.cluster:
            d = _distance_to_segment(pos[m], top, bottom)
            if d > MARKER_TO_BONE_MAX_M:
                raise InputError(
                    static.source,
                    f"marker {m}",
                    f"sits {d:.2f} m from the {seg_name}{sfx}'s bone line in the static trial; a cluster marker lies within {MARKER_TO_BONE_MAX_M:g} m of its segment",
                )


def _check_distinct(segments: list[Segment], source: str) -> None:
    """Refuse a segment two of whose markers coincide (< 1 mm apart) in the static pose."""
    for built in segments:
        for a in range(len(built.markers)):
            for b in range(a + 1, len(built.markers)):
                if np.linalg.norm(built.marker_local[a] - built.marker_local[b]) < 1e-3:
                    raise InputError(
                        source,
                        f"markers {built.markers[a]} and {built.markers[b]}",
                        f"coincide (< 1 mm apart) in the static trial; segment {built.name} needs distinct markers",
                    )


def _sensed(axis: Array, like: Array) -> Array:
    """The unit ``axis`` pointing the way ``like`` does (a functional axis has no sense of its own)."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    return a * (np.sign(float(np.dot(a, like))) or 1.0)


def _triple(v: Array) -> tuple[float, float, float]:
    """A 3-vector as three Python floats (a joint's axis, as the model stores it)."""
    return (float(v[0]), float(v[1]), float(v[2]))


def _matrix(R: Array) -> tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]:
    """A 3 x 3 matrix as rows of Python floats (a hinge's offset, as the model stores it)."""
    return (_triple(R[0]), _triple(R[1]), _triple(R[2]))


def _static_frame(R: Array, origin: Array, axis: Array | None = None) -> dict[str, list]:
    """A segment's frame in the static trial as JSON lists: rotation (3, 3), origin (m) and the landmark axis that set it."""
    out: dict[str, list] = {"R": [[float(x) for x in row] for row in R], "origin_m": [float(x) for x in origin]}
    if axis is not None:
        out["axis"] = [float(x) for x in axis]
    return out


@dataclass(frozen=True)
class StaticFrame:
    """A segment's anatomical frame in the static trial: rotation (3, 3), origin (m), and the landmark axis that set it (None for the pelvis)."""

    R: Array
    origin_m: Array
    axis: Array | None


def static_frames(model: Model) -> dict[str, StaticFrame]:
    """Every segment's :class:`StaticFrame`, from ``model.meta["static_frames"]`` (which :func:`calibrate` writes)."""
    frames = model.meta.get("static_frames")
    if frames is None or set(frames) != set(model.names):
        raise ValueError(
            "the model has no static frames for every segment (written by an older bonepose?): calibrate again"
        )
    return {
        k: StaticFrame(
            np.array(v["R"], dtype=float),
            np.array(v["origin_m"], dtype=float),
            np.array(v["axis"], dtype=float) if "axis" in v else None,
        )
        for k, v in frames.items()
    }


def recalibrate(model: Model, centres_m: dict[str, Array]) -> Model:
    """The model calibrated again from its static trial with some joint centres moved.

    ``centres_m`` maps a centre label (``HJC_r``, ``KJC_l``, ``AJC_r`` ...)
    to its new position (3,) in the lab at the static pose (m). Every
    segment frame is rebuilt as :func:`calibrate` builds it, from the moved
    centres and the static's own landmark axes (kept in
    ``model.meta["static_frames"]``): the thigh's Y from the KJC to the HJC,
    the shank's from the AJC to the KJC, the foot's Z from the shank's. The
    cluster markers, the joint centres and the named points are then
    expressed in the new frames, so the markers' static positions are those
    the model was calibrated on. The hip centres in the pelvis frame
    (``meta["hip_joint_centres_m"]``) and the static-pose check follow.
    With no centre moved it returns the same model (to rounding).
    """
    static = static_frames(model)
    frames = model.meta["static_frames"]
    R0 = {k: f.R for k, f in static.items()}
    o0 = {k: f.origin_m for k, f in static.items()}
    axis = {k: f.axis for k, f in static.items() if f.axis is not None}
    known = {j.centre_label for j in model.joint_list()} | {k for k in model.points if k.startswith("AJC")}
    unknown = set(centres_m) - known
    if unknown:
        raise ValueError(f"unknown centres {sorted(unknown)}; the model's are {sorted(known)}")

    def static_point(name: str) -> Array:
        seg, xyz = model.points[name]
        return R0[seg] @ np.asarray(xyz, dtype=float) + o0[seg]

    def centre(label: str, default: Array) -> Array:
        return np.asarray(centres_m[label], dtype=float) if label in centres_m else default

    source = str(model.meta.get("static_trial", "model"))
    R1, o1 = {"pelvis": R0["pelvis"]}, {"pelvis": o0["pelvis"]}
    for side in model.meta.get("sides", []):
        sfx = SIDE_SUFFIX[side]
        th, sh, ft = f"thigh{sfx}", f"shank{sfx}", f"foot{sfx}"
        hjc = centre(f"HJC{sfx}", o0[th])
        kjc = centre(f"KJC{sfx}", o0[sh])
        ajc = centre(f"AJC{sfx}", static_point(f"AJC{sfx}"))
        R1[th], o1[th] = _frame(source, f"{th} landmarks", hjc - kjc, axis[th], "yz"), hjc
        R1[sh], o1[sh] = _frame(source, f"{sh} landmarks", kjc - ajc, axis[sh], "yz"), kjc
        if ft in R0:
            R1[ft], o1[ft] = _frame(source, f"{ft} landmarks", axis[ft], R1[sh][:, 2], "xz"), ajc
    segments = []
    for s in model.segments:
        x0 = s.marker_local @ R0[s.name].T + o0[s.name]
        jc = np.zeros(3) if s.parent is None else _local(R1[s.parent], o1[s.parent], o1[s.name])
        joint = s.joint
        if isinstance(joint, HingeJoint) and s.parent is not None:
            # a functional hinge turns about its axis in the lab at the static pose; the default one about the parent's Z
            hinge = frames[s.name].get("hinge_axis")
            axis_local = joint.axis if hinge is None else _triple(R1[s.parent].T @ np.asarray(hinge, dtype=float))
            joint = HingeJoint(axis=axis_local, offset=_matrix(R1[s.parent].T @ R1[s.name]))
        segments.append(
            Segment(
                s.name, s.parent, joint, s.joint_name, jc, s.markers, _local(R1[s.name], o1[s.name], x0), s.side, s.kind
            )
        )
    points = {}
    for name, (seg, _xyz) in model.points.items():
        points[name] = (seg, _local(R1[seg], o1[seg], centre(name, static_point(name))))
    meta = dict(model.meta)
    meta["static_frames"] = {k: {**frames[k], **_static_frame(R1[k], o1[k], axis.get(k))} for k in model.names}
    meta["hip_joint_centres_m"] = {
        side: [float(x) for x in _local(R1["pelvis"], o1["pelvis"], o1[f"thigh{SIDE_SUFFIX[side]}"])]
        for side in meta.get("sides", [])
    }
    meta["static_check"] = _standing_check(
        {
            side: (R1["pelvis"], R1[f"thigh{SIDE_SUFFIX[side]}"], R1[f"shank{SIDE_SUFFIX[side]}"])
            for side in meta.get("sides", [])
        }
    )
    return Model(segments=tuple(segments), points=points, meta=meta)


def _distance_to_segment(x: Array, a: Array, b: Array) -> float:
    ab = b - a
    t = float(np.clip(np.dot(x - a, ab) / max(float(np.dot(ab, ab)), 1e-300), 0.0, 1.0))
    return float(np.linalg.norm(x - (a + t * ab)))


def _standing_check(standing: dict[str, tuple[Array, Array, Array]]) -> dict:
    """The static pose's own hip and knee angles per side (deg), and a warning where they leave the standing ranges."""

    out: dict = {"angles_deg": {}, "warnings": {}}
    for side, (R_pel, R_th, R_sh) in standing.items():
        hip = np.degrees(grood_suntay(R_pel[None], R_th[None], joint="hip", side=side)[0])
        knee = np.degrees(grood_suntay(R_th[None], R_sh[None], joint="knee", side=side)[0])
        out["angles_deg"][side] = {
            "hip_flexion": float(hip[0]),
            "hip_adduction": float(hip[1]),
            "hip_rotation": float(hip[2]),
            "knee_flexion": float(knee[0]),
            "knee_adduction": float(knee[1]),
            "knee_rotation": float(knee[2]),
        }
        msgs = []
        for joint, flex in (("knee", knee[0]), ("hip", hip[0])):
            lo, hi = STANDING_RANGE_DEG[joint]
            if not lo <= flex <= hi:
                msgs.append(
                    f"{joint} flexion reads {flex:.1f} deg, outside the standing range {lo:g} to {hi:g} deg: a joint centre or "
                    "a landmark is likely off (check the map's ASIS/PSIS and epicondyle labels, the knee width, --vertical, "
                    "or try another --hip-centre)"
                )
        if msgs:
            out["warnings"][side] = "; ".join(msgs)
    return out
