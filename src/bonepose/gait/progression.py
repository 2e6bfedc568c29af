"""The direction of progression: the horizontal lab axis the subject walks along.

As Plug-in Gait takes it, the direction is the horizontal lab axis (±X or
±Z in bonepose's Y-up lab) nearest the pelvis's travel from its first to its
last frame; on a treadmill, where the pelvis travels less than
:data:`MIN_TRAVEL_M`, the axis nearest the direction the pelvis faces on
average. A lab whose walkway is not along a lab axis gives the direction
(:func:`parse_direction`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from bonepose.exceptions import InputError

Array = NDArray[np.float64]

__all__ = ["LAB_UP", "MIN_TRAVEL_M", "DIRECTIONS", "progression_direction", "parse_direction"]

#: bonepose's lab vertical (Y up).
LAB_UP = (0.0, 1.0, 0.0)
#: The least horizontal travel of the pelvis (m) from which the direction of progression is taken; below it, the pelvis's facing.
MIN_TRAVEL_M = 0.5
#: The directions a user may give, by name.
DIRECTIONS = {"+x": (1.0, 0.0, 0.0), "-x": (-1.0, 0.0, 0.0), "+z": (0.0, 0.0, 1.0), "-z": (0.0, 0.0, -1.0)}


def progression_direction(origin_m: Array, facing: Array, up: tuple[float, float, float] = LAB_UP) -> Array:
    """The forward direction (3,), a unit horizontal lab axis, from the pelvis's origins (N, 3) m and its anterior axes (N, 3).

    Frames with NaN are left out; with no finite frame it is a ValueError.
    """
    upv = np.asarray(up, dtype=float)
    ok = np.flatnonzero(np.all(np.isfinite(origin_m), axis=1) & np.all(np.isfinite(facing), axis=1))
    if ok.size == 0:
        raise ValueError("no frame has the pelvis")
    travel = origin_m[ok[-1]] - origin_m[ok[0]]
    travel = travel - np.dot(travel, upv) * upv
    if np.linalg.norm(travel) < MIN_TRAVEL_M:
        travel = np.mean(facing[ok], axis=0)
        travel = travel - np.dot(travel, upv) * upv
    axes = [a for a in np.eye(3) if abs(float(np.dot(a, upv))) < 0.5]
    return max(
        ((abs(float(np.dot(a, travel))), a * np.sign(float(np.dot(a, travel)))) for a in axes), key=lambda t: t[0]
    )[1]


def parse_direction(text: str) -> Array:
    """A given direction of progression, ``+x``, ``-x``, ``+z`` or ``-z`` (bonepose's lab, Y up), as a unit vector (3,)."""
    key = text.strip().lower()
    if key not in DIRECTIONS:
        raise InputError(
            None, "--progression", f"expected one of {', '.join(DIRECTIONS)} (bonepose's lab, Y up), got {text!r}"
        )
    return np.asarray(DIRECTIONS[key])
