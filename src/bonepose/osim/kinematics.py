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

__all__ = [
    "BodyPoses",
    "axis_rotation",
    "forward",
    "marker_jacobian",
    "marker_positions",
    "markers_below",
    "mobilizer",
]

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
    R, p, _ = _mobilizer(joint, q)
    return R, p


def _mobilizer(joint: Joint, q: Array) -> tuple[Array, Array, list[Array]]:
    """The mobilizer, and each axis's direction in F as the axes are applied (N, 3): a rotation axis turned by the
    rotations before it, a translation axis as given."""
    n = len(q)
    R = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
    p = np.zeros((n, 3))
    dirs = []
    for a in joint.axes:
        v = _axis_value(a, q)
        if a.rotation:
            dirs.append(R @ a.axis)
            R = R @ axis_rotation(a.axis, v)
        else:
            dirs.append(np.broadcast_to(a.axis, (n, 3)))
            p = p + v[:, None] * a.axis
    return R, p, dirs


@dataclass(frozen=True)
class _JointState:
    """One joint over frames: the child frame's origin in ground (N, 3) and each axis's direction in ground (N, 3)."""

    origin: Array
    axes: list[Array]


def _forward(model: OsimModel, q: Array) -> tuple[BodyPoses, list[_JointState]]:
    q = np.atleast_2d(np.asarray(q, dtype=np.float64))
    if q.shape[1] != len(model.coordinates):
        raise ValueError(f"q has {q.shape[1]} coordinates; the model has {len(model.coordinates)}")
    n = len(q)
    Rs = {GROUND: np.broadcast_to(np.eye(3), (n, 3, 3))}
    ps = {GROUND: np.zeros((n, 3))}
    states = []
    for j in model.joints:
        Rm, pm, dirs = _mobilizer(j, q)
        RP, pP = Rs[j.parent], ps[j.parent]
        RF = RP @ j.parent_R  # the parent frame F in ground
        pF = pP + RP @ j.parent_p
        RM = RF @ Rm
        pM = pF + np.einsum("nij,nj->ni", RF, pm)
        Rc = RM @ j.child_R.T  # the child body: M = body · child offset
        Rs[j.child] = Rc
        ps[j.child] = pM - np.einsum("nij,j->ni", Rc, j.child_p)
        states.append(_JointState(pM, [np.einsum("nij,nj->ni", RF, d) for d in dirs]))
    return BodyPoses(R=Rs, p=ps), states


def forward(model: OsimModel, q: Array) -> BodyPoses:
    """Every body's pose at coordinates ``q`` (N, n_coordinates) (rad, m)."""
    return _forward(model, q)[0]


def marker_jacobian(model: OsimModel, q: Array) -> tuple[Array, Array]:
    """(markers (N, M, 3) m, their derivatives (N, M, 3, n_coordinates)) at ``q``, each coordinate moved alone (the
    couplers are the caller's chain rule). A rotation axis turns the markers below it about the axis through the
    child frame's origin, ``dx/dθ = u × (x − o)``; a translation axis moves them along it; each times the axis
    function's derivative."""
    q = np.atleast_2d(np.asarray(q, dtype=np.float64))
    poses, states = _forward(model, q)
    x = marker_positions(model, q, poses)
    n, nm = x.shape[:2]
    J = np.zeros((n, nm, 3, len(model.coordinates)))
    below = markers_below(model)
    for j, st in zip(model.joints, states, strict=True):
        idx = below[j.name]
        if not idx:
            continue
        for a, u in zip(j.axes, st.axes, strict=True):
            if a.coordinate is None:
                continue
            df = a.function.derivative(q[:, a.coordinate])
            if a.rotation:
                d = np.cross(u[:, None, :], x[:, idx] - st.origin[:, None, :])
            else:
                d = np.broadcast_to(u[:, None, :], (n, len(idx), 3))
            Jk = J[..., a.coordinate]  # a view
            Jk[:, idx] += df[:, None, None] * d
    return x, J


def markers_below(model: OsimModel) -> dict[str, list[int]]:
    """Each joint's markers: those on its child body and on every body below it."""
    children: dict[str, list[str]] = {}
    for j in model.joints:
        children.setdefault(j.parent, []).append(j.child)
    on: dict[str, list[int]] = {}
    for k, m in enumerate(model.markers):
        on.setdefault(m.body, []).append(k)

    def subtree(body: str) -> list[int]:
        out = list(on.get(body, []))
        for c in children.get(body, []):
            out += subtree(c)
        return out

    return {j.name: sorted(subtree(j.child)) for j in model.joints}


def marker_positions(model: OsimModel, q: Array, poses: BodyPoses | None = None) -> Array:
    """(N, n_markers, 3) m: each model marker in ground at coordinates ``q``."""
    poses = forward(model, q) if poses is None else poses
    if not model.markers:
        return np.zeros((len(poses.p[GROUND]), 0, 3))
    return np.stack(
        [poses.p[m.body] + np.einsum("nij,j->ni", poses.R[m.body], m.location_m) for m in model.markers], axis=1
    )
