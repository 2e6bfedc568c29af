"""Forward kinematics of an OpenSim model (:mod:`.model`), batched over frames.

Each joint's child body is placed from its parent body, joints parents first:
``T_ground_child = T_ground_parent · T_parent_F · X_FM(q) · T_child_M⁻¹``, where ``X_FM`` turns about the joint's
rotation axes in order, each about the frame the one before left (body-fixed), then moves along its translation axes
in F. Coordinates are in the model's units (rad, m); the couplers are the caller's (:meth:`OsimModel.couple`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from bonepose.osim.model import GROUND, Axis, Joint, OsimModel

__all__ = ["BodyPoses", "axis_rotation", "forward", "marker_positions", "mobilizer"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class BodyPoses:
    """Each body's pose in ground over frames: ``R[name]`` (N, 3, 3), ``p[name]`` (N, 3) m (the body's origin)."""

    R: dict[str, Array]
    p: dict[str, Array]


def axis_rotation(axis: Array, angle: Array) -> Array:
    """(N, 3, 3) the rotations by ``angle`` (N,) rad about the unit ``axis`` (3,) (Rodrigues)."""
    c, s = np.cos(angle), np.sin(angle)
    x, y, z = axis
    K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return c[:, None, None] * np.eye(3) + s[:, None, None] * K + (1.0 - c)[:, None, None] * np.outer(axis, axis)[None]


def _axis_value(a: Axis, q: Array) -> Array:
    x = np.zeros(len(q)) if a.coordinate is None else q[:, a.coordinate]
    return a.function.value(x)


def mobilizer(joint: Joint, q: Array) -> tuple[Array, Array]:
    """(R (N, 3, 3), p (N, 3)): the joint's child frame M in its parent frame F at coordinates ``q`` (N, n)."""
    n = len(q)
    R = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
    p = np.zeros((n, 3))
    for a in joint.axes:
        v = _axis_value(a, q)
        if a.rotation:
            R = R @ axis_rotation(a.axis, v)
        else:
            p = p + v[:, None] * a.axis
    return R, p


def forward(model: OsimModel, q: Array) -> BodyPoses:
    """Every body's pose at coordinates ``q`` (N, n_coordinates) (rad, m)."""
    q = np.atleast_2d(np.asarray(q, dtype=np.float64))
    if q.shape[1] != len(model.coordinates):
        raise ValueError(f"q has {q.shape[1]} coordinates; the model has {len(model.coordinates)}")
    n = len(q)
    Rs = {GROUND: np.broadcast_to(np.eye(3), (n, 3, 3))}
    ps = {GROUND: np.zeros((n, 3))}
    for j in model.joints:
        Rm, pm = mobilizer(j, q)
        RP, pP = Rs[j.parent], ps[j.parent]
        RF = RP @ j.parent_R  # the parent frame F in ground
        pF = pP + RP @ j.parent_p
        RM = RF @ Rm
        pM = pF + np.einsum("nij,nj->ni", RF, pm)
        Rc = RM @ j.child_R.T  # the child body: M = body · child offset
        Rs[j.child] = Rc
        ps[j.child] = pM - np.einsum("nij,j->ni", Rc, j.child_p)
    return BodyPoses(R=Rs, p=ps)


def marker_positions(model: OsimModel, q: Array, poses: BodyPoses | None = None) -> Array:
    """(N, n_markers, 3) m: each model marker in ground at coordinates ``q``."""
    poses = forward(model, q) if poses is None else poses
    if not model.markers:
        return np.zeros((len(poses.p[GROUND]), 0, 3))
    return np.stack(
        [poses.p[m.body] + np.einsum("nij,j->ni", poses.R[m.body], m.location_m) for m in model.markers], axis=1
    )
