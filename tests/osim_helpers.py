"""OpenSim models for the tests: a synthetic one with every joint type and function the reader supports, written as XML,
and OpenSim 4.6's own answers on a model (the peers extra)."""

from __future__ import annotations

from pathlib import Path


def _frame(name: str, parent: str, t: str = "0 0 0", o: str = "0 0 0") -> str:
    return (
        f'<PhysicalOffsetFrame name="{name}"><socket_parent>{parent}</socket_parent>'
        f"<translation>{t}</translation><orientation>{o}</orientation></PhysicalOffsetFrame>"
    )


def _coords(names: list[str], rng: str = "-3 3") -> str:
    return "".join(
        f'<Coordinate name="{n}"><default_value>0.1</default_value><range>{rng}</range></Coordinate>' for n in names
    )


def _joint(kind: str, name: str, parent: str, child: str, coords: list[str], body: str = "") -> str:
    frames = _frame(f"{name}_p", parent, "0.05 -0.2 0.01", "0.3 -0.2 0.1") + _frame(
        f"{name}_c", f"/bodyset/{child}", "0.01 0.03 -0.02", "-0.1 0.25 0.4"
    )
    return (
        f'<{kind} name="{name}"><socket_parent_frame>{name}_p</socket_parent_frame>'
        f"<socket_child_frame>{name}_c</socket_child_frame><coordinates>{_coords(coords)}</coordinates>"
        f"<frames>{frames}</frames>{body}</{kind}>"
    )


def _axis(name: str, coord: str, axis: str, function: str) -> str:
    return (
        f'<TransformAxis name="{name}"><coordinates>{coord}</coordinates><axis>{axis}</axis>{function}</TransformAxis>'
    )


CUSTOM = (
    "<SpatialTransform>"
    + _axis(
        "rotation1",
        "c_a",
        "0.2 0.9 0.1",
        '<LinearFunction name="function"><coefficients>1 0</coefficients></LinearFunction>',
    )
    + _axis(
        "rotation2",
        "c_b",
        "1 0 0",
        '<PolynomialFunction name="function"><coefficients>0.3 -0.5 1 0.02</coefficients></PolynomialFunction>',
    )
    + _axis(
        "rotation3",
        "c_a",
        "0 0 1",
        '<NaturalCubicSpline name="function"><x>-1 -0.2 0.5 1.5 2</x><y>0.1 -0.3 0.2 0.6 0.4</y></NaturalCubicSpline>',
    )
    + _axis(
        "translation1",
        "c_a",
        "1 0 0",
        '<MultiplierFunction name="function"><function><SimmSpline name="function"><x>-1 0 1</x><y>0.01 0.03 -0.02</y></SimmSpline></function><scale>1.3</scale></MultiplierFunction>',
    )
    + _axis(
        "translation2",
        "c_b",
        "0 1 0",
        '<PiecewiseLinearFunction name="function"><x>-1 0 1.2</x><y>0.02 -0.01 0.05</y></PiecewiseLinearFunction>',
    )
    + _axis("translation3", "", "0 0 1", '<Constant name="function"><value>0.04</value></Constant>')
    + "</SpatialTransform>"
)

#: (joint type, its coordinates, extra XML) along one chain from the ground.
CHAIN = [
    ("FreeJoint", ["f_rx", "f_ry", "f_rz", "f_tx", "f_ty", "f_tz"], ""),
    ("BallJoint", ["b_x", "b_y", "b_z"], ""),
    ("UniversalJoint", ["u_x", "u_y"], ""),
    ("GimbalJoint", ["g_x", "g_y", "g_z"], ""),
    ("CustomJoint", ["c_b", "c_a"], CUSTOM),
    ("SliderJoint", ["s_x"], ""),
    ("PlanarJoint", ["p_rz", "p_tx", "p_ty"], ""),
    ("WeldJoint", [], ""),
    ("PinJoint", ["pin"], ""),
    ("PinJoint", ["pin_coupled"], ""),
]


def synthetic_model(path: Path, version: str = "40000") -> Path:
    """Write the model: ten bodies in a chain (one joint of each type), two markers a body, the last pin coupled to the
    first by a spline; one offset frame on another, and one found by a relative path."""
    bodies = "".join(
        f'<Body name="b{i}"><mass>{1 + i}</mass><mass_center>0.01 -0.1 0</mass_center><inertia>0.1 0.2 0.3 0 0 0</inertia>'
        + (f"<components>{_frame(f'b{i}_site', f'/bodyset/b{i}', '0.1 0 0', '0 0 0.5')}</components>" if i == 3 else "")
        + "</Body>"
        for i in range(len(CHAIN))
    )
    joints = []
    for i, (kind, coords, body) in enumerate(CHAIN):
        parent = "/ground" if i == 0 else ("../../../bodyset/b1" if i == 2 else f"/bodyset/b{i - 1}")
        if i == 4:
            parent = "/bodyset/b3/b3_site"
        joints.append(_joint(kind, f"j{i}", parent, f"b{i}", coords, body))
    markers = "".join(
        f'<Marker name="m{i}_{k}"><socket_parent_frame>{"/bodyset/b3/b3_site" if (i, k) == (3, 1) else f"/bodyset/b{i}"}</socket_parent_frame>'
        f"<location>{0.02 * k + 0.01} {0.1 - 0.03 * i} {0.05 * k - 0.02}</location></Marker>"
        for i in range(len(CHAIN))
        for k in range(2)
    )
    coupler = (
        '<CoordinateCouplerConstraint name="couple"><isEnforced>true</isEnforced><coupled_coordinates_function>'
        "<SimmSpline><x>-3 -1 0 1 3</x><y>-1 -0.4 0.1 0.5 1.2</y></SimmSpline></coupled_coordinates_function>"
        "<independent_coordinate_names>pin</independent_coordinate_names>"
        "<dependent_coordinate_name>pin_coupled</dependent_coordinate_name><scale_factor>0.8</scale_factor>"
        "</CoordinateCouplerConstraint>"
    )
    text = (
        f'<?xml version="1.0" encoding="UTF-8" ?>\n<OpenSimDocument Version="{version}"><Model name="synthetic">'
        '<Ground name="ground"/><gravity>0 -9.80665 0</gravity>'
        f'<BodySet name="bodyset"><objects>{bodies}</objects></BodySet>'
        f'<JointSet name="jointset"><objects>{"".join(joints)}</objects></JointSet>'
        f'<ConstraintSet name="constraintset"><objects>{coupler}</objects></ConstraintSet>'
        f'<MarkerSet name="markerset"><objects>{markers}</objects></MarkerSet>'
        "</Model></OpenSimDocument>\n"
    )
    path.write_text(text, encoding="utf-8")
    return path


def opensim_positions(path: Path, q: list[float] | None, names: list[str]):
    """OpenSim 4.6's own body poses and marker positions of the model in ``path`` at coordinates ``q`` (by ``names``,
    set without enforcing constraints; None: the defaults): ({body: (R (3, 3), p (3,))}, {marker: (3,)})."""
    import numpy as np
    import opensim as osim

    osim.Logger.setLevelString("error")
    model = osim.Model(str(path))
    state = model.initSystem()
    cs = model.getCoordinateSet()
    if q is not None:
        for name, v in zip(names, q, strict=True):
            c = cs.get(name)
            c.setLocked(state, False)
            c.setValue(state, float(v), False)
    model.realizePosition(state)
    bodies = {}
    bs = model.getBodySet()
    for i in range(bs.getSize()):
        T = bs.get(i).getTransformInGround(state)
        R = np.array([[T.R().get(a, b) for b in range(3)] for a in range(3)])
        bodies[bs.get(i).getName()] = (R, np.array([T.p().get(k) for k in range(3)]))
    ms = model.getMarkerSet()
    markers = {}
    for i in range(ms.getSize()):
        v = ms.get(i).getLocationInGround(state)
        markers[ms.get(i).getName()] = np.array([v.get(k) for k in range(3)])
    return bodies, markers


def opensim_coordinates(path: Path) -> list[tuple[str, int]]:
    """OpenSim's coordinate set of the model: (name, motion type 1 rotational, 2 translational, 3 coupled), in order."""
    import opensim as osim

    osim.Logger.setLevelString("error")
    model = osim.Model(str(path))
    model.initSystem()
    cs = model.getCoordinateSet()
    return [(cs.get(i).getName(), int(cs.get(i).getMotionType())) for i in range(cs.getSize())]
