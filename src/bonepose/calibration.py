"""Subject calibration from a static trial.

Anatomical frames from palpated landmarks, in the manner of Cappozzo et al.
(1995), oriented as ISB recommends (Wu et al. 2002): X anterior, Y superior,
Z to the right, on both sides.

- **Pelvis:** origin at mid-ASIS; Z along LASIS→RASIS; X the component of
  (mid-PSIS or sacrum → mid-ASIS) orthogonal to Z; Y = Z × X.
- **Hip joint centre** (Bell et al. 1990): (−0.19, −0.30, ±0.36) × the
  inter-ASIS width from mid-ASIS in the pelvis frame (+ right, − left).
- **Thigh:** origin at the HJC; Y from the knee joint centre (mid-epicondyles)
  to the HJC; Z the component of the epicondylar axis, pointing right,
  orthogonal to Y; X = Y × Z.
- **Shank:** origin at the KJC; Y from the ankle joint centre (mid-malleoli)
  to the KJC; Z from the malleoli like the thigh's; X = Y × Z.

Each cluster marker is then expressed in its segment's frame (the paper's
P*), and each joint centre in its parent's frame.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .exceptions import InputError
from .io.markermap import MarkerMap
from .io.trial import MarkerTrial
from .model import JOINT_KINDS, SIDE_SIGN, SIDE_SUFFIX, BallJoint, FreeJoint, HingeJoint, Model, Segment
from .so3 import frame_from_axes

Array = NDArray[np.float64]

__all__ = ["calibrate", "static_positions", "BELL_HJC"]

#: Bell et al. (1990) hip joint centre, as a fraction of the inter-ASIS width,
#: in the pelvis frame (X anterior, Y superior, Z right) for the right hip.
BELL_HJC = np.array([-0.19, -0.30, 0.36])



def static_positions(static: MarkerTrial, labels: list[str]) -> dict[str, Array]:
    """Mean position (3,) in m of each label over the static trial's frames."""
    xyz = static.select(labels, what="static-trial marker")
    out = {}
    for k, lab in enumerate(labels):
        col = xyz[:, k]
        ok = np.all(np.isfinite(col), axis=-1)
        if not ok.any():
            raise InputError(static.source, f"marker {lab}", "missing in every frame of the static trial")
        out[lab] = col[ok].mean(axis=0)
    return out


def _local(R: Array, o: Array, x: Array) -> Array:
    return (x - o) @ R


def calibrate(static: MarkerTrial, markermap: MarkerMap, sides: tuple[str, ...] = ("right",), *, feet: str | None = None) -> Model:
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

    Returns
    -------
    Model
        Root ``pelvis`` (free), then per side ``thigh_x`` on a ball hip and
        ``shank_x`` on a ball knee; points ``AJC_x`` on each shank.
    """
    for side in sides:
        if side not in markermap.sides:
            raise InputError(markermap.source, side, f"side {side!r} is not in the marker map")
    labels: set[str] = set(markermap.pelvis.cluster) | set(markermap.pelvis.landmarks.values())
    if feet not in (None, "ball", "hinge"):
        raise InputError(markermap.source, "feet", f"expected None, 'ball' or 'hinge', got {feet!r}")
    for side in sides:
        for kind, seg in markermap.sides[side].items():
            if kind == "foot" and feet is None:
                continue
            labels |= set(seg.cluster) | set(seg.landmarks.values())
    pos = static_positions(static, sorted(labels))

    def lm(seg_landmarks: dict[str, str], key: str) -> Array:
        return pos[seg_landmarks[key]]

    pl = markermap.pelvis.landmarks
    asis_r, asis_l = lm(pl, "asis_r"), lm(pl, "asis_l")
    back = lm(pl, "sacrum") if "sacrum" in pl else 0.5 * (lm(pl, "psis_r") + lm(pl, "psis_l"))
    mid_asis = 0.5 * (asis_r + asis_l)
    width = float(np.linalg.norm(asis_r - asis_l))
    if width < 1e-3:
        raise InputError(static.source, "pelvis landmarks", "the two ASIS markers coincide")
    R_pel = frame_from_axes(asis_r - asis_l, mid_asis - back, "zx")
    if not np.all(np.isfinite(R_pel)):
        raise InputError(static.source, "pelvis landmarks", "the ASIS and sacrum markers are collinear")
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
    for side in sides:
        sfx, sign = SIDE_SUFFIX[side], SIDE_SIGN[side]
        thigh, shank = markermap.sides[side]["thigh"], markermap.sides[side]["shank"]
        hjc_local = BELL_HJC * np.array([1.0, 1.0, sign]) * width
        hjc = R_pel @ hjc_local + mid_asis
        # a marker set without medial landmarks gives the joint width instead:
        # the medial point is a width plus a marker diameter medial of the
        # lateral marker (so the centre is width/2 + radius in), along the
        # pelvis's medio-lateral axis
        medial = -sign * R_pel[:, 2]

        def med(seg, lat_key: str, med_key: str, medial: Array = medial) -> Array:
            if med_key in seg.landmarks:
                return lm(seg.landmarks, med_key)
            return lm(seg.landmarks, lat_key) + (seg.width_m + markermap.marker_diameter_m) * medial

        e_lat, e_med = lm(thigh.landmarks, "epicondyle_lat"), med(thigh, "epicondyle_lat", "epicondyle_med")
        m_lat, m_med = lm(shank.landmarks, "malleolus_lat"), med(shank, "malleolus_lat", "malleolus_med")
        kjc = 0.5 * (e_lat + e_med)
        ajc = 0.5 * (m_lat + m_med)
        R_th = frame_from_axes(hjc - kjc, sign * (e_lat - e_med), "yz")
        R_sh = frame_from_axes(kjc - ajc, sign * (m_lat - m_med), "yz")
        for name, R in ((f"thigh{sfx}", R_th), (f"shank{sfx}", R_sh)):
            if not np.all(np.isfinite(R)):
                raise InputError(static.source, f"{name} landmarks", "the landmarks do not define a frame (coincident or collinear)")
        def child(kind: str, parent: str, joint, centre_in_parent: Array, cluster, R: Array, origin: Array, sfx: str = sfx, side: str = side) -> Segment:
            local = np.array([_local(R, origin, pos[m]) for m in cluster])
            return Segment(f"{kind}{sfx}", parent, joint, f"{JOINT_KINDS[kind]}{sfx}", centre_in_parent, cluster, local, side, kind)

        segments.append(child("thigh", "pelvis", BallJoint(), hjc_local, thigh.cluster, R_th, hjc))
        segments.append(child("shank", f"thigh{sfx}", BallJoint(), _local(R_th, hjc, kjc), shank.cluster, R_sh, kjc))
        points[f"AJC{sfx}"] = (f"shank{sfx}", _local(R_sh, kjc, ajc))
        foot = markermap.sides[side].get("foot")
        if feet is not None and foot is not None:
            heel, toe = lm(foot.landmarks, "heel"), lm(foot.landmarks, "toe")
            R_ft = frame_from_axes(toe - heel, R_sh[:, 2], "xz")
            if not np.all(np.isfinite(R_ft)):
                raise InputError(static.source, f"foot{sfx} landmarks", "the heel and toe coincide")
            rel0 = R_sh.T @ R_ft
            joint = BallJoint() if feet == "ball" else HingeJoint(axis=(0.0, 0.0, 1.0), offset=tuple(tuple(float(x) for x in r) for r in rel0))
            segments.append(child("foot", f"shank{sfx}", joint, _local(R_sh, kjc, ajc), foot.cluster, R_ft, ajc))
            points[f"TOE{sfx}"] = (f"foot{sfx}", _local(R_ft, ajc, toe))
    for seg in segments:
        for a in range(len(seg.markers)):
            for b in range(a + 1, len(seg.markers)):
                if np.linalg.norm(seg.marker_local[a] - seg.marker_local[b]) < 1e-3:
                    raise InputError(static.source, f"markers {seg.markers[a]} and {seg.markers[b]}", f"coincide (< 1 mm apart) in the static trial; segment {seg.name} needs distinct markers")
    return Model(
        segments=tuple(segments),
        points=points,
        meta={
            "static_trial": static.source,
            "marker_map": markermap.name,
            "sides": list(sides),
            "inter_asis_width_m": width,
            "hip_joint_centre": "Bell et al. 1990",
        },
    )
