"""Peer models generated from a bonepose :class:`~bonepose.model.Model`, never by hand.

Both OpenSim and biorbd parameterise a ball joint by body-fixed X–Y–Z Euler
angles, ``R = Rx(a) Ry(b) Rz(c)``, child-to-parent, with the child frame at
the joint centre and aligned with the parent's at zero; the root is a free
joint whose translation is the root origin in the lab. With that, our
:class:`~bonepose.model.Coordinates` map one to one onto the peers'
generalised coordinates, and every marker sits at its bonepose local
position. ``tests/peers/test_solvers.py`` pins that forward kinematics agree to
1e-9 m.

Coordinate layouts (per frame, rad and m):

- OpenSim: ``root_rx, root_ry, root_rz, root_tx, root_ty, root_tz``, then
  ``<joint>_rx, <joint>_ry, <joint>_rz`` per joint in model order.
- biorbd: ``<root>_TransX..Z, <root>_RotX..Z``, then ``<segment>_RotX..Z``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from bonepose._shared.atomic import atomic_path, atomic_write_text
from bonepose.exceptions import InputError
from bonepose.model import Coordinates, Model
from bonepose.peers.deps import require

Array = NDArray[np.float64]

__all__ = [
    "check_supported",
    "to_vector",
    "from_vector",
    "opensim_coordinate_names",
    "write_osim",
    "write_biomod",
    "build_osim",
    "euler_xyz",
    "matrix_xyz",
]

#: Mass (kg) and principal inertia (kg m²) given to every body: IK never uses them.
_MASS_KG = 1.0
_INERTIA_KG_M2 = 0.01


def check_supported(model: Model) -> None:
    """The peers take a free root and ball joints; a hinge has no one-to-one map here."""

    for i, s in enumerate(model.segments):
        kind = s.joint.kind
        if (i == 0 and kind != "free") or (i > 0 and kind != "ball"):
            raise InputError(
                model.meta.get("source", "model"),
                f"joint {s.joint_name}",
                f"is a {kind} joint; the peer models take a free root and ball joints only",
            )


def euler_xyz(R: Array) -> Array:
    from scipy.spatial.transform import Rotation  # scipy's submodule on first use: start-up does not pay for it

    shape = R.shape[:-2]
    return Rotation.from_matrix(R.reshape(-1, 3, 3)).as_euler("XYZ").reshape(*shape, 3)


def matrix_xyz(e: Array) -> Array:
    from scipy.spatial.transform import Rotation  # scipy's submodule on first use: start-up does not pay for it

    shape = e.shape[:-1]
    return Rotation.from_euler("XYZ", e.reshape(-1, 3)).as_matrix().reshape(*shape, 3, 3)


def to_vector(model: Model, q: Coordinates, layout: str) -> Array:
    """Our coordinates as the peer's (N, 3 + 3S) generalised coordinates (rad, m)."""
    check_supported(model)
    e = euler_xyz(q.rotations)  # (N, S, 3)
    if layout == "opensim":
        return np.concatenate([e[:, 0], q.root_position, e[:, 1:].reshape(len(e), -1)], axis=1)
    if layout == "biorbd":
        return np.concatenate([q.root_position, e.reshape(len(e), -1)], axis=1)
    raise ValueError(f"unknown layout {layout!r}; expected opensim or biorbd")


def from_vector(model: Model, v: Array, layout: str) -> Coordinates:
    """The inverse of :func:`to_vector`: (N, 3 + 3S) peer coordinates to ours."""
    check_supported(model)
    v = np.asarray(v, dtype=float)
    S = model.n_segments
    if v.ndim != 2 or v.shape[1] != 3 + 3 * S:
        raise ValueError(f"peer coordinates must have shape (N, {3 + 3 * S}), got {v.shape}")
    if layout == "opensim":
        root, e = v[:, 3:6], np.concatenate([v[:, 0:3], v[:, 6:]], axis=1)
    elif layout == "biorbd":
        root, e = v[:, 0:3], v[:, 3:]
    else:
        raise ValueError(f"unknown layout {layout!r}; expected opensim or biorbd")
    return Coordinates(root_position=root.copy(), rotations=matrix_xyz(e.reshape(len(v), S, 3)))


def opensim_coordinate_names(model: Model) -> list[str]:
    """OpenSim coordinate names in the order of :func:`to_vector`'s ``opensim`` layout."""
    root = model.segments[0].joint_name
    names = [f"{root}_r{a}" for a in "xyz"] + [f"{root}_t{a}" for a in "xyz"]
    for s in model.segments[1:]:
        names += [f"{s.joint_name}_r{a}" for a in "xyz"]
    return names


def build_osim(model: Model) -> Any:
    """An ``opensim.Model`` with our segments, ball joints and markers (needs the peers extra)."""

    osim = require("opensim")

    check_supported(model)
    om = osim.Model()
    om.setName(str(model.meta.get("subject", "bonepose")))
    om.set_gravity(osim.Vec3(0.0, -9.80665, 0.0))
    bodies = {}
    names = iter(opensim_coordinate_names(model))
    for s in model.segments:
        body = osim.Body(s.name, _MASS_KG, osim.Vec3(0.0), osim.Inertia(_INERTIA_KG_M2, _INERTIA_KG_M2, _INERTIA_KG_M2))
        om.addBody(body)
        bodies[s.name] = body
        zero = osim.Vec3(0.0)
        if s.parent is None:
            joint = osim.FreeJoint(s.joint_name, om.getGround(), zero, zero, body, zero, zero)
        else:
            c = osim.Vec3(*map(float, s.joint_centre))
            joint = osim.BallJoint(s.joint_name, bodies[s.parent], c, zero, body, zero, zero)
        om.addJoint(joint)
        for k in range(joint.numCoordinates()):
            coord = joint.upd_coordinates(k)
            coord.setName(next(names))
            coord.set_clamped(False)
            if coord.getMotionType() == 1:  # rotational: no range limits
                coord.setRangeMin(-4 * np.pi)
                coord.setRangeMax(4 * np.pi)
            else:
                coord.setRangeMin(-100.0)
                coord.setRangeMax(100.0)
        for label, xyz in zip(s.markers, s.marker_local, strict=True):
            om.addMarker(osim.Marker(label, body, osim.Vec3(*map(float, xyz))))
    om.finalizeConnections()
    return om


def write_osim(model: Model, path: str | Path) -> None:
    """Write :func:`build_osim`'s model as an ``.osim`` file (atomically)."""
    om = build_osim(model)
    path = Path(path)
    with atomic_path(path) as tmp:
        om.printToXML(str(tmp))


def biomod_text(model: Model) -> str:
    """The ``.bioMod`` text of our model: the same segments, joints and markers."""
    check_supported(model)

    def v(x: Any) -> str:
        return " ".join(repr(float(a)) for a in x)

    lines = ["version 4", "", f"// generated by bonepose from model {model.meta.get('subject', '')}".rstrip(), ""]
    for s in model.segments:
        lines += [
            f"segment {s.name}",
            f"    parent {'base' if s.parent is None else s.parent}",
            "    RTinMatrix 0",
            f"    RT 0 0 0 xyz {v(s.joint_centre)}",
        ]
        if s.parent is None:
            lines.append("    translations xyz")
        lines += [
            "    rotations xyz",
            f"    mass {_MASS_KG!r}",
            "    com 0 0 0",
            "    inertia",
            f"        {_INERTIA_KG_M2!r} 0 0",
            f"        0 {_INERTIA_KG_M2!r} 0",
            f"        0 0 {_INERTIA_KG_M2!r}",
            "endsegment",
            "",
        ]
        for label, xyz in zip(s.markers, s.marker_local, strict=True):
            lines += [
                f"marker {label}",
                f"    parent {s.name}",
                f"    position {v(xyz)}",
                "    technical 1",
                "endmarker",
                "",
            ]
    return "\n".join(lines)


def write_biomod(model: Model, path: str | Path) -> None:
    """Write :func:`biomod_text` (atomically)."""
    atomic_write_text(path, biomod_text(model))
