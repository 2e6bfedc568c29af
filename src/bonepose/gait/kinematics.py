"""The lower limb's clinical angles: pelvis, hip, knee, ankle and foot progression, per side, in rad.

Every angle comes as three components, sagittal, frontal and transverse,
positive as gait labs read them on both sides:

==================  ====================  ======================  ==========================
joint               sagittal              frontal                 transverse
==================  ====================  ======================  ==========================
pelvis              anterior tilt         obliquity, this side up  rotation, this side forward
hip                 flexion               adduction               internal rotation
knee                flexion               adduction (varus)       internal rotation
ankle               dorsiflexion          inversion               internal rotation
foot progression    –                     –                       internal (toes in)
==================  ====================  ======================  ==========================

- **Pelvis**, relative to the progression frame (X forward, Y up, Z to
  the right of the walk; :mod:`.progression`): the rotation–obliquity–tilt
  Cardan sequence that Baker (2001), Gait Posture 13:1–6, recommends,
  ``R = Ry(rotation) Rx(obliquity) Rz(tilt)`` in ISB axes. Its tilt is
  about the pelvis's own medio-lateral axis, so it is the tilt a clinician
  reads whatever the pelvis's rotation.
- **Hip and knee**: Grood & Suntay (:mod:`bonepose.angles`).
- **Ankle** (with feet), in the joint coordinate system of Wu et al.
  (2002), J Biomech 35:543–548: ``e1`` the shank's medio-lateral axis
  (dorsi/plantarflexion), ``e3`` the foot's superior axis (internal/external
  rotation), ``e2`` floating (inversion/eversion), the same Z–X–Y sequence
  as the knee's. bonepose's foot frame has X along the heel–toe line, so
  the ankle reads zero when that line is perpendicular to the shank's long
  axis; in standing it reads the heel marker's height above the toe's as
  plantarflexion (Plug-in Gait removes it with a static offset; bonepose
  does not).
- **Foot progression**: the angle in the floor's plane from the direction
  of progression to the foot's long axis (the foot segment's X with feet,
  else the heel-to-toe markers).

Arrays are (N, 3) rad per (joint, side), NaN where a pose is missing.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from bonepose.angles import cardan_yxz, cardan_zxy, grood_suntay
from bonepose.gait.progression import LAB_UP
from bonepose.model import SIDE_SUFFIX, Model, Poses
from bonepose.so3 import cross

Array = NDArray[np.float64]

__all__ = [
    "JOINTS",
    "COMPONENTS",
    "COMPONENT_NAMES",
    "progression_axes",
    "pelvis_angles",
    "ankle_angles",
    "foot_progression",
    "clinical_angles",
]

#: The clinical joints, in report order.
JOINTS = ("pelvis", "hip", "knee", "ankle", "foot_progression")
COMPONENTS = ("sagittal", "frontal", "transverse")
#: What each component of each joint is (None: not defined).
COMPONENT_NAMES: dict[str, tuple[str | None, str | None, str | None]] = {
    "pelvis": ("anterior tilt", "obliquity (up)", "rotation (forward)"),
    "hip": ("flexion", "adduction", "internal rotation"),
    "knee": ("flexion", "adduction", "internal rotation"),
    "ankle": ("dorsiflexion", "inversion", "internal rotation"),
    "foot_progression": (None, None, "internal (toes in)"),
}
_SIGN = {"right": 1.0, "left": -1.0}


def progression_axes(forward: Array, up: tuple[float, float, float] = LAB_UP) -> Array:
    """The progression frame (3, 3) in ISB order: columns forward, up, and right (forward × up)."""
    f = np.asarray(forward, dtype=float)
    u = np.asarray(up, dtype=float)
    return np.stack([f, u, cross(f, u)], axis=-1)


def pelvis_angles(R_pelvis: Array, forward: Array, side: str) -> Array:
    """The pelvis's (tilt, obliquity, rotation) (N, 3) rad for ``side``, from its ISB frames (N, 3, 3) and the direction of progression (3,)."""
    P = progression_axes(forward)
    rot, obl, tilt = np.moveaxis(cardan_yxz(np.einsum("ji,njk->nik", P, R_pelvis)), -1, 0)
    s = _SIGN[side]
    # +tilt about Z lifts the front (posterior tilt); +obliquity about X lowers the right; +rotation about Y brings the right forward
    return np.stack([-tilt, -s * obl, s * rot], axis=-1)


def ankle_angles(R_shank: Array, R_foot: Array, side: str) -> Array:
    """(dorsiflexion, inversion, internal rotation) (N, 3) rad of the foot relative to the shank (ISB frames (N, 3, 3))."""
    s = _SIGN[side]
    return cardan_zxy(R_shank, R_foot) * np.array([1.0, s, s])


def foot_progression(foot_axis: Array, forward: Array, side: str, up: tuple[float, float, float] = LAB_UP) -> Array:
    """The foot progression angle (N,) rad, internal (toes in) positive, from the foot's long axis (N, 3) in the lab."""
    f = np.asarray(forward, dtype=float)
    right = cross(f, np.asarray(up, dtype=float))
    a = np.arctan2(foot_axis @ right, foot_axis @ f)  # toes to the walk's right: + ; internal is toward the midline
    return -_SIGN[side] * a


def clinical_angles(
    model: Model, poses: Poses, forward: Array, toe_heel: dict[str, tuple[Array, Array]] | None = None
) -> dict[tuple[str, str], Array]:
    """Every clinical angle the model has, {(joint, side): (N, 3) rad}; see the module for the components.

    ``toe_heel`` gives each side's toe and heel markers (N, 3) m for the
    foot progression when the model has no feet.
    """
    out: dict[tuple[str, str], Array] = {}
    names = model.names
    n = poses.n_frames
    sides = [s for s in ("right", "left") if f"thigh{'_r' if s == 'right' else '_l'}" in names]
    for side in sides:
        out[("pelvis", side)] = pelvis_angles(poses.R[:, 0], forward, side)
    for j in model.joint_list():
        if j.kind in ("hip", "knee"):
            out[(j.kind, j.side)] = grood_suntay(poses.R[:, j.parent], poses.R[:, j.child], joint=j.kind, side=j.side)
        elif j.kind == "ankle":
            out[("ankle", j.side)] = ankle_angles(poses.R[:, j.parent], poses.R[:, j.child], j.side)
    for side in sides:
        sfx = SIDE_SUFFIX[side]
        axis = None
        if f"foot{sfx}" in names:
            axis = poses.R[:, names.index(f"foot{sfx}"), :, 0]
        elif toe_heel is not None and side in toe_heel:
            toe, heel = toe_heel[side]
            axis = toe - heel
        if axis is not None:
            fp = np.full((n, 3), np.nan)
            fp[:, 2] = foot_progression(axis, forward, side)
            out[("foot_progression", side)] = fp
    return out
