"""The Conventional Gait Model (CGM1, Vicon's Plug-in Gait lower body), frame by frame.

Written from the published model: Davis et al. (1991), Hum Mov Sci
10:575–587; Kadaba et al. (1989, 1990), J Orthop Res 7:849–860 and
8:383–392; and Vicon's Plug-in Gait reference guide; where the guide is silent
(the KAD's offsets, the medial malleoli, foot flat), as Vicon Nexus computes
it, checked frame by frame against Nexus's own outputs
(``docs/conformance.md``). Every segment is defined from its markers and the
joint centre above it, frame by frame, with no joint constraint beyond those
definitions (Plug-in Gait's own "direct" pose estimation). Plug-in Gait's
frames are X anterior, Y to the left (on both sides), Z proximal. Positions
are in m in bonepose's lab (Y up); the subject's measurements
(:mod:`bonepose.cgm1.subject`) are kept in m and rad.

- **Pelvis**: origin mid-ASIS; Y from RASI to LASI; X the component of
  (mid-PSIS, or SACR, → mid-ASIS) orthogonal to Y; Z = X × Y.
- **Hip joint centre** (Davis et al. 1991), in the pelvis frame, with
  ``C = 0.115 L̄ − 15.3`` mm (L̄ the mean leg length), θ = 0.5 rad,
  β = 0.314 rad, r the marker radius and ``d`` the side's ASIS–trochanter
  distance (``0.1288 L − 48.56`` mm when the subject file has none)::

      x = C cos θ sin β − (d + r) cos β
      y = ±(aa − C sin θ)          (aa = half the inter-ASIS distance; + left)
      z = −C cos θ cos β − (d + r) sin β

- **The chord function** (:func:`chord`) places a joint centre J from the
  centre above it (P), a wand marker (W) and the lateral marker (M): J is at
  the joint's half width plus the marker radius from M, with the angle P–J–M
  a right angle, and turned about the bone's long axis (J → P) so that the
  angle from the wand's projection to the lateral marker's, seen down that
  axis, is the segment's **rotation offset** (zero: the plain chord, J in the
  plane of the three markers, away from the wand). It gives the knee centre
  (HJC, THI, KNE, knee width, the thigh rotation offset) and the ankle centre
  (KJC, TIB, ANK, ankle width, the shank rotation offset).
- **The KAD variant** (a thigh whose map names ``kad_axis``, ``kad_1`` and
  ``kad_2``: the knee alignment device's KAX, KD1, KD2, in the static only).
  The device's three equal, mutually perpendicular arms put its markers on
  three corners of a cube; the fourth, its vertex (:func:`kad_vertex`), stands
  in for KNE in the static. The static's KJC is the plain chord with KAX as the
  wand; its AJC the chord with KAX as the wand, turned by the tibial torsion
  (the ankle's axis is the knee's turned by it). The thigh and shank rotation
  offsets are then each wand's angle about its bone's axis (the mean over the
  static's frames), so the movement trials' chords put the centres where the
  KAD did. Nexus stores them as ``ThighRotation`` and ``ShankRotation``, with
  the right side's sign and the left's reversed.
- **KAD + medial malleoli** (a shank whose map names ``malleolus_med``, the
  MED marker, in the static, with a KAD): the static's AJC lies from ANK
  toward MED at the ankle's half width plus the marker radius; the **tibial
  torsion is measured**, the angle about the tibia's axis from the knee's
  flexion axis (KNE → KJC) to the ankle's (ANK → AJC); and the **ankle
  ab/adduction offset** is the angle KJC–AJC–ANK less 90°. A movement trial's
  AJC is the chord's turned by that offset about the tibia's anterior (X)
  axis through ANK (outward, + on the right, − on the left), so it lies where
  the malleoli put it.
- **Femur**: origin KJC; Z from KJC to HJC; Y, to the left, the component
  of the knee's axis (KNE to KJC on the right, KJC to KNE on the left)
  orthogonal to Z; X = Y × Z.
- **Tibia** (torsioned): origin AJC; Z from AJC to KJC; Y likewise from the
  ankle's axis (ANK and AJC). The **untorsioned tibia**, whose Y is parallel
  to the knee's axis, is the tibia turned about Z by the tibial torsion
  (+ external; ``Rz(+τ)`` on the right, ``Rz(−τ)`` on the left): the knee
  angles use it, the ankle angles the torsioned one.
- **Foot**: the uncorrected foot has its origin at the AJC, Z from the toe
  marker to the AJC and Y a tibia's made orthogonal to it: in a movement
  trial the untorsioned tibia's, in the static the torsioned one's (as Nexus
  does; the two agree without a torsion). The static trial's foot, Z from
  TOE to HEE, gives per frame the rotation from the one to the other as
  ``Ry(−p)·Rx(±q)`` (``+`` right). Its means over the static's frames, the
  static plantarflexion ``p`` and rotation offset ``q``, turn every dynamic
  foot the same way. With **foot flat**, the static's HEE is taken at the
  TOE's height (plus the side's sole delta), so the foot's sole is level.
- **Angles**: YXZ Cardan angles (``R = Ry(a) Rx(b) Rz(c)``) of each distal
  frame relative to the proximal, in degrees, with Plug-in Gait's signs per
  side. For the pelvis and the feet the proximal frame is the progression
  frame (:func:`progression_frame`). Like Nexus's, each output is continuous
  over time: of the two Cardan solutions and their turns by 360°, each frame
  takes the one nearest the frame before (the first frame of each run of
  frames: the solution with ``|b| ≤ 90°``), so an output may pass ±180°.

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

import numpy as np
from numpy.typing import NDArray

from bonepose.angles import cardan_yxz
from bonepose.calibration.static import INTER_ASIS_RANGE_M, static_inliers
from bonepose.cgm1.subject import Subject
from bonepose.exceptions import InputError
from bonepose.gait.progression import LAB_UP, MIN_TRAVEL_M, progression_direction
from bonepose.io.markermap import MarkerMap
from bonepose.io.trial import MarkerTrial
from bonepose.model import LEGS, SIDE_PREFIX, SIDE_SIGN, SIDE_SUFFIX
from bonepose.so3 import cross, exp_so3, frame_from_axes, normalize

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
    "continuous_cardan",
    "foot_frames",
    "untorsioned",
    "ANGLE_NAMES",
    "SIDES",
    "KAD_LANDMARKS",
    "MED_LANDMARK",
    "KAD_TOLERANCE",
    "MAX_KAD_AXIS_DEG",
    "VARIANTS",
    "kad_vertex",
    "angle_about",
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
#: The shank landmark that names the medial malleolus marker (MED) of the KAD + Med variant, static only.
MED_LANDMARK = "malleolus_med"
#: Plug-in Gait's marker names of the KAD and the medial malleolus, after the side's prefix (``R``/``L``).
_KAD_NAMES, _MED_NAME = ("KAX", "KD1", "KD2"), "MED"
#: The largest spread of the KAD's three marker distances, relative to their mean, for them to be its cube corner.
KAD_TOLERANCE = 0.1
#: The largest angle (deg) between a static KAD's axis arm and the pelvis's left-right axis while another arm is nearer
#: it: the device sits on the knee's flexion axis; an axis marker swapped with another arm's points 90 deg from it.
MAX_KAD_AXIS_DEG = 60.0
#: Each side's static calibration: the wands alone, the KAD, or the KAD with the medial malleolus.
VARIANTS = ("wand", "kad", "kad_med")
#: Davis et al. (1991)'s angles (rad).
_THETA, _BETA = 0.5, 0.314
#: The chord's solver: Newton steps on the angle about the bone's axis, to this step (rad), at most this many.
_CHORD_TOL_RAD, _CHORD_MAX_STEPS = 1e-14, 50


@dataclass(frozen=True)
class CGM1Markers:
    """The marker labels CGM1 reads, from a Plug-in Gait marker map: the pelvis's, and per side THI, KNE, TIB, ANK, HEE, TOE."""

    rasi: str
    lasi: str
    back: tuple[str, ...]
    side: dict[str, dict[str, str]]
    #: per side, the knee alignment device's static markers (KAX, KD1, KD2), or None
    kad: dict[str, tuple[str, str, str] | None] = field(default_factory=lambda: {"right": None, "left": None})
    #: per side, the medial malleolus's static marker, or None
    med: dict[str, str | None] = field(default_factory=lambda: {"right": None, "left": None})

    @classmethod
    def from_markermap(cls, mmap: MarkerMap) -> CGM1Markers:
        pl = mmap.pelvis.landmarks
        back = (pl["sacrum"],) if "sacrum" in pl else (pl["psis_r"], pl["psis_l"])
        sides: dict[str, dict[str, str]] = {}
        kad: dict[str, tuple[str, str, str] | None] = {}
        med: dict[str, str | None] = {}
        for s in SIDES:
            if s not in mmap.sides or "foot" not in mmap.sides[s]:
                raise InputError(
                    mmap.source, s, "CGM1 needs the thigh, shank and foot of both sides (THI, KNE, TIB, ANK, HEE, TOE)"
                )
            th, sh, ft = (mmap.sides[s][k] for k in ("thigh", "shank", "foot"))
            kne, ank = th.landmarks["epicondyle_lat"], sh.landmarks["malleolus_lat"]
            thi = [m for m in th.cluster if m != kne]
            tib = [m for m in sh.cluster if m != ank and m != sh.landmarks.get(MED_LANDMARK)]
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
            med[s] = sh.landmarks.get(MED_LANDMARK)
            if med[s] is not None and kad[s] is None:
                raise InputError(
                    mmap.source,
                    f"{s}.shank.landmarks.{MED_LANDMARK}",
                    "the medial malleolus is Plug-in Gait's KAD + Med variant: name the thigh's KAD markers too "
                    f"({', '.join(KAD_LANDMARKS)})",
                )
        return cls(rasi=pl["asis_r"], lasi=pl["asis_l"], back=back, side=sides, kad=kad, med=med)

    def labels(self) -> list[str]:
        """The labels a movement trial needs."""
        return [self.rasi, self.lasi, *self.back] + [m for s in SIDES for m in self.side[s].values()]

    def static_labels(self) -> list[str]:
        """The labels a static trial needs: with a KAD, its three markers instead of that side's KNE, and the MED where named."""
        kne = {self.side[s]["KNE"] for s in SIDES if self.kad[s] is not None}
        extra = [m for s in SIDES for m in (*(self.kad[s] or ()), *((self.med[s],) if self.med[s] else ()))]
        return [m for m in self.labels() if m not in kne] + extra

    def foot_labels(self) -> list[str]:
        """The heel and toe markers of both sides."""
        return [self.side[s][k] for s in SIDES for k in ("HEE", "TOE")]

    def variant(self, side: str) -> str:
        """The side's static calibration, one of :data:`VARIANTS`."""
        return "wand" if self.kad[side] is None else ("kad" if self.med[side] is None else "kad_med")

    def check_static(self, static: MarkerTrial, source: str | None) -> None:
        """Refuse a static that holds a KAD or a medial malleolus the map does not name (Plug-in Gait's labels: the
        side's prefix + KAX, KD1, KD2, MED), and one that lacks those the map names: either would calibrate the knee or
        the ankle from the wrong markers."""
        for s in SIDES:
            kne = self.side[s]["KNE"]
            prefix = kne[: -len("KNE")] if kne.upper().endswith("KNE") else SIDE_PREFIX[s]
            kad = [prefix + n for n in _KAD_NAMES]
            med = prefix + _MED_NAME
            if self.kad[s] is None and all(m in static.labels for m in kad):
                raise InputError(
                    static.source,
                    f"{', '.join(kad)}",
                    f"the static holds a KAD that the marker map does not name; add {s}.thigh.landmarks "
                    f"kad_axis: {kad[0]}, kad_1: {kad[1]}, kad_2: {kad[2]} to {source or 'the map'}",
                )
            if self.kad[s] is not None and self.med[s] is None and med in static.labels:
                raise InputError(
                    static.source,
                    med,
                    f"the static holds a medial malleolus that the marker map does not name; add "
                    f"{s}.shank.landmarks {MED_LANDMARK}: {med} to {source or 'the map'} (Plug-in Gait's KAD + Med)",
                )
            medial = self.med[s]
            named_markers: tuple[tuple[str, tuple[str, ...]], ...] = (
                ("KAD markers", self.kad[s] or ()),
                ("medial malleolus", (medial,) if medial else ()),
            )
            for what, named in named_markers:
                absent = [m for m in named if m not in static.labels]
                if absent:
                    raise InputError(
                        static.source,
                        f"{s} {what} {', '.join(absent)}",
                        "not in the static trial; the marker map names them (remove the map's kad_* and "
                        f"{MED_LANDMARK} landmarks for the wand-only calibration)",
                    )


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


def angle_about(a: Array, b: Array, axis: Array) -> Array:
    """The angle (N,) rad from ``a`` to ``b`` about ``axis`` (unit; right-handed), each (N, 3), both projected onto its plane."""
    a = a - np.sum(a * axis, axis=-1, keepdims=True) * axis
    b = b - np.sum(b * axis, axis=-1, keepdims=True) * axis
    return np.arctan2(np.sum(cross(a, b) * axis, axis=-1), np.sum(a * b, axis=-1))


def chord(proximal: Array, wand: Array, lateral: Array, offset_m: float, rotation_rad: float = 0.0) -> Array:
    """The chord function (see the module): the joint centre J (N, 3) m from the centre above, a wand and the lateral marker.

    J lies on the circle of points at ``offset_m`` from ``lateral`` with a
    right angle at J toward ``proximal``. ``rotation_rad`` is the angle about
    the bone's axis (J → ``proximal``, right-handed) from the wand's
    projection to the lateral marker's: zero gives the plain chord (J in the
    markers' plane, away from the wand) in closed form; otherwise Newton's
    method on the circle's angle, batched over frames, to 1e-14 rad.
    """
    length = np.linalg.norm(proximal - lateral, axis=-1, keepdims=True)
    u = (proximal - lateral) / length
    w = wand - lateral
    e1 = -normalize(w - np.sum(w * u, axis=-1, keepdims=True) * u)  # in the plane, away from the wand
    e2 = cross(u, e1)
    c = np.clip(offset_m / length, -1.0, 1.0)
    base, radius = lateral + offset_m * c * u, offset_m * np.sqrt(1.0 - c * c)

    def at(phi: Array) -> Array:
        return base + radius * (np.cos(phi)[..., None] * e1 + np.sin(phi)[..., None] * e2)

    def angle(phi: Array) -> Array:
        j = at(phi)
        return angle_about(wand - j, lateral - j, normalize(proximal - j))

    phi = np.zeros(proximal.shape[:-1])
    if rotation_rad == 0.0:
        return at(phi)
    phi = phi - rotation_rad  # near the answer: the rotation turns J about nearly the same axis
    h = 1e-7
    for _ in range(_CHORD_MAX_STEPS):  # steps over the whole batch at once
        step = (angle(phi) - rotation_rad) * (2 * h) / (angle(phi + h) - angle(phi - h))
        step = np.where(np.isfinite(step), step, 0.0)
        phi = phi - step
        if np.max(np.abs(step), initial=0.0) < _CHORD_TOL_RAD:
            break
    return at(phi)


def _abducted(ajc: Array, kjc: Array, ank: Array, side: str, abduction_rad: float) -> Array:
    """The AJC (N, 3) m turned about the tibia's anterior (X) axis through ANK by the ankle ab/adduction offset (+ on the right)."""
    if abduction_rad == 0.0:
        return ajc
    ankle_axis = ajc - ank if side == "right" else ank - ajc
    x_axis = frame_from_axes(kjc - ajc, ankle_axis, "zy")[..., 0]
    turn = exp_so3(x_axis * (abduction_rad if side == "right" else -abduction_rad))
    return ank + np.einsum("nij,nj->ni", turn, ajc - ank)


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
    """What the static trial gives CGM1: the hip centres in the pelvis frame (m), and per side the static foot offsets (rad),
    the thigh and shank rotation offsets (rad; zero without a KAD), the tibial torsion used (rad, + external: the
    subject's, or the static's with the medial malleoli), the ankle ab/adduction offset (rad; zero without them),
    whether the static foot was levelled (foot flat), and the static's samples left out as outliers per marker."""

    subject: Subject
    markers: CGM1Markers
    inter_asis_m: float
    hjc_pelvis_m: dict[str, Array]
    static_plantarflexion_rad: dict[str, float]
    static_rotation_rad: dict[str, float]
    thigh_rotation_rad: dict[str, float] = field(default_factory=lambda: {"right": 0.0, "left": 0.0})
    shank_rotation_rad: dict[str, float] = field(default_factory=lambda: {"right": 0.0, "left": 0.0})
    tibial_torsion_rad: dict[str, float] = field(default_factory=lambda: {"right": 0.0, "left": 0.0})
    ankle_abduction_rad: dict[str, float] = field(default_factory=lambda: {"right": 0.0, "left": 0.0})
    foot_flat: dict[str, bool] = field(default_factory=lambda: {"right": False, "left": False})
    #: per marker, the static's samples left out as outliers (:func:`bonepose.calibration.static.static_inliers`)
    static_outlier_frames: dict[str, int] = field(default_factory=dict)

    @property
    def offsets(self) -> dict[str, tuple[float, float]]:
        """Each side's static foot offsets (p, q) rad."""
        return {s: (self.static_plantarflexion_rad[s], self.static_rotation_rad[s]) for s in SIDES}

    def nexus_offsets(self) -> dict[str, float]:
        """The calibration as Nexus stores it in the subject's parameters (rad, Nexus's signs and ``L``/``R`` names)."""
        out: dict[str, float] = {}
        for s in SIDES:
            x, sign = SIDE_PREFIX[s], SIDE_SIGN[s]
            out[x + "ThighRotation"] = sign * self.thigh_rotation_rad[s]
            out[x + "ShankRotation"] = sign * self.shank_rotation_rad[s]
            out[x + "TibialTorsion"] = -self.tibial_torsion_rad[s]
            out[x + "AnkleAbAdd"] = self.ankle_abduction_rad[s]
            out[x + "StaticPlantFlex"] = self.static_plantarflexion_rad[s]
            out[x + "StaticRotOff"] = self.static_rotation_rad[s]
        return out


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
    """CGM1's foot (N, 3, 3) of ``side``: Z from the toe marker to the AJC, Y ``tibia``'s made orthogonal to it, turned by the
    static offsets ``(p, q)`` (rad) when given. A movement trial's foot takes the untorsioned tibia (see the module)."""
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


def _frames(
    pos: dict[str, Array],
    markers: CGM1Markers,
    pelvis: tuple[Array, Array],
    centres: dict[str, tuple[Array, Array, Array]],
    torsion: dict[str, float],
    offsets: dict[str, tuple[float, float]] | None,
    foot_tibia: str,
) -> CGM1Segments:
    """The segments from the markers and each side's (HJC, KJC, AJC); the feet on ``foot_tibia`` (``tibia`` or
    ``tibia_untorsioned``), NaN without the toe marker."""
    Rp, mid = pelvis
    R: dict[str, Array] = {"pelvis": Rp}
    origin: dict[str, Array] = {"pelvis": mid}
    out: dict[str, Array] = {}
    for side in SIDES:
        m, sfx, right = markers.side[side], SIDE_SUFFIX[side], side == "right"
        hjc, kjc, ajc = centres[side]
        knee_axis = kjc - pos[m["KNE"]] if right else pos[m["KNE"]] - kjc  # to the left
        ankle_axis = ajc - pos[m["ANK"]] if right else pos[m["ANK"]] - ajc
        R[f"femur{sfx}"], origin[f"femur{sfx}"] = frame_from_axes(hjc - kjc, knee_axis, "zy"), kjc
        Rt = frame_from_axes(kjc - ajc, ankle_axis, "zy")
        R[f"tibia{sfx}"], origin[f"tibia{sfx}"] = Rt, ajc
        R[f"tibia_untorsioned{sfx}"], origin[f"tibia_untorsioned{sfx}"] = untorsioned(Rt, torsion[side], side), ajc
        if m["TOE"] in pos:
            tibia = R[f"{foot_tibia}{sfx}"]
            R[f"foot{sfx}"] = foot_frames(ajc, pos[m["TOE"]], tibia, side, None if offsets is None else offsets[side])
        else:
            R[f"foot{sfx}"] = np.full_like(Rt, np.nan)
        origin[f"foot{sfx}"] = ajc
        out[f"HJC{sfx}"], out[f"KJC{sfx}"], out[f"AJC{sfx}"] = hjc, kjc, ajc
    return CGM1Segments(R=R, origin=origin, centres=out)


def _hjc(pelvis: tuple[Array, Array], hjc_pelvis: Array) -> Array:
    Rp, mid = pelvis
    return np.einsum("nij,j->ni", Rp, hjc_pelvis) + mid


def _dynamic_centres(pos: dict[str, Array], cal: CGM1Calibration, pelvis: tuple[Array, Array]) -> dict:
    """Each side's (HJC, KJC, AJC) of a movement trial: Davis's HJC, the chords with the rotation offsets, the AJC
    turned by the ankle ab/adduction offset."""
    r = 0.5 * cal.subject.marker_diameter_m
    out = {}
    for side in SIDES:
        m, subject = cal.markers.side[side], cal.subject
        hjc = _hjc(pelvis, cal.hjc_pelvis_m[side])
        kjc = chord(
            hjc, pos[m["THI"]], pos[m["KNE"]], 0.5 * subject.knee_width_m[side] + r, cal.thigh_rotation_rad[side]
        )
        ajc = chord(
            kjc, pos[m["TIB"]], pos[m["ANK"]], 0.5 * subject.ankle_width_m[side] + r, cal.shank_rotation_rad[side]
        )
        out[side] = (hjc, kjc, _abducted(ajc, kjc, pos[m["ANK"]], side, cal.ankle_abduction_rad[side]))
    return out


def _kad_distances(kax: Array, kd1: Array, kd2: Array) -> Array:
    """The KAD's three marker-to-marker distances (N, 3) m: KAX–KD1, KAX–KD2, KD1–KD2."""
    return np.stack(
        [np.linalg.norm(kax - kd1, axis=-1), np.linalg.norm(kax - kd2, axis=-1), np.linalg.norm(kd1 - kd2, axis=-1)],
        axis=-1,
    )


def kad_vertex(kax: Array, kd1: Array, kd2: Array, medial: Array) -> tuple[Array, Array]:
    """The KAD's vertex (N, 3) m and the knee's flexion axis (N, 3), unit, from the lateral marker KAX toward it.

    The device's three arms are equal and mutually perpendicular, so its
    markers are three corners of a cube whose fourth corner, the vertex, sits
    on the knee's lateral aspect: ``L/√3`` from the markers' centroid along
    the normal of their plane, toward ``medial`` (L, the arm, is the markers'
    mean distance over √2). The vertex stands in for the KNE marker in the
    static trial.
    """
    d = _kad_distances(kax, kd1, kd2)
    arm = d.mean(axis=-1, keepdims=True) / math.sqrt(2.0)
    n = normalize(cross(kd1 - kax, kd2 - kax))
    n = n * np.sign(np.sum(n * medial, axis=-1, keepdims=True))
    vertex = (kax + kd1 + kd2) / 3.0 + n * arm / math.sqrt(3.0)
    return vertex, normalize(vertex - kax)


def _inter_asis(static: MarkerTrial, pos: dict[str, Array], markers: CGM1Markers, subject: Subject) -> float:
    """The inter-ASIS distance (m): the subject's, or the static's mean."""
    if subject.inter_asis_m is not None:
        return subject.inter_asis_m
    iad = float(np.nanmean(np.linalg.norm(pos[markers.lasi] - pos[markers.rasi], axis=-1)))
    if not np.isfinite(iad):
        raise InputError(static.source, "ASIS markers", "missing in every frame of the static trial")
    return iad


def _check_kad(static: MarkerTrial, side: str, kad: tuple[str, str, str], pos: dict[str, Array]) -> None:
    """Refuse KAD markers that are not three corners of a cube (a mislabelled or loose device)."""
    kax, kd1, kd2 = (pos[k] for k in kad)
    d = _kad_distances(kax, kd1, kd2)
    ok = np.all(np.isfinite(d), axis=-1)
    if not ok.any():
        raise InputError(
            static.source, f"{side} KAD markers {', '.join(kad)}", "missing in every frame of the static trial"
        )
    spread = float(np.max(np.ptp(d[ok], axis=-1) / d[ok].mean(axis=-1)))
    if not spread <= KAD_TOLERANCE:
        raise InputError(
            static.source,
            f"{side} KAD markers {', '.join(kad)}",
            f"their distances differ by up to {100 * spread:.0f}% of their mean; a KAD's three arms are equal "
            f"(expected within {100 * KAD_TOLERANCE:.0f}%: a marker mislabelled or the device loose)",
        )


@dataclass(frozen=True)
class _KneeAnkle:
    """A side's static knee and ankle as calibrated: the KNE used (the KAD's vertex with a KAD), the centres, the offsets."""

    kne: Array
    kjc: Array
    ajc: Array
    thigh_rad: float = 0.0
    shank_rad: float = 0.0
    torsion_rad: float = 0.0
    abduction_rad: float = 0.0


def _mean_angle(values: Array, static: MarkerTrial, what: str) -> float:
    ok = np.isfinite(values)
    if not ok.any():
        raise InputError(static.source, what, "no static frame has the markers it needs")
    return float(np.mean(values[ok]))


def _kad_side(static: MarkerTrial, pos: dict[str, Array], cal_in: dict, side: str) -> _KneeAnkle:
    """A KAD side's static calibration (see the module): the vertex, the KAD's KJC and AJC, the offsets, and with the
    medial malleolus the measured torsion and ankle ab/adduction offset."""
    markers, subject, pelvis = cal_in["markers"], cal_in["subject"], cal_in["pelvis"]
    m, kad, med = markers.side[side], markers.kad[side], markers.med[side]
    _check_kad(static, side, kad, pos)
    kax, kd1, kd2 = (pos[k] for k in kad)
    medial = pelvis[0][..., 1] * (1.0 if side == "right" else -1.0)  # Plug-in Gait's Y points left
    vertex, _ = kad_vertex(kax, kd1, kd2, medial)
    # the axis arm lies along the knee's flexion axis, near the left-right axis in standing; an arm swapped with it is
    # 90 deg from it: refuse an axis arm farther than MAX_KAD_AXIS_DEG from left-right while another arm is nearer
    lean = [float(np.nanmean(np.abs(np.sum(normalize(m - vertex) * medial, axis=-1)))) for m in (kax, kd1, kd2)]
    if lean[0] < math.cos(math.radians(MAX_KAD_AXIS_DEG)) and lean[0] < max(lean[1:]):
        raise InputError(
            static.source,
            f"{side} KAD markers {', '.join(kad)}",
            f"the arm to {kad[lean.index(max(lean))]}, not the one to {kad[0]}, lies along the knee's left-right axis; "
            "the axis marker sits on the flexion axis: are the markers mislabelled?",
        )
    r = 0.5 * subject.marker_diameter_m
    knee, ankle = 0.5 * subject.knee_width_m[side] + r, 0.5 * subject.ankle_width_m[side] + r
    hjc = _hjc(pelvis, cal_in["hjc"][side])
    kjc = chord(hjc, kax, vertex, knee)
    thigh = _mean_angle(
        angle_about(pos[m["THI"]] - kjc, vertex - kjc, normalize(hjc - kjc)), static, f"{side} thigh offset"
    )
    ank = pos[m["ANK"]]
    sign = -1.0 if side == "right" else 1.0  # an external torsion turns the ankle's axis outward
    if med is None:
        torsion, abduction = subject.tibial_torsion_rad[side], 0.0
        ajc = chord(kjc, kax, ank, ankle, sign * torsion)
    else:
        ajc = ank + ankle * normalize(pos[med] - ank)
        axis = normalize(kjc - ajc)
        torsion = _mean_angle(sign * angle_about(kjc - vertex, ajc - ank, axis), static, f"{side} tibial torsion")
        bend = np.arccos(np.clip(np.sum(axis * normalize(ank - ajc), axis=-1), -1.0, 1.0))
        abduction = _mean_angle(bend - 0.5 * math.pi, static, f"{side} ankle ab/adduction offset")
    shank = _mean_angle(
        angle_about(pos[m["TIB"]] - ajc, ank - ajc, normalize(kjc - ajc)), static, f"{side} shank offset"
    )
    return _KneeAnkle(vertex, kjc, ajc, thigh, shank, torsion, abduction)


def _static_sides(
    static: MarkerTrial, markers: CGM1Markers, subject: Subject
) -> tuple[dict[str, Array], dict, float, dict[str, int]]:
    """The static's positions (each KAD side's KNE its vertex; outlying samples NaN), each side's :class:`_KneeAnkle`, the
    inter-ASIS distance, and the samples left out per marker (the static checked by :func:`calibrate_cgm1`)."""
    labels = markers.static_labels()
    xyz = static.select(labels, what="CGM1 marker").copy()
    present = np.all(np.isfinite(xyz), axis=-1)
    for k in np.flatnonzero(~present.any(axis=0)).tolist():
        raise InputError(static.source, f"marker {labels[k]}", "missing in every frame of the static trial")
    keep = static_inliers(xyz)
    rejected = {lab: int(n) for lab, n in zip(labels, (present & ~keep).sum(axis=0), strict=True) if n}
    xyz[~keep] = (
        np.nan
    )  # a ghost or a swap in a few frames is left out of the static's means, as the default model does
    pos = {lab: xyz[:, k] for k, lab in enumerate(labels)}
    width = float(np.nanmedian(np.linalg.norm(pos[markers.lasi] - pos[markers.rasi], axis=-1)))
    lo, hi = INTER_ASIS_RANGE_M
    if not lo <= width <= hi:
        hint = " (are the file's units right?)" if width > 2 * hi or width < lo / 2 else ""
        raise InputError(
            static.source,
            f"{markers.rasi}, {markers.lasi}",
            f"the ASIS markers are {width:.3g} m apart; expected {lo:g} to {hi:g} m{hint}",
        )
    pelvis = _pelvis(pos, markers)
    iad = _inter_asis(static, pos, markers, subject)
    hjc_pelvis = {s: davis_hjc(subject, s, iad) for s in SIDES}
    cal_in = {"markers": markers, "subject": subject, "pelvis": pelvis, "hjc": hjc_pelvis}
    r = 0.5 * subject.marker_diameter_m
    sides = {}
    for side in SIDES:
        m = markers.side[side]
        if markers.kad[side] is not None:
            sides[side] = _kad_side(static, pos, cal_in, side)
            pos[m["KNE"]] = sides[side].kne
            continue
        hjc = _hjc(pelvis, hjc_pelvis[side])
        kjc = chord(hjc, pos[m["THI"]], pos[m["KNE"]], 0.5 * subject.knee_width_m[side] + r)
        ajc = chord(kjc, pos[m["TIB"]], pos[m["ANK"]], 0.5 * subject.ankle_width_m[side] + r)
        sides[side] = _KneeAnkle(pos[m["KNE"]], kjc, ajc, torsion_rad=subject.tibial_torsion_rad[side])
    return pos, sides, iad, rejected


def _static_feet(
    pos: dict[str, Array],
    markers: CGM1Markers,
    segs: CGM1Segments,
    subject: Subject,
    flat: dict[str, bool],
    source: str,
) -> tuple[dict, dict]:
    """Each side's static plantarflexion and rotation offsets (rad): the means of ``Ry(−p)·Rx(±q)`` from the uncorrected foot
    (AJC–TOE) to the static foot (HEE–TOE, the heel at the toe's height plus the sole delta with foot flat)."""
    pf, ro = {}, {}
    up = np.asarray(LAB_UP, dtype=float)
    for side in SIDES:
        m, sfx = markers.side[side], SIDE_SUFFIX[side]
        hee, toe = pos[m["HEE"]], pos[m["TOE"]]
        if flat[side]:
            rise = np.sum((toe - hee) * up, axis=-1, keepdims=True) + subject.sole_delta_m[side]
            hee = hee + rise * up
        level = frame_from_axes(hee - toe, segs.R[f"tibia{sfx}"][..., 1], "zy")
        ang = cardan_yxz(np.einsum("nji,njk->nik", segs.R[f"foot{sfx}"], level))
        ok = np.all(np.isfinite(ang), axis=1)
        if not ok.any():
            raise InputError(source, f"{side} foot", "no static frame has the heel, toe and shank markers")
        pf[side] = float(-np.mean(ang[ok, 0]))
        ro[side] = float((1.0 if side == "right" else -1.0) * np.mean(ang[ok, 1]))
    return pf, ro


def calibrate_cgm1(
    static: MarkerTrial, markermap: MarkerMap, subject: Subject, *, foot_flat: dict[str, bool] | bool = False
) -> CGM1Calibration:
    """CGM1's static calibration (see the module): Davis's hip centres, per side the knee and ankle (the wands, the KAD, or
    the KAD with the medial malleolus), and the static foot offsets, the heel levelled with ``foot_flat`` (per side, or
    both).

    The inter-ASIS distance is the subject's, or the static's mean when the subject file has none. A static that holds a
    KAD or medial malleolus markers the map does not name, or lacks those it names, is refused
    (:meth:`CGM1Markers.check_static`).
    """
    markers = CGM1Markers.from_markermap(markermap)
    markers.check_static(static, markermap.source)
    flat = {s: bool(foot_flat[s] if isinstance(foot_flat, dict) else foot_flat) for s in SIDES}
    pos, sides, iad, rejected = _static_sides(static, markers, subject)
    pelvis = _pelvis(pos, markers)
    hjc = {s: davis_hjc(subject, s, iad) for s in SIDES}
    torsion = {s: sides[s].torsion_rad for s in SIDES}
    centres = {s: (_hjc(pelvis, hjc[s]), sides[s].kjc, sides[s].ajc) for s in SIDES}
    segs = _frames(pos, markers, pelvis, centres, torsion, None, "tibia")
    pf, ro = _static_feet(pos, markers, segs, subject, flat, static.source)
    return CGM1Calibration(
        subject=subject,
        markers=markers,
        inter_asis_m=iad,
        hjc_pelvis_m=hjc,
        static_plantarflexion_rad=pf,
        static_rotation_rad=ro,
        thigh_rotation_rad={s: sides[s].thigh_rad for s in SIDES},
        shank_rotation_rad={s: sides[s].shank_rad for s in SIDES},
        tibial_torsion_rad=torsion,
        ankle_abduction_rad={s: sides[s].abduction_rad for s in SIDES},
        foot_flat=flat,
        static_outlier_frames=rejected,
    )


def cgm1_static_positions(static: MarkerTrial, cal: CGM1Calibration) -> dict[str, Array]:
    """The static trial's positions (N, 3) m by label, as calibrated: a KAD side's KNE is the KAD's vertex."""
    return _static_sides(static, cal.markers, cal.subject)[0]


def cgm1_static_segments(static: MarkerTrial, cal: CGM1Calibration, *, feet: bool = True) -> CGM1Segments:
    """The static trial's CGM1 segments as calibrated (a KAD side's centres the KAD's, its KNE the KAD's vertex), with the
    foot offsets; without ``feet`` the feet are NaN."""
    pos, sides, _, _ = _static_sides(static, cal.markers, cal.subject)
    if not feet:
        pos = {k: v for k, v in pos.items() if k not in cal.markers.foot_labels()}
    pelvis = _pelvis(pos, cal.markers)
    centres = {s: (_hjc(pelvis, cal.hjc_pelvis_m[s]), sides[s].kjc, sides[s].ajc) for s in SIDES}
    return _frames(pos, cal.markers, pelvis, centres, cal.tibial_torsion_rad, cal.offsets, "tibia")


def cgm1_segments(trial: MarkerTrial, cal: CGM1Calibration, *, feet: bool = True) -> CGM1Segments:
    """Every frame's CGM1 segments of a movement trial (NaN where a marker is missing); without ``feet`` the heel and
    toe markers are not read and the feet are NaN."""
    pos = _positions(trial, cal.markers, feet)
    pelvis = _pelvis(pos, cal.markers)
    centres = _dynamic_centres(pos, cal, pelvis)
    return _frames(pos, cal.markers, pelvis, centres, cal.tibial_torsion_rad, cal.offsets, "tibia_untorsioned")


def progression_frame(segs: CGM1Segments, up: tuple[float, float, float] = LAB_UP) -> Array:
    """The progression frame (3, 3), columns forward, left, up: forward as :func:`bonepose.gait.progression.progression_direction`
    takes it from the pelvis (the lab axis nearest its travel, or its facing on a treadmill)."""
    upv = np.asarray(up, dtype=float)
    best = progression_direction(segs.origin["pelvis"], segs.R["pelvis"][:, :, 0], up)
    return np.stack([best, cross(upv, best), upv], axis=-1)


def continuous_cardan(a: Array) -> Array:
    """YXZ Cardan angles (N, 3) deg made continuous over time (see the module): each frame the one of ``(a, b, c)`` and
    ``(a + 180, 180 − b, c + 180)``, turned by whole turns, nearest the frame before; each run of finite frames starts
    from the given solution (``|b| ≤ 90°``). The same rotations, frame by frame."""
    alt = np.stack([a[:, 0] + 180.0, 180.0 - a[:, 1], a[:, 2] + 180.0], axis=1)
    cands = np.stack([a, alt], axis=1)  # (N, 2, 3)

    def gap(x: Array, y: Array) -> Array:
        return np.sum(np.abs((x - y + 180.0) % 360.0 - 180.0), axis=-1)

    finite = np.all(np.isfinite(a), axis=1)
    start = finite & ~np.concatenate([[False], finite[:-1]])
    # d[i - 1, j, k]: candidate j of frame i from candidate k of frame i - 1
    d = gap(cands[1:, :, None, :], cands[:-1, None, :, :])
    stays = (d[:, 0, 0] <= d[:, 1, 0]) & (d[:, 1, 1] < d[:, 0, 1])  # the branch kept, whichever it is
    choice = np.zeros(len(a), dtype=np.int64)
    current, last = 0, 0
    for i in (np.flatnonzero((~stays | start[1:]) & finite[1:]) + 1).tolist():  # rare: near the gimbal lock, a gap
        choice[last:i] = current
        current = 0 if start[i] else int(np.argmin(d[i - 1, :, current]))
        last = i
    choice[last:] = current
    out = cands[np.arange(len(a)), choice]
    runs = np.cumsum(start)
    for run in np.unique(runs[finite]):  # one unwrap per run of finite frames
        idx = np.flatnonzero(finite & (runs == run))
        out[idx] = np.unwrap(out[idx], period=360.0, axis=0)
    return out


def cgm1_angles(segs: CGM1Segments, progression: Array) -> dict[str, Array]:
    """Plug-in Gait's angle outputs (N, 3) deg by their names (``RHipAngles`` ...), continuous over time; see the module for the signs."""

    def rel(a: Array, b: Array) -> Array:
        return continuous_cardan(np.degrees(cardan_yxz(np.einsum("...ji,...jk->...ik", a, b))))

    out = {}
    P = np.broadcast_to(progression, segs.R["pelvis"].shape)
    for side in SIDES:
        s, sfx, p = SIDE_SIGN[side], SIDE_SUFFIX[side], SIDE_PREFIX[side]
        a = rel(P, segs.R["pelvis"])
        out[f"{p}PelvisAngles"] = np.stack([a[:, 0], -s * a[:, 1], s * a[:, 2]], axis=1)
        a = rel(segs.R["pelvis"], segs.R[f"femur{sfx}"])
        out[f"{p}HipAngles"] = np.stack([-a[:, 0], s * a[:, 1], s * a[:, 2]], axis=1)
        a = rel(segs.R[f"femur{sfx}"], segs.R[f"tibia_untorsioned{sfx}"])
        out[f"{p}KneeAngles"] = np.stack([a[:, 0], s * a[:, 1], s * a[:, 2]], axis=1)
        a = rel(segs.R[f"tibia{sfx}"], segs.R[f"foot{sfx}"])
        out[f"{p}AnkleAngles"] = np.stack([-a[:, 0] - 90.0, s * a[:, 2], s * a[:, 1]], axis=1)
        a = rel(P, segs.R[f"foot{sfx}"])
        out[f"{p}FootProgressAngles"] = np.stack([a[:, 0], -s * a[:, 2], s * a[:, 1]], axis=1)
    return out
