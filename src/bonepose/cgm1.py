"""The Conventional Gait Model (CGM1, Vicon's Plug-in Gait lower body), frame by frame.

Written from the published model: Davis et al. (1991), Hum Mov Sci
10:575–587; Kadaba et al. (1989, 1990), J Orthop Res 7:849–860 and
8:383–392; and Vicon's Plug-in Gait reference guide. Every segment is
defined from its markers and the joint centre above it, frame by frame, with
no joint constraint beyond those definitions (Plug-in Gait's own "direct"
pose estimation). Plug-in Gait's frames are X anterior, Y to the left (on
both sides), Z proximal. Positions are in m in bonepose's lab (Y up); the
subject's measurements are read in mm from the ``.vsk`` and kept in m.

- **Pelvis**: origin mid-ASIS; Y from RASI to LASI; X the component of
  (mid-PSIS, or SACR, → mid-ASIS) orthogonal to Y; Z = X × Y.
- **Hip joint centre** (Davis et al. 1991), in the pelvis frame, with
  ``C = 0.115 L̄ − 15.3`` mm (L̄ the mean leg length), θ = 0.5 rad,
  β = 0.314 rad, r the marker radius and ``d`` the side's ASIS–trochanter
  distance (``0.1288 L − 48.56`` mm when the subject file has none)::

      x = C cos θ sin β − (d + r) cos β
      y = ±(aa − C sin θ)          (aa = half the inter-ASIS distance; + left)
      z = −C cos θ cos β − (d + r) sin β

- **The chord function** places a joint centre J from the centre above it
  (P), a wand marker (W) and the lateral marker (M): J lies in the plane of
  the three, at the joint's half width plus the marker radius from M, with
  the angle P–J–M a right angle, on the side of the line P–M away from the
  wand. It gives the knee centre (HJC, THI, KNE, knee width) and the ankle
  centre (KJC, TIB, ANK, ankle width).
- **Femur**: origin KJC; Z from KJC to HJC; Y, to the left, the component
  of the knee's axis (KNE to KJC on the right, KJC to KNE on the left)
  orthogonal to Z; X = Y × Z.
- **Tibia** (torsioned): origin AJC; Z from AJC to KJC; Y likewise from the
  ankle's axis (ANK and AJC). The **untorsioned tibia**, whose Y is parallel
  to the knee's axis, is the tibia turned about Z by the subject's tibial
  torsion (+ external; ``Rz(+τ)`` on the right, ``Rz(−τ)`` on the left):
  the knee angles use it, the ankle angles the torsioned one.
- **Foot**: the uncorrected foot has its origin at the AJC, Z from the toe
  marker to the AJC and Y the torsioned tibia's made orthogonal to it. The
  static trial's foot, Z from TOE to HEE, gives per frame the rotation from
  the one to the other as ``Ry(−p)·Rx(±q)`` (``+`` right). Its means over
  the static's frames, the static plantarflexion ``p`` and rotation offset
  ``q``, turn every dynamic foot the same way.
- **Angles**: YXZ Cardan angles (``R = Ry(a) Rx(b) Rz(c)``) of each distal
  frame relative to the proximal, in degrees, with Plug-in Gait's signs per
  side. For the pelvis and the feet the proximal frame is the progression
  frame (:func:`progression_frame`).

  ============================  =========================  ==========================
  output (``R``/``L`` + name)   from                       components
  ============================  =========================  ==========================
  ``PelvisAngles``              progression → pelvis       a, ∓b, ±c
  ``HipAngles``                 pelvis → femur             −a, ±b, ±c
  ``KneeAngles``                femur → untorsioned tibia  a, ±b, ±c
  ``AnkleAngles``               tibia → foot               −a − 90°, ±c, ±b
  ``FootProgressAngles``        progression → foot         a, ∓c, ±b
  ============================  =========================  ==========================

  The upper sign is the right side's. Positive: pelvic anterior tilt, up
  (obliquity) and internal rotation; hip and knee flexion, adduction and
  internal rotation; ankle dorsiflexion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from .exceptions import InputError
from .io.markermap import MarkerMap
from .io.trial import MarkerTrial
from .so3 import exp_so3, frame_from_axes, normalize

Array = NDArray[np.float64]

__all__ = [
    "Subject",
    "CGM1Markers",
    "CGM1Calibration",
    "CGM1Segments",
    "davis_hjc",
    "chord",
    "calibrate_cgm1",
    "cgm1_segments",
    "progression_frame",
    "cgm1_angles",
    "foot_frames",
    "untorsioned",
    "ANGLE_NAMES",
    "SIDES",
    "MIN_TRAVEL_M",
    "LAB_UP",
]

SIDES = ("right", "left")
_P = {"right": "R", "left": "L"}
#: The angle outputs per side, as Plug-in Gait names them (``R``/``L`` + name).
ANGLE_NAMES = ("PelvisAngles", "HipAngles", "KneeAngles", "AnkleAngles", "FootProgressAngles")
#: Davis et al. (1991)'s angles (rad).
_THETA, _BETA = 0.5, 0.314


@dataclass(frozen=True)
class Subject:
    """A subject's measurements for CGM1 (m, rad), per side where they differ.

    ``asis_trochanter_m`` and ``inter_asis_m`` may be None: the first then
    comes from the leg length by Davis's regression (``0.1288 L − 48.56``
    mm), the second is measured in the static trial.
    """

    leg_length_m: dict[str, float]
    knee_width_m: dict[str, float]
    ankle_width_m: dict[str, float]
    asis_trochanter_m: dict[str, float | None] = field(default_factory=lambda: {"right": None, "left": None})
    inter_asis_m: float | None = None
    tibial_torsion_rad: dict[str, float] = field(default_factory=lambda: {"right": 0.0, "left": 0.0})
    marker_diameter_m: float = 0.014

    def asis_trochanter(self, side: str) -> float:
        d = self.asis_trochanter_m.get(side)
        return float(d) if d is not None else 1e-3 * (0.1288 * 1e3 * self.leg_length_m[side] - 48.56)

    @classmethod
    def from_vsk(cls, path: str | Path, marker_diameter_m: float = 0.014) -> Subject:
        """The measurements of a Plug-in Gait ``.vsk``; a missing or implausible required one is an InputError naming it."""
        from .io.vsk import read_vsk

        p = read_vsk(path)

        def mm(name: str, lo: float, hi: float, required: bool = True) -> float | None:
            if name not in p:
                if required:
                    raise InputError(path, name, "missing: CGM1 needs the leg lengths and the knee and ankle widths (mm)")
                return None
            v = p[name]
            if not math.isfinite(v) or not lo <= v <= hi:
                hint = " (in metres? Vicon writes mm)" if 0 < v < 1 else ""
                raise InputError(path, name, f"is {v:g}; expected {lo:g} to {hi:g} mm{hint}")
            return v / 1000.0

        def opt_mm(name: str, lo: float, hi: float) -> float | None:
            v = p.get(name)
            return None if v is None or v == 0 else mm(name, lo, hi)

        def side(name: str, lo: float, hi: float) -> dict[str, float]:
            return {s: mm(f"{'Right' if s == 'right' else 'Left'}{name}", lo, hi) for s in SIDES}  # type: ignore[misc]

        torsion = {s: math.radians(p.get(f"{'Right' if s == 'right' else 'Left'}TibialTorsion", 0.0)) for s in SIDES}
        return cls(
            leg_length_m=side("LegLength", 300.0, 1500.0),
            knee_width_m=side("KneeWidth", 20.0, 300.0),
            ankle_width_m=side("AnkleWidth", 20.0, 300.0),
            asis_trochanter_m={s: opt_mm(f"{'Right' if s == 'right' else 'Left'}AsisTrocanterDistance", 1.0, 300.0) for s in SIDES},
            inter_asis_m=opt_mm("InterAsisDistance", 120.0, 400.0),
            tibial_torsion_rad=torsion,
            marker_diameter_m=marker_diameter_m,
        )


@dataclass(frozen=True)
class CGM1Markers:
    """The marker labels CGM1 reads, from a Plug-in Gait marker map: the pelvis's, and per side THI, KNE, TIB, ANK, HEE, TOE."""

    rasi: str
    lasi: str
    back: tuple[str, ...]
    side: dict[str, dict[str, str]]

    @classmethod
    def from_markermap(cls, mmap: MarkerMap) -> CGM1Markers:
        pl = mmap.pelvis.landmarks
        back = (pl["sacrum"],) if "sacrum" in pl else (pl["psis_r"], pl["psis_l"])
        sides = {}
        for s in SIDES:
            if s not in mmap.sides or "foot" not in mmap.sides[s]:
                raise InputError(mmap.source, s, "CGM1 needs the thigh, shank and foot of both sides (THI, KNE, TIB, ANK, HEE, TOE)")
            th, sh, ft = (mmap.sides[s][k] for k in ("thigh", "shank", "foot"))
            kne, ank = th.landmarks["epicondyle_lat"], sh.landmarks["malleolus_lat"]
            thi = [m for m in th.cluster if m != kne]
            tib = [m for m in sh.cluster if m != ank]
            if len(thi) != 1 or len(tib) != 1:
                raise InputError(mmap.source, f"{s}.thigh/shank", "CGM1 needs one wand marker (THI, TIB) beside the lateral knee and ankle markers in each cluster")
            sides[s] = {"THI": thi[0], "KNE": kne, "TIB": tib[0], "ANK": ank, "HEE": ft.landmarks["heel"], "TOE": ft.landmarks["toe"]}
        return cls(rasi=pl["asis_r"], lasi=pl["asis_l"], back=back, side=sides)

    def labels(self) -> list[str]:
        return [self.rasi, self.lasi, *self.back] + [m for s in SIDES for m in self.side[s].values()]

    def foot_labels(self) -> list[str]:
        """The heel and toe markers of both sides."""
        return [self.side[s][k] for s in SIDES for k in ("HEE", "TOE")]


def davis_hjc(subject: Subject, side: str, inter_asis_m: float) -> Array:
    """Davis et al. (1991)'s hip centre of ``side`` in the CGM1 pelvis frame (3,) m."""
    mean_ll_mm = 500.0 * (subject.leg_length_m["right"] + subject.leg_length_m["left"])
    c = 0.115 * mean_ll_mm - 15.3
    d = 1e3 * subject.asis_trochanter(side) + 500.0 * subject.marker_diameter_m
    aa = 500.0 * inter_asis_m
    sign = 1.0 if side == "left" else -1.0
    x = c * math.cos(_THETA) * math.sin(_BETA) - d * math.cos(_BETA)
    y = sign * (aa - c * math.sin(_THETA))
    z = -c * math.cos(_THETA) * math.cos(_BETA) - d * math.sin(_BETA)
    return 1e-3 * np.array([x, y, z])


def chord(proximal: Array, wand: Array, lateral: Array, offset_m: float) -> Array:
    """The chord function (see the module): the joint centre (N, 3) m from the centre above, a wand and the lateral marker."""
    u = normalize(proximal - lateral)
    dist = np.linalg.norm(proximal - lateral, axis=-1, keepdims=True)
    w = wand - lateral
    w = -normalize(w - np.sum(w * u, axis=-1, keepdims=True) * u)  # in the plane, away from the wand
    c = np.clip(offset_m / dist, -1.0, 1.0)
    return lateral + offset_m * (c * u + np.sqrt(1.0 - c * c) * w)


@dataclass
class CGM1Segments:
    """Every frame's CGM1 segments: rotations (N, 3, 3) with columns X, Y, Z, origins (N, 3) m, and the joint centres (N, 3) m.

    Names: ``pelvis``, and per side ``femur_r``, ``tibia_r`` (torsioned),
    ``tibia_untorsioned_r``, ``foot_r`` (with the static offsets) and the
    left's; centres ``HJC_r``, ``KJC_r``, ``AJC_r`` ...
    """

    R: dict[str, Array]
    origin: dict[str, Array]
    centres: dict[str, Array]


@dataclass(frozen=True)
class CGM1Calibration:
    """What the static trial gives CGM1: the hip centres in the pelvis frame (m), and per side the static foot offsets (rad)."""

    subject: Subject
    markers: CGM1Markers
    inter_asis_m: float
    hjc_pelvis_m: dict[str, Array]
    static_plantarflexion_rad: dict[str, float]
    static_rotation_rad: dict[str, float]


def _about(axis: int, angle: float) -> Array:
    """The rotation (3, 3) by ``angle`` (rad) about the frame's axis ``axis`` (0 X, 1 Y, 2 Z)."""
    w = np.zeros(3)
    w[axis] = angle
    return exp_so3(w)


def _yxz(R: Array) -> Array:
    """YXZ Cardan angles (N, 3) rad (a, b, c) of ``R = Ry(a) Rx(b) Rz(c)``."""
    b = np.arcsin(np.clip(-R[..., 1, 2], -1.0, 1.0))
    a = np.arctan2(R[..., 0, 2], R[..., 2, 2])
    c = np.arctan2(R[..., 1, 0], R[..., 1, 1])
    return np.stack([a, b, c], axis=-1)


def _positions(trial: MarkerTrial, markers: CGM1Markers, feet: bool = True) -> dict[str, Array]:
    labels = markers.labels() if feet else [m for m in markers.labels() if m not in markers.foot_labels()]
    xyz = trial.select(labels, what="CGM1 marker")
    return {lab: xyz[:, k] for k, lab in enumerate(labels)}


def untorsioned(tibia: Array, torsion_rad: float, side: str) -> Array:
    """The untorsioned tibia (N, 3, 3) of the torsioned one: turned about its Z by ``Rz(+τ)`` on the right, ``Rz(−τ)`` on the left."""
    return tibia @ _about(2, torsion_rad if side == "right" else -torsion_rad)


def foot_frames(ajc: Array, toe: Array, tibia: Array, side: str, offsets: tuple[float, float] | None) -> Array:
    """CGM1's foot (N, 3, 3) of ``side``: Z from the toe marker to the AJC, Y the tibia's made orthogonal to it, turned by the static offsets ``(p, q)`` (rad) when given."""
    foot = frame_from_axes(ajc - toe, tibia[..., 1], "zy")
    if offsets is not None:
        p, q = offsets
        foot = foot @ (_about(1, -p) @ _about(0, q if side == "right" else -q))
    return foot


def _segments(pos: dict[str, Array], markers: CGM1Markers, subject: Subject, hjc_pelvis: dict[str, Array], offsets: dict[str, tuple[float, float]] | None) -> CGM1Segments:
    rasi, lasi = pos[markers.rasi], pos[markers.lasi]
    mid = 0.5 * (rasi + lasi)
    back = np.mean([pos[m] for m in markers.back], axis=0)
    Rp = frame_from_axes(lasi - rasi, mid - back, "yx")
    R: dict[str, Array] = {"pelvis": Rp}
    origin: dict[str, Array] = {"pelvis": mid}
    centres: dict[str, Array] = {}
    r = 0.5 * subject.marker_diameter_m
    for side in SIDES:
        m, sfx, right = markers.side[side], "_r" if side == "right" else "_l", side == "right"
        hjc = np.einsum("nij,j->ni", Rp, hjc_pelvis[side]) + mid
        kjc = chord(hjc, pos[m["THI"]], pos[m["KNE"]], 0.5 * subject.knee_width_m[side] + r)
        ajc = chord(kjc, pos[m["TIB"]], pos[m["ANK"]], 0.5 * subject.ankle_width_m[side] + r)
        knee_axis = kjc - pos[m["KNE"]] if right else pos[m["KNE"]] - kjc  # to the left
        ankle_axis = ajc - pos[m["ANK"]] if right else pos[m["ANK"]] - ajc
        R[f"femur{sfx}"], origin[f"femur{sfx}"] = frame_from_axes(hjc - kjc, knee_axis, "zy"), kjc
        Rt = frame_from_axes(kjc - ajc, ankle_axis, "zy")
        R[f"tibia{sfx}"], origin[f"tibia{sfx}"] = Rt, ajc
        R[f"tibia_untorsioned{sfx}"], origin[f"tibia_untorsioned{sfx}"] = untorsioned(Rt, subject.tibial_torsion_rad[side], side), ajc
        if m["TOE"] in pos:
            R[f"foot{sfx}"] = foot_frames(ajc, pos[m["TOE"]], Rt, side, None if offsets is None else offsets[side])
        else:
            R[f"foot{sfx}"] = np.full_like(Rt, np.nan)
        origin[f"foot{sfx}"] = ajc
        centres[f"HJC{sfx}"], centres[f"KJC{sfx}"], centres[f"AJC{sfx}"] = hjc, kjc, ajc
    return CGM1Segments(R=R, origin=origin, centres=centres)


def calibrate_cgm1(static: MarkerTrial, markermap: MarkerMap, subject: Subject) -> CGM1Calibration:
    """CGM1's static calibration: Davis's hip centres, and the static plantarflexion and rotation offsets of each foot.

    The inter-ASIS distance is the subject's, or the static's mean when the
    subject file has none. The offsets are the means over the static's
    frames of the rotation from the uncorrected foot (AJC–TOE) to the static
    foot (HEE–TOE), ``Ry(−p)·Rx(±q)``.
    """
    markers = CGM1Markers.from_markermap(markermap)
    pos = _positions(static, markers)
    if subject.inter_asis_m is not None:
        iad = subject.inter_asis_m
    else:
        d = np.linalg.norm(pos[markers.lasi] - pos[markers.rasi], axis=-1)
        iad = float(np.nanmean(d))
        if not np.isfinite(iad):
            raise InputError(static.source, "ASIS markers", "missing in every frame of the static trial")
    hjc = {s: davis_hjc(subject, s, iad) for s in SIDES}
    segs = _segments(pos, markers, subject, hjc, None)
    pf, ro = {}, {}
    for side in SIDES:
        m, sfx = markers.side[side], "_r" if side == "right" else "_l"
        unc = segs.R[f"foot{sfx}"]
        flat = frame_from_axes(pos[m["HEE"]] - pos[m["TOE"]], segs.R[f"tibia{sfx}"][..., 1], "zy")
        ang = _yxz(np.einsum("nji,njk->nik", unc, flat))
        ok = np.all(np.isfinite(ang), axis=1)
        if not ok.any():
            raise InputError(static.source, f"{side} foot", "no static frame has the heel, toe and shank markers")
        pf[side] = float(-np.mean(ang[ok, 0]))
        ro[side] = float((1.0 if side == "right" else -1.0) * np.mean(ang[ok, 1]))
    return CGM1Calibration(subject=subject, markers=markers, inter_asis_m=iad, hjc_pelvis_m=hjc, static_plantarflexion_rad=pf, static_rotation_rad=ro)


def cgm1_segments(trial: MarkerTrial, cal: CGM1Calibration, *, feet: bool = True) -> CGM1Segments:
    """Every frame's CGM1 segments of a movement trial (NaN where a marker is missing); without ``feet`` the heel and
    toe markers are not read and the feet are NaN."""
    pos = _positions(trial, cal.markers, feet)
    offsets = {s: (cal.static_plantarflexion_rad[s], cal.static_rotation_rad[s]) for s in SIDES}
    return _segments(pos, cal.markers, cal.subject, cal.hjc_pelvis_m, offsets)


#: The least horizontal travel of the pelvis (m) from which the direction of progression is taken; below it, the pelvis's facing.
MIN_TRAVEL_M = 0.5


#: bonepose's lab vertical (Y up).
LAB_UP = (0.0, 1.0, 0.0)


def progression_frame(segs: CGM1Segments, up: tuple[float, float, float] = LAB_UP) -> Array:
    """The progression frame (3, 3), columns forward, left, up: forward the horizontal lab axis (±) nearest the
    pelvis's travel from its first to its last frame, or, when it travels less than :data:`MIN_TRAVEL_M`, nearest the
    direction the pelvis faces on average."""
    upv = np.asarray(up, dtype=float)
    o = segs.origin["pelvis"]
    ok = np.flatnonzero(np.all(np.isfinite(o), axis=1))
    if ok.size == 0:
        raise ValueError("no frame has the pelvis")
    travel = o[ok[-1]] - o[ok[0]]
    travel = travel - np.dot(travel, upv) * upv
    if np.linalg.norm(travel) < MIN_TRAVEL_M:
        travel = np.nanmean(segs.R["pelvis"][ok, :, 0], axis=0)
        travel = travel - np.dot(travel, upv) * upv
    axes = [a for a in np.eye(3) if abs(float(np.dot(a, upv))) < 0.5]
    best = max(((abs(float(np.dot(a, travel))), a * np.sign(float(np.dot(a, travel)))) for a in axes), key=lambda t: t[0])[1]
    return np.stack([best, np.cross(upv, best), upv], axis=-1)


def cgm1_angles(segs: CGM1Segments, progression: Array) -> dict[str, Array]:
    """Plug-in Gait's angle outputs (N, 3) deg by their names (``RHipAngles`` ...); see the module for the signs."""

    def rel(a: Array, b: Array) -> Array:
        return _yxz(np.einsum("...ji,...jk->...ik", a, b))

    out = {}
    P = np.broadcast_to(progression, segs.R["pelvis"].shape)
    for side in SIDES:
        s, sfx, p = (1.0 if side == "right" else -1.0), ("_r" if side == "right" else "_l"), _P[side]
        a = np.degrees(rel(P, segs.R["pelvis"]))
        out[f"{p}PelvisAngles"] = np.stack([a[:, 0], -s * a[:, 1], s * a[:, 2]], axis=1)
        a = np.degrees(rel(segs.R["pelvis"], segs.R[f"femur{sfx}"]))
        out[f"{p}HipAngles"] = np.stack([-a[:, 0], s * a[:, 1], s * a[:, 2]], axis=1)
        a = np.degrees(rel(segs.R[f"femur{sfx}"], segs.R[f"tibia_untorsioned{sfx}"]))
        out[f"{p}KneeAngles"] = np.stack([a[:, 0], s * a[:, 1], s * a[:, 2]], axis=1)
        a = np.degrees(rel(segs.R[f"tibia{sfx}"], segs.R[f"foot{sfx}"]))
        out[f"{p}AnkleAngles"] = np.stack([-a[:, 0] - 90.0, s * a[:, 2], s * a[:, 1]], axis=1)
        a = np.degrees(rel(P, segs.R[f"foot{sfx}"]))
        out[f"{p}FootProgressAngles"] = np.stack([a[:, 0], -s * a[:, 2], s * a[:, 1]], axis=1)
    return out
