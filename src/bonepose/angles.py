"""Grood & Suntay (1983) joint angles for the hip and the knee.

With both segment frames ISB-oriented (X anterior, Y superior, Z right),
the joint coordinate system has

- ``e1`` = Z of the proximal segment (medio-lateral): flexion/extension;
- ``e3`` = Y of the distal segment (its long axis): internal/external rotation;
- ``e2`` = e3 × e1 normalised, the floating axis: ab/adduction.

The three rotations about e1, e2 and e3 are those of an intrinsic Z–X–Y
Cardan sequence of the distal frame relative to the proximal one
(``R_prox.T @ R_dist = Rz(a) Rx(b) Ry(c)``), computed here from the axes.

Sign conventions (clinical, the same on both sides):

============  ==========================  ==========================
angle         right side                  left side
============  ==========================  ==========================
hip flexion   +a                          +a
knee flexion  −a (shank swings back)      −a
adduction     +b (distal end medial)      −b
int. rotation +c (anterior turns medial)  −c
============  ==========================  ==========================

So flexion, adduction and internal rotation are positive on both sides.
All angles are in rad.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from bonepose.so3 import cross, exp_so3

if TYPE_CHECKING:  # annotations only: the angles need no model at run time
    from bonepose.model import Model, Poses

Array = NDArray[np.float64]

__all__ = ["grood_suntay", "cardan_zxy", "cardan_yxz", "rotation_from_cardan_zxy", "joint_angles", "COMPONENTS"]

COMPONENTS = ("flexion", "adduction", "rotation")


def cardan_zxy(R_prox: Array, R_dist: Array) -> Array:
    """Raw Grood & Suntay rotations (a, b, c) (…, 3) in rad about e1, e2, e3.

    ``R_prox`` and ``R_dist`` (…, 3, 3) map segment to lab coordinates.
    """
    Rp = np.asarray(R_prox, dtype=float)
    Rd = np.asarray(R_dist, dtype=float)
    e1 = Rp[..., :, 2]
    e3 = Rd[..., :, 1]
    e2 = cross(e3, e1)
    e2 = e2 / np.linalg.norm(e2, axis=-1, keepdims=True)
    xp, yp = Rp[..., :, 0], Rp[..., :, 1]
    xd, zd = Rd[..., :, 0], Rd[..., :, 2]
    dot = lambda u, v: np.einsum("...i,...i->...", u, v)  # noqa: E731
    a = np.arctan2(dot(e2, yp), dot(e2, xp))
    b = np.arcsin(np.clip(dot(e3, e1), -1.0, 1.0))
    c = np.arctan2(dot(zd, e2), dot(xd, e2))
    return np.stack([a, b, c], axis=-1)


def cardan_yxz(R: Array) -> Array:
    """(a, b, c) (…, 3) rad of ``R = Ry(a) Rx(b) Rz(c)``: Plug-in Gait's sequence, and Baker's for the pelvis."""
    b = np.arcsin(np.clip(-R[..., 1, 2], -1.0, 1.0))
    return np.stack([np.arctan2(R[..., 0, 2], R[..., 2, 2]), b, np.arctan2(R[..., 1, 0], R[..., 1, 1])], axis=-1)


def rotation_from_cardan_zxy(abc: Array) -> Array:
    """``Rz(a) Rx(b) Ry(c)`` (…, 3, 3) from (…, 3) rad: the inverse of :func:`cardan_zxy`."""
    abc = np.asarray(abc, dtype=float)
    z = np.zeros(abc.shape[:-1] + (3,))
    ez, ex, ey = z.copy(), z.copy(), z.copy()
    ez[..., 2] = abc[..., 0]
    ex[..., 0] = abc[..., 1]
    ey[..., 1] = abc[..., 2]
    return exp_so3(ez) @ exp_so3(ex) @ exp_so3(ey)


def grood_suntay(R_prox: Array, R_dist: Array, *, joint: str, side: str) -> Array:
    """Clinical (flexion, adduction, internal rotation) (…, 3) in rad.

    ``joint`` is ``"hip"`` or ``"knee"``; ``side`` is ``"right"`` or
    ``"left"``. See the module docstring for the signs.

    Examples
    --------
    A shank turned 30° about the thigh's medio-lateral axis (Z, ISB) reads 30° of knee flexion, the right knee's
    sign positive in flexion:

    >>> import numpy as np
    >>> from bonepose.so3 import exp_so3
    >>> thigh, shank = np.eye(3)[None], exp_so3(np.array([[0.0, 0.0, -np.radians(30.0)]]))
    >>> np.degrees(grood_suntay(thigh, shank, joint="knee", side="right")).round(6) + 0.0
    array([[30.,  0.,  0.]])
    """
    if joint not in ("hip", "knee"):
        raise ValueError(f"joint must be 'hip' or 'knee', got {joint!r}")
    if side not in ("right", "left"):
        raise ValueError(f"side must be 'right' or 'left', got {side!r}")
    abc = cardan_zxy(R_prox, R_dist)
    s = 1.0 if side == "right" else -1.0
    f = 1.0 if joint == "hip" else -1.0
    return abc * np.array([f, s, s])


def joint_angles(model: Model, poses: Poses) -> dict[str, Array]:
    """Clinical angles (N, 3) in rad for every hip and knee of the model.

    Keys are joint names (``hip_r``, ``knee_r``, ...).

    Examples
    --------
    >>> from bonepose.io import read_trc, load_markermap
    >>> from bonepose.calibration.static import calibrate
    >>> model = calibrate(read_trc("resources/opensim_subject01/subject01_static.trc"), load_markermap("src/bonepose/data/markermaps/opensim_gait2354.yaml"))
    >>> walk = read_trc("resources/opensim_subject01/subject01_walk1.trc")
    >>> markers = walk.select(list(model.marker_labels))
    >>> from bonepose.methods import reconstruct
    >>> angles = joint_angles(model, reconstruct("gom", model, markers).poses)
    >>> sorted(angles), angles["knee_r"].shape
    (['hip_r', 'knee_r'], (151, 3))
    """
    out = {}
    for j in model.joint_list():
        if j.kind in ("hip", "knee"):
            out[j.name] = grood_suntay(poses.R[:, j.parent], poses.R[:, j.child], joint=j.kind, side=j.side)
    return out
