"""Multi-link models: segments, joints, generalised coordinates, forward kinematics.

A model is a tree of rigid segments. The root (the pelvis) moves freely
(6 DOF); every other segment hangs from its parent on a joint whose centre is
fixed in both. Segment frames are anatomical (ISB, Wu et al. 2002: X
anterior, Y superior, Z to the right) with their origin at the proximal joint
centre, so a child's origin *is* its joint centre. The root's origin is
mid-ASIS.

Generalised coordinates are stored as :class:`Coordinates`: the root origin
in the lab and, per segment, its rotation relative to its parent (the root's
relative to the lab). A joint type constrains that relative rotation and
says how to move along it (:class:`Joint`), which is all the methods need:
adding a hinge, a universal joint, a foot or the other leg changes the model,
not the methods.

Shapes: N frames, S segments, M markers. Units: m and rad.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Literal, Protocol, get_args

import numpy as np
from numpy.typing import NDArray

from bonepose._shared.atomic import atomic_write_text
from bonepose.so3 import compose, exp_so3, rotate

Array = NDArray[np.float64]

__all__ = [
    "Side",
    "SIDES",
    "sides_of",
    "LEGS",
    "SIDE_SUFFIX",
    "SIDE_PREFIX",
    "SIDE_SIGN",
    "SEGMENT_KINDS",
    "JOINT_KINDS",
    "CENTRE_LABELS",
    "JointInfo",
    "Joint",
    "BallJoint",
    "HingeJoint",
    "FreeJoint",
    "Segment",
    "Model",
    "Coordinates",
    "Poses",
    "joint_from_dict",
]


#: A ``side`` setting: one leg, or both (:func:`sides_of` gives the legs it models).
Side = Literal["right", "left", "both"]
SIDES: tuple[str, ...] = get_args(Side)


def sides_of(side: str) -> tuple[str, ...]:
    """The modelled sides of a ``side`` setting: ``both`` is right and left."""
    if side not in SIDES:
        raise ValueError(f"unknown side {side!r}; expected one of {', '.join(SIDES)}")
    return LEGS if side == "both" else (side,)


#: The two legs, right first: the order of every per-side loop, table and file.
LEGS: tuple[str, str] = ("right", "left")
#: The one side map: each side and the suffix of its segment, joint and point names.
SIDE_SUFFIX: dict[str, str] = {"right": "_r", "left": "_l", "none": ""}
#: Each leg's prefix in Vicon's and Plug-in Gait's labels (``RASI``, ``LHipAngles``).
SIDE_PREFIX: dict[str, str] = {"right": "R", "left": "L"}
#: The sign that mirrors a left-side lateral quantity onto the right's (ISB Z points right).
SIDE_SIGN: dict[str, float] = {"right": 1.0, "left": -1.0}
#: The kinds of segment a model is made of.
SEGMENT_KINDS: tuple[str, ...] = ("pelvis", "thigh", "shank", "foot")
#: The kind of joint above a segment of each kind (the root has none).
JOINT_KINDS: dict[str, str] = {"thigh": "hip", "shank": "knee", "foot": "ankle"}
#: The label of each joint kind's centre in tables and recordings.
CENTRE_LABELS: dict[str, str] = {"hip": "HJC", "knee": "KJC", "ankle": "AJC"}


@dataclass(frozen=True)
class JointInfo:
    """A non-root joint of a model: its name, kind, side and the segments it links.

    Attributes
    ----------
    name : str
        ``hip_r``, ``knee_l`` ...
    kind : str
        ``hip``, ``knee`` or ``ankle`` (:data:`JOINT_KINDS`).
    side : str
        ``right``, ``left`` or ``none``.
    parent, child : int
        Indices of the proximal and distal segments.
    """

    name: str
    kind: str
    side: str
    parent: int
    child: int

    @property
    def centre_label(self) -> str:
        """``HJC_r``, ``KJC_l`` ...: the label of its centre."""
        return CENTRE_LABELS[self.kind] + SIDE_SUFFIX[self.side]


class Joint(Protocol):
    """What a joint type must provide to the methods.

    The relative rotation ``R_rel`` (N, 3, 3) maps child to parent
    coordinates. Moves are left-multiplicative in the parent frame:
    ``R_rel <- exp(sum_k a_k delta_k) R_rel`` with the axes ``a_k`` from
    :meth:`axes`.
    """

    @property
    def kind(self) -> str:
        """``ball``, ``hinge``, ``free`` ...: the joint's type, as its ``to_dict`` names it."""
        ...

    @property
    def n_dof(self) -> int: ...

    def axes(self, R_rel: Array) -> Array:
        """(N, 3, n_dof) rotation axes in the parent frame."""
        ...

    def constant_axes(self) -> Array | None:
        """The (3, n_dof) axes where they do not depend on ``R_rel`` (the compiled GOM kernels need it), else None."""
        ...

    def retract(self, R_rel: Array, delta: Array) -> Array:
        """Move (N, 3, 3) along the joint by ``delta`` (N, n_dof), rad."""
        ...

    def project(self, R_rel: Array) -> Array:
        """The admissible rotation nearest to any (N, 3, 3) rotation."""
        ...

    def to_dict(self) -> dict: ...


@dataclass(frozen=True)
class BallJoint:
    """A ball-and-socket joint: three rotational DOF, any relative rotation."""

    kind: str = "ball"

    @property
    def n_dof(self) -> int:
        return 3

    def axes(self, R_rel: Array) -> Array:
        return np.broadcast_to(np.eye(3), R_rel.shape[:-2] + (3, 3))

    def constant_axes(self) -> Array:
        return np.eye(3)

    def retract(self, R_rel: Array, delta: Array) -> Array:
        return exp_so3(delta) @ R_rel

    def project(self, R_rel: Array) -> Array:
        return np.array(R_rel, dtype=float)

    def to_dict(self) -> dict:
        return {"kind": self.kind}


@dataclass(frozen=True)
class FreeJoint(BallJoint):
    """The root's joint: a ball joint about the lab plus three translations."""

    kind: str = "free"


@dataclass(frozen=True)
class HingeJoint:
    """A hinge: ``R_rel = exp(theta * axis) @ offset``, one DOF.

    ``axis`` is a unit vector in the parent frame; ``offset`` (3, 3) is the
    relative rotation at ``theta = 0``.
    """

    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    offset: tuple[tuple[float, ...], ...] = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    kind: str = "hinge"

    @property
    def n_dof(self) -> int:
        return 1

    def _a(self) -> Array:
        a = np.asarray(self.axis, dtype=float)
        return a / np.linalg.norm(a)

    def axes(self, R_rel: Array) -> Array:
        return np.broadcast_to(self._a()[:, None], R_rel.shape[:-2] + (3, 1))

    def constant_axes(self) -> Array:
        return self._a()[:, None]

    def retract(self, R_rel: Array, delta: Array) -> Array:
        return exp_so3(delta[..., :1] * self._a()) @ R_rel

    def angle(self, R_rel: Array) -> Array:
        """Hinge angle (N,) rad of the admissible rotation nearest ``R_rel``."""
        a = self._a()
        Q = R_rel @ np.asarray(self.offset, dtype=float).T
        vee = np.stack([Q[..., 2, 1] - Q[..., 1, 2], Q[..., 0, 2] - Q[..., 2, 0], Q[..., 1, 0] - Q[..., 0, 1]], -1)
        aQa = np.einsum("i,...ij,j->...", a, Q, a)
        tr = np.trace(Q, axis1=-2, axis2=-1)
        return np.arctan2(vee @ a, tr - aQa)

    def project(self, R_rel: Array) -> Array:
        theta = self.angle(R_rel)
        return exp_so3(theta[..., None] * self._a()) @ np.asarray(self.offset, dtype=float)

    def to_dict(self) -> dict:
        return {"kind": self.kind, "axis": list(self.axis), "offset": [list(r) for r in self.offset]}


def joint_from_dict(d: dict) -> Joint:
    """Rebuild a joint from :meth:`Joint.to_dict`."""
    kind = d.get("kind")
    if kind == "ball":
        return BallJoint()
    if kind == "free":
        return FreeJoint()
    if kind == "hinge":
        return HingeJoint(axis=tuple(d["axis"]), offset=tuple(tuple(r) for r in d["offset"]))
    raise ValueError(f"unknown joint kind {kind!r}; expected one of ball, free, hinge")


@dataclass(frozen=True)
class Segment:
    """One rigid link.

    Attributes
    ----------
    name : str
        ``pelvis``, ``thigh_r``, ``shank_r`` ... (``_l`` on the left).
    parent : str or None
        The parent segment; None for the root.
    joint : Joint
        The joint to the parent (a :class:`FreeJoint` for the root).
    joint_name : str
        The joint's name, e.g. ``hip_r``; the root's is ``root``.
    joint_centre : (3,) array, m
        The joint centre in the *parent's* frame (zeros for the root). In the
        segment's own frame it is the origin.
    markers : tuple of str
        Labels of the segment's cluster markers.
    marker_local : (m, 3) array, m
        Cluster marker positions in the segment frame (the paper's P*_i).
    side : str
        ``right``, ``left`` or ``none``.
    kind : str
        ``pelvis``, ``thigh``, ``shank`` or ``foot`` (:data:`SEGMENT_KINDS`).
    """

    name: str
    parent: str | None
    joint: Joint
    joint_name: str
    joint_centre: Array
    markers: tuple[str, ...]
    marker_local: Array
    side: str = "none"
    kind: str = "pelvis"

    @property
    def joint_kind(self) -> str:
        """The kind of its joint to the parent: ``hip``, ``knee``, ``ankle``, or ``root``."""
        return JOINT_KINDS.get(self.kind, "root")

    def cluster_spread(self) -> Array:
        """The singular values (m) of the cluster's positions about their centroid, largest first: one per marker
        up to three. The second is the cluster's width across its longest line (near 0: the markers are collinear)."""
        return np.linalg.svd(self.marker_local - self.marker_local.mean(axis=0), compute_uv=False)


@dataclass
class Coordinates:
    """Generalised coordinates of a model over N frames.

    Attributes
    ----------
    root_position : (N, 3) array, m
        The root origin in the lab.
    rotations : (N, S, 3, 3) array
        Each segment's rotation relative to its parent (the root's relative to
        the lab), child-to-parent.
    """

    root_position: Array
    rotations: Array

    @property
    def n_frames(self) -> int:
        return self.root_position.shape[0]

    def take(self, idx: NDArray[np.int64] | list[int]) -> Coordinates:
        """The coordinates of the frames ``idx`` only (copies)."""
        return Coordinates(root_position=self.root_position[idx], rotations=self.rotations[idx])

    @staticmethod
    def concatenate(parts: list[Coordinates]) -> Coordinates:
        """The frames of ``parts`` one after another."""
        return Coordinates(
            root_position=np.concatenate([c.root_position for c in parts], axis=0),
            rotations=np.concatenate([c.rotations for c in parts], axis=0),
        )


@dataclass
class Poses:
    """Segment poses over N frames, in the lab.

    Attributes
    ----------
    R : (N, S, 3, 3) array
        Segment-to-lab rotations.
    p : (N, S, 3) array, m
        Segment origins (the proximal joint centres; mid-ASIS for the root).
    segments : tuple of str
        Segment names in model order.
    """

    R: Array
    p: Array
    segments: tuple[str, ...]

    @property
    def n_frames(self) -> int:
        return self.p.shape[0]

    def index(self, segment: str) -> int:
        return self.segments.index(segment)


@dataclass
class Model:
    """A calibrated tree of segments (root first, parents before children).

    Attributes
    ----------
    segments : tuple of Segment
    points : dict
        Named points rigidly attached to a segment, for measures that are not
        joint centres of the model, e.g. ``{"AJC_r": ("shank_r", xyz)}``
        (xyz (3,) in m in the segment frame).
    meta : dict
        Free-form provenance (subject, static file, marker map).
    """

    segments: tuple[Segment, ...]
    points: dict[str, tuple[str, Array]] = field(default_factory=dict)
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        names = [s.name for s in self.segments]
        if len(set(names)) != len(names):
            raise ValueError(f"duplicate segment names in {names}")
        if self.segments[0].parent is not None:
            raise ValueError("the first segment must be the root (no parent)")
        for i, s in enumerate(self.segments[1:], start=1):
            if s.parent not in names[:i]:
                raise ValueError(f"segment {s.name!r}: parent {s.parent!r} must come before it")
        for s in self.segments:
            if s.kind not in SEGMENT_KINDS:
                raise ValueError(f"segment {s.name!r}: kind {s.kind!r} is not one of {', '.join(SEGMENT_KINDS)}")
            if s.side not in SIDE_SUFFIX:
                raise ValueError(f"segment {s.name!r}: side {s.side!r} is not one of {', '.join(SIDE_SUFFIX)}")

    # ---- structure -------------------------------------------------------
    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.segments)

    @property
    def n_segments(self) -> int:
        return len(self.segments)

    def segment(self, name: str) -> Segment:
        return self.segments[self.names.index(name)]

    def parent_index(self) -> list[int]:
        """Index of each segment's parent (-1 for the root)."""
        names = self.names
        return [-1 if s.parent is None else names.index(s.parent) for s in self.segments]

    def subtree(self, i: int) -> list[int]:
        """Indices of segment ``i`` and all its descendants."""
        par = self.parent_index()
        out = [i]
        for j in range(i + 1, self.n_segments):
            if par[j] in out:
                out.append(j)
        return out

    @property
    def marker_labels(self) -> tuple[str, ...]:
        """All cluster markers, segment by segment (the order of P)."""
        return tuple(m for s in self.segments for m in s.markers)

    @property
    def marker_segment(self) -> NDArray[np.int64]:
        """(M,) index of the segment carrying each marker."""
        return np.array([i for i, s in enumerate(self.segments) for _ in s.markers], dtype=np.int64)

    @property
    def marker_local(self) -> Array:
        """(M, 3) marker positions in their segment frames, m."""
        return np.concatenate([s.marker_local for s in self.segments], axis=0)

    @property
    def n_dof(self) -> int:
        return 3 + sum(s.joint.n_dof for s in self.segments)

    def joints(self) -> list[tuple[str, int, int]]:
        """(joint name, parent index, child index) for every non-root joint."""
        par = self.parent_index()
        return [(s.joint_name, par[i], i) for i, s in enumerate(self.segments) if par[i] >= 0]

    def joint_list(self) -> list[JointInfo]:
        """Every non-root joint with its kind and side, in model order."""
        par = self.parent_index()
        return [
            JointInfo(s.joint_name, s.joint_kind, s.side, par[i], i) for i, s in enumerate(self.segments) if par[i] >= 0
        ]

    def joint_map(self) -> dict[str, JointInfo]:
        """:meth:`joint_list` by joint name."""
        return {j.name: j for j in self.joint_list()}

    # ---- kinematics ------------------------------------------------------
    def forward(self, q: Coordinates) -> Poses:
        """Segment poses from generalised coordinates (batched over frames)."""
        n = q.n_frames
        S = self.n_segments
        R = np.empty((n, S, 3, 3))
        p = np.empty((n, S, 3))
        par = self.parent_index()
        R[:, 0] = q.rotations[:, 0]
        p[:, 0] = q.root_position
        for i in range(1, S):
            j = par[i]
            R[:, i] = compose(R[:, j], q.rotations[:, i])
            p[:, i] = p[:, j] + rotate(R[:, j], self.segments[i].joint_centre)
        return Poses(R=R, p=p, segments=self.names)

    def coordinates(self, poses: Poses, project: bool = True) -> Coordinates:
        """Generalised coordinates whose rotations reproduce ``poses``'.

        The joint centres are taken from the model, so positions other than
        the root's are not used: this is the top-down application of segment
        rotations (the paper's TA). With ``project`` each relative rotation is
        replaced by the nearest one its joint admits.
        """
        par = self.parent_index()
        rot = np.empty_like(poses.R)
        rot[:, 0] = poses.R[:, 0]
        for i in range(1, self.n_segments):
            rel = compose(np.swapaxes(poses.R[:, par[i]], -1, -2), poses.R[:, i])
            rot[:, i] = self.segments[i].joint.project(rel) if project else rel
        return Coordinates(root_position=poses.p[:, 0].copy(), rotations=rot)

    def markers(self, poses: Poses) -> Array:
        """(N, M, 3) model-determined marker positions P'(xi), m."""
        seg = self.marker_segment
        return np.einsum("nmij,mj->nmi", poses.R[:, seg], self.marker_local) + poses.p[:, seg]

    def point(self, poses: Poses, name: str) -> Array:
        """(N, 3) lab position of a named point of :attr:`points`."""
        seg, xyz = self.points[name]
        i = self.names.index(seg)
        return poses.R[:, i] @ np.asarray(xyz) + poses.p[:, i]

    # ---- serialisation ---------------------------------------------------
    def to_dict(self) -> dict:
        return {
            "format": "bonepose.model/1",
            "units": "m",
            "frames": "ISB (X anterior, Y superior, Z right); origin at the proximal joint centre",
            "segments": [
                {
                    "name": s.name,
                    "parent": s.parent,
                    "kind": s.kind,
                    "side": s.side,
                    "joint": {"name": s.joint_name, **s.joint.to_dict()},
                    "joint_centre_in_parent_m": [float(x) for x in s.joint_centre],
                    "markers": {
                        lab: [float(x) for x in xyz] for lab, xyz in zip(s.markers, s.marker_local, strict=True)
                    },
                }
                for s in self.segments
            ],
            "points": {k: {"segment": seg, "xyz_m": [float(x) for x in xyz]} for k, (seg, xyz) in self.points.items()},
            "meta": self.meta,
        }

    @classmethod
    def from_dict(cls, d: dict) -> Model:
        if d.get("format") != "bonepose.model/1":
            raise ValueError(f"not a bonepose model: format is {d.get('format')!r}, expected 'bonepose.model/1'")
        segs = []
        for s in d["segments"]:
            if "kind" not in s:
                raise ValueError(
                    f"segment {s.get('name')!r} has no kind: the model was written by an older bonepose; calibrate again"
                )
            j = dict(s["joint"])
            jname = j.pop("name")
            segs.append(
                Segment(
                    name=s["name"],
                    parent=s["parent"],
                    joint=joint_from_dict(j),
                    joint_name=jname,
                    joint_centre=np.asarray(s["joint_centre_in_parent_m"], dtype=float),
                    markers=tuple(s["markers"]),
                    marker_local=np.asarray(list(s["markers"].values()), dtype=float).reshape(-1, 3),
                    side=s.get("side", "none"),
                    kind=s["kind"],
                )
            )
        pts = {k: (v["segment"], np.asarray(v["xyz_m"], dtype=float)) for k, v in d.get("points", {}).items()}
        return cls(segments=tuple(segs), points=pts, meta=d.get("meta", {}))

    def save(self, path: str | Path) -> None:

        atomic_write_text(path, json.dumps(self.to_dict(), indent=2, sort_keys=False) + "\n")

    @classmethod
    def load(cls, path: str | Path) -> Model:
        with open(path, encoding="utf-8") as f:
            return cls.from_dict(json.load(f))

    def with_joint(self, segment: str, joint: Joint) -> Model:
        """A copy with one segment's joint replaced (e.g. a hinge knee)."""
        segs = tuple(replace(s, joint=joint) if s.name == segment else s for s in self.segments)
        return Model(segments=segs, points=dict(self.points), meta=dict(self.meta))
