"""OpenSim 4 models (``.osim``) read without OpenSim: bodies, frames, joints, coordinates, markers and couplers.

What is read, as OpenSim defines it:

- **Frames.** Ground, each ``Body``, and each ``PhysicalOffsetFrame`` (in a joint's ``frames``, a body's or the
  model's ``components``), with its parent by socket path (absolute, ``/bodyset/femur_r``, or relative to its owner,
  ``femur_r_offset``, ``../../bodyset/pelvis``), its ``translation`` in the parent and its ``orientation`` as
  body-fixed X-Y-Z angles (rad). A frame's pose on its body is the chain of offsets down to the body.
- **Joints.** Each joint moves its child frame (M) in its parent frame (F) by rotations about up to three unit axes,
  each turning about the axis of the frame left by the one before (body-fixed), then translations along up to three
  axes of F: the mobilizer transform ``X_FM``. ``CustomJoint`` gives the six ``TransformAxis`` of its
  ``SpatialTransform``, each a function (:mod:`.functions`) of at most one coordinate; the other types are the same
  with fixed axes: ``PinJoint`` (rotation about Z), ``SliderJoint`` (translation along X), ``UniversalJoint`` (X then Y),
  ``BallJoint`` and ``GimbalJoint`` (X, Y, Z), ``PlanarJoint`` (rotation about Z, then translations along X and Y),
  ``FreeJoint`` (rotations about X, Y, Z, then translations along X, Y, Z), ``WeldJoint`` (none).
- **Coordinates**, in OpenSim's order (the joints', each joint's in the order its axes use them): default value,
  range, clamped, locked, and the motion type OpenSim gives them (rotational or translational where an axis takes
  the coordinate itself, coupled where every axis takes a function of it). Rotations in rad, translations in m.
- **Markers**: each on its frame's body, its location brought onto the body.
- **Coordinate couplers** (``CoordinateCouplerConstraint``, enforced): ``dependent = scale_factor · f(independent)``.

Anything else that moves a body (another joint type, another constraint, a function of two coordinates, an OpenSim 3
file) is refused in one line that names it, its place in the file and what is read instead; never approximated.
Geometry, forces, wrap objects and contact geometry do not move a body and are ignored.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from bonepose.exceptions import InputError
from bonepose.osim.functions import Constant, Function, Linear, Multiplier, PiecewiseLinear, Polynomial, Spline

__all__ = [
    "GROUND",
    "JOINT_TYPES",
    "Axis",
    "Body",
    "Coordinate",
    "Coupler",
    "Joint",
    "Marker",
    "OsimModel",
    "body_fixed_xyz",
    "parse_xml",
    "read_osim",
]

Array = NDArray[np.float64]
Motion = Literal["rotational", "translational", "coupled"]

#: The ground's name, as a body of the model's tree.
GROUND = "ground"

_X, _Y, _Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
#: The joint types read, and each one's axes other than CustomJoint's: (rotation?, axis) in the order applied, the
#: joint's coordinates taken one per axis in their listed order.
JOINT_TYPES: dict[str, tuple[tuple[bool, tuple[float, float, float]], ...]] = {
    "CustomJoint": (),
    "PinJoint": ((True, _Z),),
    "SliderJoint": ((False, _X),),
    "UniversalJoint": ((True, _X), (True, _Y)),
    "BallJoint": ((True, _X), (True, _Y), (True, _Z)),
    "GimbalJoint": ((True, _X), (True, _Y), (True, _Z)),
    "PlanarJoint": ((True, _Z), (False, _X), (False, _Y)),
    "FreeJoint": ((True, _X), (True, _Y), (True, _Z), (False, _X), (False, _Y), (False, _Z)),
    "WeldJoint": (),
}

_FUNCTIONS = ("Constant", "LinearFunction", "SimmSpline", "NaturalCubicSpline", "PiecewiseLinearFunction",
              "PolynomialFunction", "MultiplierFunction")  # fmt: skip


@dataclass(frozen=True)
class Body:
    """A body: mass (kg), centre of mass (3,) m in its frame, inertia (xx, yy, zz, xy, xz, yz) kg m² about it."""

    name: str
    mass_kg: float
    com_m: Array
    inertia_kg_m2: Array


@dataclass(frozen=True)
class Coordinate:
    name: str
    joint: str
    motion: Motion
    default: float
    range: tuple[float, float]
    clamped: bool
    locked: bool


@dataclass(frozen=True)
class Axis:
    """One axis of a joint's mobilizer: a rotation (rad) about, or a translation (m) along, the unit ``axis`` by
    ``function(q[coordinate])`` (``coordinate`` None: the function's constant value)."""

    rotation: bool
    axis: Array
    coordinate: int | None
    function: Function


@dataclass(frozen=True)
class Joint:
    """A joint: its parent and child bodies, the pose (R (3, 3), p (3,) m) of its parent frame F on the parent body and
    of its child frame M on the child body, and its axes (rotations first, in order)."""

    name: str
    kind: str
    parent: str
    child: str
    parent_R: Array
    parent_p: Array
    child_R: Array
    child_p: Array
    axes: tuple[Axis, ...]


@dataclass(frozen=True)
class Marker:
    """A marker fixed on ``body`` at ``location_m`` (3,) in the body's frame."""

    name: str
    body: str
    location_m: Array


@dataclass(frozen=True)
class Coupler:
    """``q[dependent] = scale · function(q[independent])``."""

    name: str
    dependent: int
    independent: int
    function: Function
    scale: float


@dataclass(frozen=True)
class OsimModel:
    """An OpenSim model's kinematic tree: joints ordered parents first, coordinates in OpenSim's order."""

    name: str
    source: str
    bodies: tuple[Body, ...]
    joints: tuple[Joint, ...]
    coordinates: tuple[Coordinate, ...]
    markers: tuple[Marker, ...]
    couplers: tuple[Coupler, ...]
    gravity_m_s2: Array

    @property
    def coordinate_names(self) -> list[str]:
        return [c.name for c in self.coordinates]

    @property
    def marker_names(self) -> list[str]:
        return [m.name for m in self.markers]

    @property
    def body_names(self) -> list[str]:
        return [b.name for b in self.bodies]

    def default_coordinates(self) -> Array:
        """(n_coordinates,) each coordinate's default value, the couplers applied."""
        q = np.array([c.default for c in self.coordinates])
        return self.couple(q[None])[0]

    def couple(self, q: Array) -> Array:
        """``q`` (N, n_coordinates) with each coupler's dependent coordinate set from its independent one."""
        q = np.array(q, dtype=np.float64)
        for c in self.couplers:
            q[:, c.dependent] = c.scale * c.function.value(q[:, c.independent])
        return q


def body_fixed_xyz(angles: Array) -> Array:
    """(3, 3) the rotation of body-fixed X-Y-Z angles (rad): Rx(a) Ry(b) Rz(c)."""
    a, b, c = (float(v) for v in angles)
    ca, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]])
    ry = np.array([[cb, 0.0, sb], [0.0, 1.0, 0.0], [-sb, 0.0, cb]])
    rz = np.array([[cc, -sc, 0.0], [sc, cc, 0.0], [0.0, 0.0, 1.0]])
    return rx @ ry @ rz


class _Reader:
    """One file's parse: component paths, frames, and the errors that name them."""

    def __init__(self, path: Path, root: ET.Element) -> None:
        self.path = path
        self.parent: dict[ET.Element, ET.Element] = {c: p for p in root.iter() for c in p}
        self.model = root.find("Model")
        if self.model is None:
            raise InputError(path, "OpenSimDocument", "no <Model> element: expected an OpenSim model (.osim)")

    def where(self, el: ET.Element) -> str:
        """The element's component path (``/jointset/hip_r/rotation1``), for errors."""
        names = []
        e: ET.Element | None = el
        while e is not None and e is not self.model:
            if "name" in e.attrib:
                names.append(e.attrib["name"])
            e = self.parent.get(e)
        return "/" + "/".join(reversed(names)) if names else f"<{el.tag}>"

    def fail(self, el: ET.Element, problem: str) -> InputError:
        return InputError(self.path, self.where(el), problem)

    def text(self, el: ET.Element, tag: str, default: str | None = None) -> str:
        child = el.find(tag)
        if child is None or child.text is None:
            if default is not None:
                return default
            raise self.fail(el, f"no <{tag}>: expected one")
        return child.text.strip()

    def numbers(self, el: ET.Element, tag: str, n: int | None = None, default: str | None = None) -> Array:
        raw = self.text(el, tag, default)
        try:
            v = np.array([float(s) for s in raw.split()], dtype=np.float64)
        except ValueError:
            raise self.fail(el, f"<{tag}> {raw[:60]!r}: expected numbers") from None
        if (n is not None and len(v) != n) or not np.all(np.isfinite(v)):
            raise self.fail(el, f"<{tag}> {raw[:60]!r}: expected {n or 'some'} finite numbers")
        return v

    def flag(self, el: ET.Element, tag: str, default: bool) -> bool:
        raw = self.text(el, tag, "true" if default else "false").lower()
        if raw not in ("true", "false", "1", "0"):
            raise self.fail(el, f"<{tag}> {raw!r}: expected true or false")
        return raw in ("true", "1")


def _function(r: _Reader, el: ET.Element) -> Function:
    """The function element ``el`` (``<SimmSpline>`` …)."""
    tag = el.tag
    if tag == "Constant":
        return Constant(float(r.numbers(el, "value", 1)[0]))
    if tag == "LinearFunction":
        slope, intercept = r.numbers(el, "coefficients", 2)
        return Linear(float(slope), float(intercept))
    if tag == "PolynomialFunction":
        return Polynomial(tuple(float(v) for v in r.numbers(el, "coefficients")))
    if tag == "MultiplierFunction":
        inner = _function_in(r, el, "function")
        return Multiplier(inner, float(r.numbers(el, "scale", 1, default="1")[0]))
    if tag in ("SimmSpline", "NaturalCubicSpline", "PiecewiseLinearFunction"):
        x, y = r.numbers(el, "x"), r.numbers(el, "y")
        if len(x) != len(y) or len(x) < 2:
            raise r.fail(el, f"{tag} with {len(x)} x and {len(y)} y values: expected as many of each, at least 2")
        if np.any(np.diff(x) <= 0):
            raise r.fail(el, f"{tag}'s x values do not increase: expected increasing knots")
        if tag == "PiecewiseLinearFunction":
            return PiecewiseLinear(tuple(x.tolist()), tuple(y.tolist()))
        return Spline(tuple(x.tolist()), tuple(y.tolist()))
    raise r.fail(el, f"function {tag} is not supported: expected one of {', '.join(_FUNCTIONS)}")


def _function_in(r: _Reader, el: ET.Element, wrapper: str | None) -> Function:
    """The one function element inside ``el`` (or inside its ``<wrapper>``)."""
    holder = el if wrapper is None else el.find(wrapper)
    if holder is None:
        raise r.fail(el, f"no <{wrapper}>: expected a function in it")
    kids = [k for k in holder if isinstance(k.tag, str)]
    funcs = [k for k in kids if k.tag not in ("coordinates", "axis")]
    if len(funcs) != 1:
        raise r.fail(el, f"{len(funcs)} functions: expected one")
    return _function(r, funcs[0])


def parse_xml(path: Path, what: str) -> ET.Element:
    """The root element of the XML file ``path``, or an :class:`InputError` that says it is not ``what``."""
    try:
        return ET.parse(path).getroot()
    except FileNotFoundError:
        raise InputError(path, None, "file not found") from None
    except IsADirectoryError:
        raise InputError(path, None, f"is a folder; expected {what}") from None
    except ET.ParseError as e:
        raise InputError(path, f"line {e.position[0]}", f"not well-formed XML ({e}): expected {what}") from None


def read_osim(path: str | Path) -> OsimModel:
    """The OpenSim 4 model in ``path`` (see the module); a bad or unsupported file is an :class:`InputError`."""
    path = Path(path)
    root = parse_xml(path, "an OpenSim model (.osim)")
    if root.tag != "OpenSimDocument":
        raise InputError(path, f"<{root.tag}>", "expected an OpenSim model (<OpenSimDocument> holding a <Model>)")
    version = root.attrib.get("Version", "")
    if not version.isdigit() or int(version) < 40000:
        raise InputError(
            path,
            "OpenSimDocument Version",
            f"{version or 'missing'}: OpenSim 4 models (40000 or later) are read; open the model in OpenSim 4 and save "
            "it",
        )
    return _Model(_Reader(path, root)).build()


class _Model:
    def __init__(self, r: _Reader) -> None:
        assert r.model is not None
        self.r, self.m = r, r.model
        self.paths: dict[str, ET.Element] = {}  # component path -> element, for frames
        ground = self.m.find("Ground")
        self.paths["/ground"] = ground if ground is not None else ET.Element("Ground", name=GROUND)
        for el in self.m.iter():
            if el.tag in ("Body", "PhysicalOffsetFrame"):
                self.paths[r.where(el)] = el

    def set_items(self, tag: str) -> list[ET.Element]:
        s = self.m.find(tag)
        if s is None:
            return []
        objects = s.find("objects")
        return [] if objects is None else [k for k in objects if isinstance(k.tag, str)]

    def resolve(self, owner: ET.Element, ref: str, el: ET.Element) -> str:
        """The component path of the frame a socket names, relative to ``owner`` or absolute."""
        if ref.startswith("/"):
            full = ref.rstrip("/")
        else:
            parts = [p for p in self.r.where(owner).split("/") if p]
            for seg in ref.split("/"):
                if seg == "..":
                    if not parts:
                        raise self.r.fail(el, f"frame {ref!r} goes above the model")
                    parts.pop()
                elif seg not in ("", "."):
                    parts.append(seg)
            full = "/" + "/".join(parts)
        if full not in self.paths:
            raise self.r.fail(el, f"frame {ref!r} (as {full}) is not a body or offset frame of the model")
        return full

    def on_body(self, frame: str, seen: tuple[str, ...] = ()) -> tuple[str, Array, Array]:
        """(body name, R (3, 3), p (3,)): the frame's pose on the body it is fixed to."""
        el = self.paths[frame]
        if el.tag in ("Body", "Ground"):
            return el.attrib.get("name", GROUND) if el.tag == "Body" else GROUND, np.eye(3), np.zeros(3)
        if frame in seen:
            raise self.r.fail(el, "offset frames that are each other's parents: expected a chain down to a body")
        parent = self.resolve(el, self.r.text(el, "socket_parent"), el)
        body, R, p = self.on_body(parent, (*seen, frame))
        Rl = body_fixed_xyz(self.r.numbers(el, "orientation", 3, default="0 0 0"))
        pl = self.r.numbers(el, "translation", 3, default="0 0 0")
        return body, R @ Rl, R @ pl + p

    def body(self, el: ET.Element) -> Body:
        inertia = self.r.numbers(el, "inertia", 6, default="0 0 0 0 0 0")
        return Body(
            name=el.attrib.get("name", ""),
            mass_kg=float(self.r.numbers(el, "mass", 1, default="0")[0]),
            com_m=self.r.numbers(el, "mass_center", 3, default="0 0 0"),
            inertia_kg_m2=inertia,
        )

    def coordinate(self, el: ET.Element, joint: str, motion: Motion) -> Coordinate:
        lo, hi = self.r.numbers(el, "range", 2, default="-1e300 1e300")
        return Coordinate(
            name=el.attrib.get("name", ""),
            joint=joint,
            motion=motion,
            default=float(self.r.numbers(el, "default_value", 1, default="0")[0]),
            range=(float(lo), float(hi)),
            clamped=self.r.flag(el, "clamped", False),
            locked=self.r.flag(el, "locked", False),
        )

    def custom_axes(
        self, el: ET.Element, names: list[str]
    ) -> list[tuple[bool, Array, str | None, Function, ET.Element]]:
        st = el.find("SpatialTransform")
        if st is None:
            raise self.r.fail(el, "CustomJoint without a <SpatialTransform>")
        out = []
        for ta in st.findall("TransformAxis"):
            name = ta.attrib.get("name", "")
            if not (name.startswith("rotation") or name.startswith("translation")):
                raise self.r.fail(ta, f"TransformAxis {name!r}: expected rotation1-3 or translation1-3")
            coords = self.r.text(ta, "coordinates", "").split()
            if len(coords) > 1:
                raise self.r.fail(ta, f"a function of {len(coords)} coordinates: one coordinate per axis is read")
            if coords and coords[0] not in names:
                raise self.r.fail(ta, f"coordinate {coords[0]!r} is not one of the joint's ({', '.join(names)})")
            axis = self.r.numbers(ta, "axis", 3)
            out.append(
                (name.startswith("rotation"), axis, coords[0] if coords else None, _function_in(self.r, ta, None), ta)
            )
        rot = [a for a in out if a[0]]
        if len(rot) > 3 or len(out) - len(rot) > 3:
            raise self.r.fail(st, "more than three rotation or translation axes")
        return rot + [a for a in out if not a[0]]

    def joint_axes(
        self, el: ET.Element, names: list[str]
    ) -> list[tuple[bool, Array, str | None, Function, ET.Element]]:
        if el.tag == "CustomJoint":
            return self.custom_axes(el, names)
        fixed = JOINT_TYPES[el.tag]
        if len(names) != len(fixed):
            raise self.r.fail(el, f"{el.tag} with {len(names)} coordinates: expected {len(fixed)}")
        return [(rot, np.array(ax), n, Linear(1.0, 0.0), el) for (rot, ax), n in zip(fixed, names, strict=True)]

    def build(self) -> OsimModel:
        r = self.r
        bodies = [self.body(el) for el in self.set_items("BodySet")]
        if any(b.name in ("", GROUND) for b in bodies):
            raise r.fail(self.m, "a body without a name, or named ground")
        joints_raw = []
        coords: list[Coordinate] = []
        for el in self.set_items("JointSet"):
            if el.tag not in JOINT_TYPES:
                raise r.fail(el, f"joint type {el.tag} is not supported: expected one of {', '.join(JOINT_TYPES)}")
            names = [c.attrib.get("name", "") for c in el.iterfind("coordinates/Coordinate")]
            axes = self.joint_axes(el, names)
            for a in axes:
                n = np.linalg.norm(a[1])
                if not n > 0:
                    raise r.fail(a[4], "an axis of zero length: expected a direction")
            order = [n for _, _, n, _, _ in axes if n is not None]
            ordered = list(dict.fromkeys(order)) + [n for n in names if n not in order]
            motion = {n: _motion(axes, n) for n in names}
            coord_el = {c.attrib.get("name", ""): c for c in el.iterfind("coordinates/Coordinate")}
            coords += [self.coordinate(coord_el[n], el.attrib.get("name", ""), motion[n]) for n in ordered]
            joints_raw.append((el, axes))
        index = {c.name: i for i, c in enumerate(coords)}
        if len(index) != len(coords):
            raise r.fail(self.m, "two coordinates share a name: expected each once")
        joints = [self.joint(el, axes, index) for el, axes in joints_raw]
        joints = _tree_order(r, joints, [b.name for b in bodies])
        markers = []
        for el in self.set_items("MarkerSet"):
            body, R, p = self.on_body(self.resolve(el, r.text(el, "socket_parent_frame"), el))
            markers.append(Marker(el.attrib.get("name", ""), body, R @ r.numbers(el, "location", 3) + p))
        return OsimModel(
            name=self.m.attrib.get("name", ""),
            source=str(r.path),
            bodies=tuple(bodies),
            joints=tuple(joints),
            coordinates=tuple(coords),
            markers=tuple(markers),
            couplers=tuple(self.couplers(index)),
            gravity_m_s2=r.numbers(self.m, "gravity", 3, default="0 -9.80665 0"),
        )

    def joint(self, el: ET.Element, axes: list, index: dict[str, int]) -> Joint:
        pb, pR, pp = self.on_body(self.resolve(el, self.r.text(el, "socket_parent_frame"), el))
        cb, cR, cp = self.on_body(self.resolve(el, self.r.text(el, "socket_child_frame"), el))
        return Joint(
            name=el.attrib.get("name", ""),
            kind=el.tag,
            parent=pb,
            child=cb,
            parent_R=pR,
            parent_p=pp,
            child_R=cR,
            child_p=cp,
            axes=tuple(
                Axis(rot, ax / np.linalg.norm(ax), None if n is None else index[n], f) for rot, ax, n, f, _ in axes
            ),
        )

    def couplers(self, index: dict[str, int]) -> list[Coupler]:
        out = []
        for el in self.set_items("ConstraintSet"):
            if not self.r.flag(el, "isEnforced", True):
                continue
            if el.tag != "CoordinateCouplerConstraint":
                raise self.r.fail(el, f"constraint {el.tag} is not supported: expected CoordinateCouplerConstraint")
            ind = self.r.text(el, "independent_coordinate_names").split()
            dep = self.r.text(el, "dependent_coordinate_name")
            if len(ind) != 1:
                raise self.r.fail(el, f"{len(ind)} independent coordinates: one is read")
            for n in (*ind, dep):
                if n not in index:
                    raise self.r.fail(el, f"coordinate {n!r} is not one of the model's")
            out.append(
                Coupler(
                    name=el.attrib.get("name", ""),
                    dependent=index[dep],
                    independent=index[ind[0]],
                    function=_function_in(self.r, el, "coupled_coordinates_function"),
                    scale=float(self.r.numbers(el, "scale_factor", 1, default="1")[0]),
                )
            )
        return out


def _motion(axes: list, name: str) -> Motion:
    """OpenSim's motion type of coordinate ``name``: rotational (translational) where a rotation (translation) axis takes
    it by a line of slope ±1, else coupled."""
    motion: Motion | None = None
    for rot, _, n, f, _ in axes:
        if n != name:
            continue
        if isinstance(f, Linear) and abs(f.slope) == 1.0:
            motion = "rotational" if rot else "translational"
        elif motion is None:
            motion = "coupled"
    return motion or "coupled"


def _tree_order(r: _Reader, joints: list[Joint], bodies: list[str]) -> list[Joint]:
    """The joints parents first, from the ground; each body the child of exactly one joint."""
    by_child: dict[str, Joint] = {}
    for j in joints:
        if j.child in by_child:
            raise InputError(r.path, f"/jointset/{j.name}", f"body {j.child} is the child of two joints: a loop")
        if j.child == GROUND:
            raise InputError(r.path, f"/jointset/{j.name}", "the ground is its child: expected the ground as a parent")
        by_child[j.child] = j
    out: list[Joint] = []
    placed = {GROUND}
    while len(out) < len(joints):
        ready = [j for j in joints if j.parent in placed and j.child not in placed]
        if not ready:
            left = sorted(j.name for j in joints if j.child not in placed)
            raise InputError(r.path, "/jointset", f"joints {', '.join(left)} do not connect to the ground")
        for j in ready:
            out.append(j)
            placed.add(j.child)
    loose = [b for b in bodies if b not in placed]
    if loose:
        raise InputError(r.path, "/bodyset", f"bodies {', '.join(loose)} have no joint to the ground")
    return out
