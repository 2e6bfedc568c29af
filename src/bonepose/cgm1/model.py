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
- **The KAD variant** (a thigh whose map names ``kad_axis``, ``kad_1`` and
  ``kad_2``: the knee alignment device's KAX, KD1, KD2, in the static
  only). The device's three equal, mutually perpendicular arms put its
  markers on three corners of a cube; the fourth, its vertex
  (:func:`kad_vertex`), stands in for KNE in the static, and the line from
  KAX through it is the knee's flexion axis. The static's KJC is the chord
  function's with KAX as the wand, and its AJC the chord's with KAX turned
  by the tibial torsion about the ANK–KJC line (outward for an external
  torsion), so the ankle's axis is the knee's turned by the torsion. The
  thigh and shank **rotation offsets** are then the angles that turn the
  THI and TIB wands onto those planes (the mean over the static's frames,
  about the line from the lateral marker to the centre above, right-handed);
  every movement trial's chord functions turn their wands by them.
  Without a KAD both offsets are zero.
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

from bonepose.angles import cardan_yxz
from bonepose.exceptions import InputError
from bonepose.gait.progression import LAB_UP, MIN_TRAVEL_M, progression_direction
from bonepose.io.markermap import MarkerMap
from bonepose.io.trial import MarkerTrial
from bonepose.io.vsk import read_vsk
from bonepose.model import LEGS, SIDE_PREFIX, SIDE_SIGN, SIDE_SUFFIX
from bonepose.so3 import cross, exp_so3, frame_from_axes, normalize

Array = NDArray[np.float64]

__all__ = [
    "Subject",
    "MAX_TIBIAL_TORSION_DEG",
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
    "KAD_LANDMARKS",
    "KAD_TOLERANCE",
    "kad_vertex",
    "cgm1_static_segments",
    "cgm1_static_positions",
    "MIN_TRAVEL_M",
    "LAB_UP",
]

SIDES = LEGS
#: The angle outputs per side, as Plug-in Gait names them (``R``/``L`` + name).
ANGLE_NAMES = ("PelvisAngles", "HipAngles", "KneeAngles", "AnkleAngles", "FootProgressAngles")
#: The thigh landmarks that name the knee alignment device's markers (KAX, KD1, KD2), static only.
KAD_LANDMARKS = ("kad_axis", "kad_1", "kad_2")
#: The largest spread of the KAD's three marker distances, relative to their mean, for them to be its cube corner.
KAD_TOLERANCE = 0.1
#: Davis et al. (1991)'s angles (rad).
_THETA, _BETA = 0.5, 0.314


#: The largest tibial torsion (deg) taken as a measurement: the femoral and tibial torsions of adults and children
#: lie within ±60°; a larger value is a unit or an entry mistake.
MAX_TIBIAL_TORSION_DEG = 90.0


def _torsion_deg(p: dict[str, float], name: str, path: str | Path) -> float:
    """The ``.vsk``'s tibial torsion ``name`` (deg; 0 where absent), or an InputError for a value no leg has."""
    v = p.get(name, 0.0)
    if not (math.isfinite(v) and abs(v) <= MAX_TIBIAL_TORSION_DEG):
        raise InputError(path, name, f"is {v:g}; expected a torsion in degrees within ±{MAX_TIBIAL_TORSION_DEG:g}")
    return v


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

        p = read_vsk(path)

        def mm(name: str, lo: float, hi: float, required: bool = True) -> float | None:
            if name not in p:
                if required:
                    raise InputError(
                        path, name, "missing: CGM1 needs the leg lengths and the knee and ankle widths (mm)"
                    )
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

        torsion = {
            s: math.radians(_torsion_deg(p, f"{'Right' if s == 'right' else 'Left'}TibialTorsion", path)) for s in SIDES
        }
        return cls(
            leg_length_m=side("LegLength", 300.0, 1500.0),
            knee_width_m=side("KneeWidth", 20.0, 300.0),
            ankle_width_m=side("AnkleWidth", 20.0, 300.0),
            asis_trochanter_m={
                s: opt_mm(f"{'Right' if s == 'right' else 'Left'}AsisTrocanterDistance", 1.0, 300.0) for s in SIDES
            },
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
    #: per side, the knee alignment device's static markers (KAX, KD1, KD2), or None
    kad: dict[str, tuple[str, str, str] | None] = field(default_factory=lambda: {"right": None, "left": None})

    @classmethod
    def from_markermap(cls, mmap: MarkerMap) -> CGM1Markers:
        pl = mmap.pelvis.landmarks
        back = (pl["sacrum"],) if "sacrum" in pl else (pl["psis_r"], pl["psis_l"])
        sides = {}
        kad: dict[str, tuple[str, str, str] | None] = {}
        for s in SIDES:
            if s not in mmap.sides or "foot" not in mmap.sides[s]:
                raise InputError(
                    mmap.source, s, "CGM1 needs the thigh, shank and foot of both sides (THI, KNE, TIB, ANK, HEE, TOE)"
                )
            th, sh, ft = (mmap.sides[s][k] for k in ("thigh", "shank", "foot"))
            kne, ank = th.landmarks["epicondyle_lat"], sh.landmarks["malleolus_lat"]
            thi = [m for m in th.cluster if m != kne]
            tib = [m for m in sh.cluster if m != ank]
            if len(thi) != 1 or len(tib) != 1:
                raise InputError(
                    mmap.source,
                    f"{s}.thigh/shank",
                    "CGM1 needs one wand marker (THI, TIB) beside the lateral knee and ankle markers in each cluster",
                )
            sides[s] = {
                "THI": thi[0],
                "KNE": kne,
                "TIB": tib[0],
                "ANK": ank,
                "HEE": ft.landmarks["heel"],
                "TOE": ft.landmarks["toe"],
            }
            named = [k for k in KAD_LANDMARKS if k in th.landmarks]
            if named and len(named) < 3:
                missing = next(k for k in KAD_LANDMARKS if k not in th.landmarks)
                raise InputError(
                    mmap.source,
                    f"{s}.thigh.landmarks.{missing}",
                    f"the KAD needs all three of {', '.join(KAD_LANDMARKS)}",
                )
            kad[s] = (
                (th.landmarks[KAD_LANDMARKS[0]], th.landmarks[KAD_LANDMARKS[1]], th.landmarks[KAD_LANDMARKS[2]])
                if named
                else None
            )
        return cls(rasi=pl["asis_r"], lasi=pl["asis_l"], back=back, side=sides, kad=kad)

    def labels(self) -> list[str]:
        """The labels a movement trial needs."""
        return [self.rasi, self.lasi, *self.back] + [m for s in SIDES for m in self.side[s].values()]

    def static_labels(self) -> list[str]:
        """The labels a static trial needs: with a KAD, its three markers instead of that side's KNE."""
        kne = {self.side[s]["KNE"] for s in SIDES if self.kad[s] is not None}
        return [m for m in self.labels() if m not in kne] + [m for s in SIDES for m in (self.kad[s] or ())]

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


def chord(proximal: Array, wand: Array, lateral: Array, offset_m: float, rotation_rad: float = 0.0) -> Array:
    """The chord function (see the module): the joint centre (N, 3) m from the centre above, a wand and the lateral marker.

    ``rotation_rad`` first turns the wand about the line from the lateral
    marker to the centre above (right-handed), which turns the result about
    that line by the same angle: the thigh and shank rotation offsets of the
    KAD variant.
    """
    u = normalize(proximal - lateral)
    dist = np.linalg.norm(proximal - lateral, axis=-1, keepdims=True)
    w = wand - lateral
    if rotation_rad:
        c, s = math.cos(rotation_rad), math.sin(rotation_rad)
        w = w * c + cross(u, w) * s + u * np.sum(u * w, axis=-1, keepdims=True) * (1.0 - c)  # Rodrigues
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
    #: per side, the KAD variant's thigh and shank wand rotation offsets (rad; zero without a KAD)
    thigh_rotation_rad: dict[str, float] = field(default_factory=lambda: {"right": 0.0, "left": 0.0})
    shank_rotation_rad: dict[str, float] = field(default_factory=lambda: {"right": 0.0, "left": 0.0})

    @property
    def rotations(self) -> dict[str, tuple[float, float]]:
        return {s: (self.thigh_rotation_rad[s], self.shank_rotation_rad[s]) for s in SIDES}


def _about(axis: int, angle: float) -> Array:
    """The rotation (3, 3) by ``angle`` (rad) about the frame's axis ``axis`` (0 X, 1 Y, 2 Z)."""
    w = np.zeros(3)
    w[axis] = angle
    return exp_so3(w)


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


def _pelvis(pos: dict[str, Array], markers: CGM1Markers) -> tuple[Array, Array]:
    """The pelvis frames (N, 3, 3) and origins (N, 3) m."""
    rasi, lasi = pos[markers.rasi], pos[markers.lasi]
    mid = 0.5 * (rasi + lasi)
    back = np.mean([pos[m] for m in markers.back], axis=0)
    return frame_from_axes(lasi - rasi, mid - back, "yx"), mid


def _segments(
    pos: dict[str, Array],
    markers: CGM1Markers,
    subject: Subject,
    hjc_pelvis: dict[str, Array],
    offsets: dict[str, tuple[float, float]] | None,
    rotations: dict[str, tuple[float, float]] | None = None,
) -> CGM1Segments:
    """Every frame's segments from marker positions; ``rotations`` are each side's (thigh, shank) wand rotation offsets (rad)."""
    Rp, mid = _pelvis(pos, markers)
    R: dict[str, Array] = {"pelvis": Rp}
    origin: dict[str, Array] = {"pelvis": mid}
    centres: dict[str, Array] = {}
    r = 0.5 * subject.marker_diameter_m
    rot = rotations or {s: (0.0, 0.0) for s in SIDES}
    for side in SIDES:
        m, sfx, right = markers.side[side], SIDE_SUFFIX[side], side == "right"
        hjc = np.einsum("nij,j->ni", Rp, hjc_pelvis[side]) + mid
        kjc = chord(hjc, pos[m["THI"]], pos[m["KNE"]], 0.5 * subject.knee_width_m[side] + r, rot[side][0])
        ajc = chord(kjc, pos[m["TIB"]], pos[m["ANK"]], 0.5 * subject.ankle_width_m[side] + r, rot[side][1])
        knee_axis = kjc - pos[m["KNE"]] if right else pos[m["KNE"]] - kjc  # to the left
        ankle_axis = ajc - pos[m["ANK"]] if right else pos[m["ANK"]] - ajc
        R[f"femur{sfx}"], origin[f"femur{sfx}"] = frame_from_axes(hjc - kjc, knee_axis, "zy"), kjc
        Rt = frame_from_axes(kjc - ajc, ankle_axis, "zy")
        R[f"tibia{sfx}"], origin[f"tibia{sfx}"] = Rt, ajc
        R[f"tibia_untorsioned{sfx}"], origin[f"tibia_untorsioned{sfx}"] = (
            untorsioned(Rt, subject.tibial_torsion_rad[side], side),
            ajc,
        )
        if m["TOE"] in pos:
            R[f"foot{sfx}"] = foot_frames(ajc, pos[m["TOE"]], Rt, side, None if offsets is None else offsets[side])
        else:
            R[f"foot{sfx}"] = np.full_like(Rt, np.nan)
        origin[f"foot{sfx}"] = ajc
        centres[f"HJC{sfx}"], centres[f"KJC{sfx}"], centres[f"AJC{sfx}"] = hjc, kjc, ajc
    return CGM1Segments(R=R, origin=origin, centres=centres)


def kad_vertex(kax: Array, kd1: Array, kd2: Array, medial: Array) -> tuple[Array, Array]:
    """The KAD's vertex (N, 3) m and the knee's flexion axis (N, 3), unit, from the lateral marker KAX toward it.

    The device's three arms are equal and mutually perpendicular, so its
    markers are three corners of a cube whose fourth corner, the vertex, sits
    on the knee's lateral aspect: ``L/√3`` from the markers' centroid along
    the normal of their plane, toward ``medial`` (L, the arm, is the markers'
    mean distance over √2). The vertex stands in for the KNE marker in the
    static trial.
    """
    d = np.stack(
        [np.linalg.norm(kax - kd1, axis=-1), np.linalg.norm(kax - kd2, axis=-1), np.linalg.norm(kd1 - kd2, axis=-1)],
        axis=-1,
    )
    arm = d.mean(axis=-1, keepdims=True) / math.sqrt(2.0)
    n = normalize(cross(kd1 - kax, kd2 - kax))
    n = n * np.sign(np.sum(n * medial, axis=-1, keepdims=True))
    vertex = (kax + kd1 + kd2) / 3.0 + n * arm / math.sqrt(3.0)
    return vertex, normalize(vertex - kax)


def _angle_about(a: Array, b: Array, axis: Array) -> Array:
    """The angle (N,) rad from ``a`` to ``b`` about ``axis`` (right-handed), each (N, 3)."""
    a = a - np.sum(a * axis, axis=-1, keepdims=True) * axis
    b = b - np.sum(b * axis, axis=-1, keepdims=True) * axis
    return np.arctan2(np.sum(cross(a, b) * axis, axis=-1), np.sum(a * b, axis=-1))


def _inter_asis(static: MarkerTrial, pos: dict[str, Array], markers: CGM1Markers, subject: Subject) -> float:
    """The inter-ASIS distance (m): the subject's, or the static's mean."""
    if subject.inter_asis_m is not None:
        return subject.inter_asis_m
    iad = float(np.nanmean(np.linalg.norm(pos[markers.lasi] - pos[markers.rasi], axis=-1)))
    if not np.isfinite(iad):
        raise InputError(static.source, "ASIS markers", "missing in every frame of the static trial")
    return iad


def _static_positions(
    static: MarkerTrial, markers: CGM1Markers, subject: Subject
) -> tuple[dict[str, Array], dict[str, tuple[float, float]]]:
    """The static's positions, each KAD side's KNE replaced by the KAD's vertex, and each side's (thigh, shank) rotation offsets (rad).

    With a KAD, the KJC is the chord function's with the KAD's axis marker as
    the wand, and the AJC the chord's with the same wand turned by the tibial
    torsion, so the ankle's axis is the knee's turned by it. The offsets turn
    the THI and TIB wands onto those planes: the mean over the static's
    frames of the angle from the wand's centre to the KAD's, about the line
    from the lateral marker to the centre above.
    """
    for side in SIDES:
        kad = markers.kad[side]
        if kad is not None and not all(m in static.labels for m in kad):
            absent = ", ".join(m for m in kad if m not in static.labels)
            raise InputError(
                static.source,
                f"{side} KAD markers {absent}",
                "not in the static trial; the marker map names a KAD (remove its kad_* landmarks for the wand-only calibration)",
            )
    xyz = static.select(markers.static_labels(), what="CGM1 marker")
    pos = {lab: xyz[:, k] for k, lab in enumerate(markers.static_labels())}
    rotations = {s: (0.0, 0.0) for s in SIDES}
    if all(markers.kad[s] is None for s in SIDES):
        return pos, rotations
    Rp, mid = _pelvis(pos, markers)
    iad = _inter_asis(static, pos, markers, subject)
    r = 0.5 * subject.marker_diameter_m
    for side in SIDES:
        kad = markers.kad[side]
        if kad is None:
            continue
        m = markers.side[side]
        kax, kd1, kd2 = (pos[k] for k in kad)
        d = np.stack(
            [
                np.linalg.norm(kax - kd1, axis=-1),
                np.linalg.norm(kax - kd2, axis=-1),
                np.linalg.norm(kd1 - kd2, axis=-1),
            ],
            axis=-1,
        )
        spread = np.nanmax(np.ptp(d, axis=-1) / d.mean(axis=-1)) if np.isfinite(d).any() else np.nan
        if not spread <= KAD_TOLERANCE:
            raise InputError(
                static.source,
                f"{side} KAD markers {', '.join(kad)}",
                f"their distances differ by up to {100 * spread:.0f}% of their mean; a KAD's three arms are equal (expected within {100 * KAD_TOLERANCE:.0f}%)",
            )
        medial = Rp[..., 1] * (1.0 if side == "right" else -1.0)  # Plug-in Gait's Y points left
        vertex, _ = kad_vertex(kax, kd1, kd2, medial)
        pos[m["KNE"]] = vertex
        hjc = np.einsum("nij,j->ni", Rp, davis_hjc(subject, side, iad)) + mid
        knee, ankle = 0.5 * subject.knee_width_m[side] + r, 0.5 * subject.ankle_width_m[side] + r
        tau = subject.tibial_torsion_rad[side]
        kjc_kad = chord(hjc, kax, vertex, knee)
        thigh = _angle_about(
            chord(hjc, pos[m["THI"]], vertex, knee) - vertex, kjc_kad - vertex, normalize(hjc - vertex)
        )
        ank = pos[m["ANK"]]
        ajc_kad = chord(
            kjc_kad, kax, ank, ankle, -tau if side == "right" else tau
        )  # external torsion: the ankle axis turned outward
        shank = _angle_about(chord(kjc_kad, pos[m["TIB"]], ank, ankle) - ank, ajc_kad - ank, normalize(kjc_kad - ank))
        ok = np.isfinite(thigh) & np.isfinite(shank)
        if not ok.any():
            raise InputError(static.source, f"{side} KAD", "no static frame has the KAD, thigh and shank markers")
        rotations[side] = (float(np.mean(thigh[ok])), float(np.mean(shank[ok])))
    return pos, rotations


def calibrate_cgm1(static: MarkerTrial, markermap: MarkerMap, subject: Subject) -> CGM1Calibration:
    """CGM1's static calibration: Davis's hip centres, the static plantarflexion and rotation offsets of each foot, and with a KAD the thigh
    and shank rotation offsets.

    The inter-ASIS distance is the subject's, or the static's mean when the
    subject file has none. The foot offsets are the means over the static's
    frames of the rotation from the uncorrected foot (AJC–TOE) to the static
    foot (HEE–TOE), ``Ry(−p)·Rx(±q)``. A side whose thigh names the KAD's
    markers (:data:`KAD_LANDMARKS`) is calibrated from the KAD (see
    :func:`_static_positions`); the static then needs no KNE on that side.
    """
    markers = CGM1Markers.from_markermap(markermap)
    pos, rotations = _static_positions(static, markers, subject)
    iad = _inter_asis(static, pos, markers, subject)
    hjc = {s: davis_hjc(subject, s, iad) for s in SIDES}
    segs = _segments(pos, markers, subject, hjc, None, rotations)
    pf, ro = {}, {}
    for side in SIDES:
        m, sfx = markers.side[side], SIDE_SUFFIX[side]
        unc = segs.R[f"foot{sfx}"]
        flat = frame_from_axes(pos[m["HEE"]] - pos[m["TOE"]], segs.R[f"tibia{sfx}"][..., 1], "zy")
        ang = cardan_yxz(np.einsum("nji,njk->nik", unc, flat))
        ok = np.all(np.isfinite(ang), axis=1)
        if not ok.any():
            raise InputError(static.source, f"{side} foot", "no static frame has the heel, toe and shank markers")
        pf[side] = float(-np.mean(ang[ok, 0]))
        ro[side] = float((1.0 if side == "right" else -1.0) * np.mean(ang[ok, 1]))
    return CGM1Calibration(
        subject=subject,
        markers=markers,
        inter_asis_m=iad,
        hjc_pelvis_m=hjc,
        static_plantarflexion_rad=pf,
        static_rotation_rad=ro,
        thigh_rotation_rad={s: rotations[s][0] for s in SIDES},
        shank_rotation_rad={s: rotations[s][1] for s in SIDES},
    )


def cgm1_static_positions(static: MarkerTrial, cal: CGM1Calibration) -> dict[str, Array]:
    """The static trial's positions (N, 3) m by label, as calibrated: a KAD side's KNE is the KAD's vertex."""
    return _static_positions(static, cal.markers, cal.subject)[0]


def cgm1_static_segments(static: MarkerTrial, cal: CGM1Calibration, *, feet: bool = True) -> CGM1Segments:
    """The static trial's CGM1 segments as calibrated (a KAD side's KNE the KAD's vertex), with the foot offsets; without ``feet`` the feet are NaN."""
    pos = cgm1_static_positions(static, cal)
    if not feet:
        pos = {k: v for k, v in pos.items() if k not in cal.markers.foot_labels()}
    offsets = {s: (cal.static_plantarflexion_rad[s], cal.static_rotation_rad[s]) for s in SIDES}
    return _segments(pos, cal.markers, cal.subject, cal.hjc_pelvis_m, offsets, cal.rotations)


def cgm1_segments(trial: MarkerTrial, cal: CGM1Calibration, *, feet: bool = True) -> CGM1Segments:
    """Every frame's CGM1 segments of a movement trial (NaN where a marker is missing); without ``feet`` the heel and
    toe markers are not read and the feet are NaN."""
    pos = _positions(trial, cal.markers, feet)
    offsets = {s: (cal.static_plantarflexion_rad[s], cal.static_rotation_rad[s]) for s in SIDES}
    return _segments(pos, cal.markers, cal.subject, cal.hjc_pelvis_m, offsets, cal.rotations)


def progression_frame(segs: CGM1Segments, up: tuple[float, float, float] = LAB_UP) -> Array:
    """The progression frame (3, 3), columns forward, left, up: forward as :func:`bonepose.gait.progression.progression_direction`
    takes it from the pelvis (the lab axis nearest its travel, or its facing on a treadmill)."""
    upv = np.asarray(up, dtype=float)
    best = progression_direction(segs.origin["pelvis"], segs.R["pelvis"][:, :, 0], up)
    return np.stack([best, cross(upv, best), upv], axis=-1)


def cgm1_angles(segs: CGM1Segments, progression: Array) -> dict[str, Array]:
    """Plug-in Gait's angle outputs (N, 3) deg by their names (``RHipAngles`` ...); see the module for the signs."""

    def rel(a: Array, b: Array) -> Array:
        return cardan_yxz(np.einsum("...ji,...jk->...ik", a, b))

    out = {}
    P = np.broadcast_to(progression, segs.R["pelvis"].shape)
    for side in SIDES:
        s, sfx, p = SIDE_SIGN[side], SIDE_SUFFIX[side], SIDE_PREFIX[side]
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
