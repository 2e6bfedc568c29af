"""Reading OpenSim 4 models: what is read, and each unsupported or broken element refused in one line that names it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bonepose.exceptions import InputError
from bonepose.osim.model import body_fixed_xyz, read_osim
from helpers import S01
from osim_helpers import synthetic_model


def test_the_shipped_gait2354_model() -> None:
    m = read_osim(S01 / "subject01_simbody.osim")
    assert m.name == "subject01"
    assert len(m.bodies) == 12 and len(m.joints) == 12 and len(m.markers) == 39
    assert m.coordinate_names[:6] == [
        "pelvis_tilt",
        "pelvis_list",
        "pelvis_rotation",
        "pelvis_tx",
        "pelvis_ty",
        "pelvis_tz",
    ]
    assert [c.motion for c in m.coordinates[:6]] == ["rotational"] * 3 + ["translational"] * 3
    knee = m.coordinates[m.coordinate_names.index("knee_angle_r")]
    assert knee.range == pytest.approx((-2.0943951, 0.17453293)) and not knee.locked
    assert m.joints[0].parent == "ground" and m.joints[0].child == "pelvis"
    assert np.allclose(m.gravity_m_s2, [0, -9.80665, 0])
    assert m.bodies[0].name == "pelvis" and m.bodies[0].mass_kg > 5


def test_body_fixed_xyz() -> None:
    a = np.array([0.3, -0.2, 0.7])
    R = body_fixed_xyz(a)
    x = np.array([1.0, 0.0, 0.0])
    # Rx(a) Ry(b) Rz(c): turning about z first in the child's frame
    assert np.allclose(R @ x, body_fixed_xyz([a[0], a[1], 0]) @ (body_fixed_xyz([0, 0, a[2]]) @ x))
    assert np.allclose(R @ R.T, np.eye(3))


def _edit(tmp_path: Path, old: str, new: str) -> Path:
    path = synthetic_model(tmp_path / "model.osim")
    text = path.read_text(encoding="utf-8")
    assert old in text, old
    path.write_text(text.replace(old, new), encoding="utf-8")
    return path


HOSTILE = {
    "an unsupported joint type": (
        ('UniversalJoint', 'EllipsoidJoint'),
        "/jointset/j2: joint type EllipsoidJoint is not supported",
    ),
    "an unsupported function": (
        ('<PolynomialFunction name="function"><coefficients>0.3 -0.5 1 0.02</coefficients></PolynomialFunction>',
         '<GCVSpline name="function"><x>0 1</x><y>0 1</y></GCVSpline>'),
        "/jointset/j4/rotation2/function: function GCVSpline is not supported",
    ),
    "a function of two coordinates": (
        ("<coordinates>c_b</coordinates>", "<coordinates>c_b c_a</coordinates>"),
        "/jointset/j4/rotation2: a function of 2 coordinates",
    ),
    "a frame that is not in the model": (
        ("<socket_parent_frame>/bodyset/b5</socket_parent_frame>", "<socket_parent_frame>/bodyset/nothing</socket_parent_frame>"),
        "/markerset/m5_0: frame '/bodyset/nothing'",
    ),
    "a body on two joints": (
        ("<socket_parent>/bodyset/b9</socket_parent>", "<socket_parent>/bodyset/b8</socket_parent>"),
        "body b8 is the child of two joints",
    ),
    "another constraint": (
        ("CoordinateCouplerConstraint", "WeldConstraint"),
        "/constraintset/couple: constraint WeldConstraint is not supported",
    ),
    "a spline whose knots go back": (
        ("<x>-1 -0.2 0.5 1.5 2</x>", "<x>-1 0.6 0.5 1.5 2</x>"),
        "NaturalCubicSpline's x values do not increase",
    ),
    "a pin with two coordinates": (
        ('<Coordinate name="pin">', '<Coordinate name="extra"><range>-1 1</range></Coordinate><Coordinate name="pin">'),
        "/jointset/j8: PinJoint with 2 coordinates: expected 1",
    ),
    "a word for a number": (
        ("<translation>0.05 -0.2 0.01</translation>", "<translation>0.05 x 0.01</translation>"),
        "<translation> '0.05 x 0.01': expected numbers",
    ),
    "a coupler of a coordinate not in the model": (
        ("<dependent_coordinate_name>pin_coupled</dependent_coordinate_name>",
         "<dependent_coordinate_name>elsewhere</dependent_coordinate_name>"),
        "/constraintset/couple: coordinate 'elsewhere' is not one of the model's",
    ),
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(HOSTILE))
def test_unsupported_or_broken_elements_are_one_line(tmp_path: Path, case: str) -> None:
    (old, new), expected = HOSTILE[case]
    path = _edit(tmp_path, old, new)
    with pytest.raises(InputError) as e:
        read_osim(path)
    assert expected in str(e.value), str(e.value)
    assert str(path) in str(e.value) and "\n" not in str(e.value)


def test_opensim_3_and_broken_xml(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="OpenSim 4 models .* are read"):
        read_osim(synthetic_model(tmp_path / "old.osim", version="30000"))
    bad = tmp_path / "bad.osim"
    bad.write_text('<?xml version="1.0"?>\n<OpenSimDocument Version="40000"><Model name="x">\n<BodySet>\n</Model>')
    with pytest.raises(InputError, match="line 4: not well-formed XML"):
        read_osim(bad)
    notmodel = tmp_path / "setup.xml"
    notmodel.write_text(
        '<?xml version="1.0"?><OpenSimDocument Version="40000"><InverseKinematicsTool/></OpenSimDocument>'
    )
    with pytest.raises(InputError, match="no <Model> element"):
        read_osim(notmodel)
    with pytest.raises(InputError, match="file not found"):
        read_osim(tmp_path / "none.osim")
