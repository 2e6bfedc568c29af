"""The subject's measurements for CGM1 from a .vsk: a value no leg has, or a parameter given twice, is one line."""

from __future__ import annotations

import math

import pytest

from bonepose.cgm1.model import MAX_TIBIAL_TORSION_DEG, Subject
from bonepose.exceptions import InputError
from helpers import ROOT, run_cli

PIG = ROOT / "resources" / "pycgm_vicon"
VSK = PIG / "Test.vsk"


def _vsk(tmp_path, edit) -> str:
    text = edit(VSK.read_text(encoding="utf-8"))
    out = tmp_path / "subject.vsk"
    out.write_text(text, encoding="utf-8")
    return str(out)


def _torsion(value: str):
    return lambda t: t.replace('NAME="RightTibialTorsion" PRIOR', f'NAME="RightTibialTorsion" VALUE="{value}" PRIOR')


@pytest.mark.parametrize("value", ["5000", "-91", "nan", "inf"])
def test_a_tibial_torsion_no_leg_has_is_refused(tmp_path, value):
    with pytest.raises(InputError) as e:
        Subject.from_vsk(_vsk(tmp_path, _torsion(value)))
    assert "RightTibialTorsion" in str(e.value) and f"±{MAX_TIBIAL_TORSION_DEG:g}" in str(e.value)


def test_a_measured_tibial_torsion_is_taken_in_degrees(tmp_path):
    s = Subject.from_vsk(_vsk(tmp_path, _torsion("12.5")))
    assert math.isclose(s.tibial_torsion_rad["right"], math.radians(12.5)) and s.tibial_torsion_rad["left"] == 0.0


def test_a_parameter_given_twice_is_refused_naming_it(tmp_path):
    def twice(t: str) -> str:
        line = next(ln for ln in t.splitlines() if 'NAME="RightLegLength"' in ln)
        return t.replace(line, line + "\n" + line.replace('VALUE="866"', 'VALUE="900"'))

    with pytest.raises(InputError, match="RightLegLength: is given twice, as 866 and 900"):
        Subject.from_vsk(_vsk(tmp_path, twice))


def test_the_command_line_refuses_a_bad_torsion_in_one_line(tmp_path):
    r = run_cli(
        "reconstruct", "--static", str(PIG / "Static_trial.c3d"), "--trial", str(PIG / "Movement_trial.c3d"),
        "--markers", "plugin_gait", "--vsk", _vsk(tmp_path, _torsion("nan")), "--model", "cgm1", "--method", "pig",
        "--out", str(tmp_path / "out"),
    )  # fmt: skip
    assert r.returncode == 1 and r.stderr.count("\n") == 1 and "RightTibialTorsion" in r.stderr, r.stderr
    assert not (tmp_path / "out").exists()
