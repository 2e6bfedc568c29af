"""The subject's measurements for CGM1: from a .vsk, from the C3D's PROCESSING group, or both; bad ones are one line."""

from __future__ import annotations

import math

import ezc3d
import numpy as np
import pytest

from bonepose.cgm1.subject import MAX_TIBIAL_TORSION_RAD, Subject
from bonepose.exceptions import InputError
from bonepose.io.c3d import read_c3d_metadata
from helpers import CORPUS, ROOT, needs_corpus, run_cli

PIG = ROOT / "resources" / "pycgm_vicon"
VSK = PIG / "Test.vsk"


def _vsk(tmp_path, edit) -> str:
    text = edit(VSK.read_text(encoding="utf-8"))
    out = tmp_path / "subject.vsk"
    out.write_text(text, encoding="utf-8")
    return str(out)


def _torsion(value: str):
    return lambda t: t.replace('NAME="RightTibialTorsion" PRIOR', f'NAME="RightTibialTorsion" VALUE="{value}" PRIOR')


def _static_with(tmp_path, params: dict[str, float], drop: tuple[str, ...] = ()) -> str:
    """The shipped static with its PROCESSING group's ``drop`` removed and ``params`` set."""
    c = ezc3d.c3d(str(PIG / "Static_trial.c3d"))
    proc = c["parameters"]["PROCESSING"]
    for name in drop:
        del proc[name]
    for name, value in params.items():
        c.add_parameter("PROCESSING", name, [float(value)])
    out = tmp_path / "static.c3d"
    c.write(str(out))
    return str(out)


@pytest.mark.parametrize("value", ["5000", "-1.6", "nan", "inf", "15"])
def test_a_tibial_torsion_no_leg_has_is_refused(tmp_path, value):
    """Nexus stores the torsion in radians: 15 (degrees typed where radians belong) is refused with the hint."""
    with pytest.raises(InputError) as e:
        Subject.from_vsk(_vsk(tmp_path, _torsion(value)))
    assert "RightTibialTorsion" in str(e.value) and f"±{MAX_TIBIAL_TORSION_RAD:.4g}" in str(e.value)
    if value == "15":
        assert "radians" in str(e.value)


def test_a_tibial_torsion_is_read_as_nexus_stores_it_radians_with_the_opposite_sign(tmp_path):
    """Nexus's −0.3 rad is bonepose's +0.3 rad (+ external), and summary.json reports it back as Nexus stored it."""
    s = Subject.from_vsk(_vsk(tmp_path, _torsion("-0.3")))
    assert s.tibial_torsion_rad == {"right": 0.3, "left": 0.0}
    assert s.measurements()["RightTibialTorsion"] == {"value": -0.3, "unit": "rad", "from": ".vsk"}


def test_a_parameter_given_twice_is_refused_naming_it(tmp_path):
    def twice(t: str) -> str:
        line = next(ln for ln in t.splitlines() if 'NAME="RightLegLength"' in ln)
        return t.replace(line, line + "\n" + line.replace('VALUE="866"', 'VALUE="900"'))

    with pytest.raises(InputError, match="RightLegLength: is given twice, as 866 and 900"):
        Subject.from_vsk(_vsk(tmp_path, twice))


def test_without_a_vsk_the_measurements_are_the_c3ds_processing_group():
    """The shipped static's PROCESSING group holds the .vsk's values under Nexus's short names (RLegLength ...)."""
    from_c3d = Subject.from_sources(c3d=PIG / "Static_trial.c3d")
    from_vsk = Subject.from_vsk(VSK)
    for field in ("leg_length_m", "knee_width_m", "ankle_width_m"):
        assert getattr(from_c3d, field) == pytest.approx(getattr(from_vsk, field), abs=1e-9)
    assert from_c3d.sources["RightLegLength"] == "C3D PROCESSING"
    assert from_vsk.sources["RightLegLength"] == ".vsk"


def test_the_vsk_wins_and_a_measurement_it_lacks_comes_from_the_c3d(tmp_path):
    static = _static_with(tmp_path, {"RKneeWidth": 111.0, "MarkerDiameter": 16.0})
    s = Subject.from_sources(vsk=VSK, c3d=static)
    assert s.knee_width_m["right"] == pytest.approx(0.139)  # the .vsk's 139, not the C3D's 111
    assert s.marker_diameter_m == pytest.approx(0.016) and s.sources["MarkerDiameter"] == "C3D PROCESSING"


def test_the_marker_diameter_is_the_measurements_else_the_maps_else_14_mm(tmp_path):
    assert Subject.from_vsk(VSK).marker_diameter_m == 0.014
    assert Subject.from_vsk(VSK, marker_diameter_m=0.025).marker_diameter_m == 0.025
    static = _static_with(tmp_path, {"MarkerDiameter": 10.0})
    assert Subject.from_sources(c3d=static, map_marker_diameter_m=0.025).marker_diameter_m == pytest.approx(0.010)


def test_a_missing_measurement_names_itself_and_both_places(tmp_path):
    static = _static_with(tmp_path, {}, drop=("LKneeWidth",))
    vsk = _vsk(tmp_path, lambda t: t.replace('NAME="LeftKneeWidth"', 'NAME="LeftKneeWidthX"'))
    with pytest.raises(InputError) as e:
        Subject.from_sources(vsk=vsk, c3d=static)
    message = str(e.value)
    assert "LeftKneeWidth: missing" in message and "subject.vsk" in message and "static.c3d" in message
    assert "PROCESSING" in message


def test_the_command_line_reads_the_measurements_from_the_static_without_a_vsk(tmp_path):
    r = run_cli(
        "reconstruct", "--static", str(PIG / "Static_trial.c3d"), "--trial", str(PIG / "Movement_trial.c3d"),
        "--markers", "plugin_gait", "--model", "cgm1", "--method", "pig", "--out", str(tmp_path / "out"),
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    import json

    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["vsk"] is None
    assert summary["subject_measurements"]["LeftLegLength"] == {"value": 877.0, "unit": "mm", "from": "C3D PROCESSING"}


def test_the_command_line_refuses_a_bad_torsion_in_one_line(tmp_path):
    r = run_cli(
        "reconstruct", "--static", str(PIG / "Static_trial.c3d"), "--trial", str(PIG / "Movement_trial.c3d"),
        "--markers", "plugin_gait", "--vsk", _vsk(tmp_path, _torsion("nan")), "--model", "cgm1", "--method", "pig",
        "--out", str(tmp_path / "out"),
    )  # fmt: skip
    assert r.returncode == 1 and r.stderr.count("\n") == 1 and "RightTibialTorsion" in r.stderr, r.stderr
    assert not (tmp_path / "out").exists()


@needs_corpus
def test_nexus_writes_angles_into_processing_in_radians():
    """The corpus's KAD + Med static: Nexus's tibial torsions are −0.31 and −0.21 (radians: −17.7° and −12.0°, an
    external torsion), and the ASIS–trochanter distance it derived is in mm."""
    groups = read_c3d_metadata(CORPUS / "nexus_openma" / "PiGKadMed_Motion.c3d").groups["PROCESSING"]
    assert math.degrees(groups["RTibialTorsion"]) == pytest.approx(-17.735, abs=1e-3)
    assert math.degrees(groups["LTibialTorsion"]) == pytest.approx(-12.003, abs=1e-3)
    s = Subject.from_sources(c3d=CORPUS / "nexus_openma" / "PiGKadMed_Motion.c3d")
    assert s.tibial_torsion_rad["right"] == pytest.approx(0.309535, abs=1e-6)
    assert s.asis_trochanter_m["right"] == pytest.approx(0.062852, abs=1e-6)
    assert np.isclose(s.leg_length_m["left"], 0.860)
