"""OpenSim IK setup files: what is read, and what is refused in one line."""

from __future__ import annotations

from pathlib import Path

import pytest

from bonepose.exceptions import InputError
from bonepose.osim.model import read_osim
from bonepose.osim.setup import read_ik_setup
from helpers import S01
from osim_helpers import synthetic_model

SETUP = S01 / "subject01_Setup_IK.xml"


def test_the_shipped_setup() -> None:
    su = read_ik_setup(SETUP)
    assert su.time_range == (0.4, 1.6) and su.accuracy == 1e-5 and su.constraint_weight == 20
    assert su.model_file == S01 / "subject01_simbody.osim" and su.marker_file == S01 / "subject01_walk1.trc"
    assert su.tasks.marker_weights["R.ASIS"] > 0
    assert su.tasks.coordinates["subtalar_angle_r"][1] is None  # default_value
    su.check_model(read_osim(S01 / "subject01_simbody.osim"))  # no couplers: the weight does not matter


def _setup(tmp_path: Path, body: str) -> Path:
    p = tmp_path / "setup.xml"
    p.write_text(
        '<?xml version="1.0"?><OpenSimDocument Version="40000"><InverseKinematicsTool>'
        f"{body}</InverseKinematicsTool></OpenSimDocument>",
        encoding="utf-8",
    )
    return p


def test_paths_tasks_and_refusals(tmp_path: Path) -> None:
    su = read_ik_setup(
        _setup(
            tmp_path,
            r"<model_file>..\data\m.osim</model_file><marker_file>walk.trc</marker_file>"
            "<IKTaskSet><objects>"
            '<IKMarkerTask name="A"><apply>false</apply><weight>3</weight></IKMarkerTask>'
            '<IKMarkerTask name="B"><weight>2</weight></IKMarkerTask>'
            '<IKCoordinateTask name="k"><weight>5</weight><value_type>manual_value</value_type><value>0.2</value>'
            "</IKCoordinateTask></objects></IKTaskSet>",
        )
    )
    assert su.model_file == tmp_path / ".." / "data" / "m.osim" and su.marker_file == tmp_path / "walk.trc"
    assert su.tasks.marker_weights == {"A": 0.0, "B": 2.0} and su.tasks.coordinates == {"k": (5.0, 0.2)}
    assert su.time_range is None and su.constraint_weight == float("inf")
    with pytest.raises(InputError, match="IKCoordinateTask k <value_type>: 'from_file'"):
        read_ik_setup(
            _setup(tmp_path, '<IKTaskSet><objects><IKCoordinateTask name="k"><value_type>from_file</value_type>'
                   "</IKCoordinateTask></objects></IKTaskSet>")
        )  # fmt: skip
    with pytest.raises(InputError, match="<time_range>: 2 to 1"):
        read_ik_setup(_setup(tmp_path, "<time_range>2 1</time_range>"))
    with pytest.raises(InputError, match="IKMarkerTask A <weight>: 'heavy'"):
        read_ik_setup(
            _setup(tmp_path, '<IKTaskSet><objects><IKMarkerTask name="A"><weight>heavy</weight></IKMarkerTask>'
                   "</objects></IKTaskSet>")
        )  # fmt: skip
    with pytest.raises(InputError, match="no <InverseKinematicsTool>"):
        read_ik_setup(S01 / "subject01_simbody.osim")
    finite = read_ik_setup(_setup(tmp_path, "<constraint_weight>20</constraint_weight>"))
    with pytest.raises(InputError, match="<constraint_weight>: 20 on a model with coordinate couplers"):
        finite.check_model(read_osim(synthetic_model(tmp_path / "m.osim")))
