"""``bonepose conform``: bonepose's Plug-in Gait against Nexus's own outputs, on the shipped sample and other labs' files
(the corpus, skipped where absent); and ``angles.c3d``'s round trip."""

from __future__ import annotations

import csv
import json

import ezc3d
import numpy as np
import pytest

from bonepose.cgm1.conform import (
    TOLERANCE_MAX_DEG,
    TOLERANCE_MEAN_DEG,
    conform_trials,
    nexus_angles,
    nexus_label_variants,
    plugin_gait_map,
)
from bonepose.io.c3d import C3DEvent, read_c3d_metadata
from helpers import CORPUS, PIG, needs_corpus, run_cli

OPENMA = CORPUS / "nexus_openma"
ZOO = CORPUS / "nexus_biomechzoo"
#: Each Nexus set of the corpus: its static, its movement trials, and whether the lab calibrated with foot flat.
SETS = {
    "plain": ("PiG_Calibration3_noFF.c3d", ["PiG_Motion3_noFF.c3d"], False),
    "foot flat": ("PiG_Calibration3_FF.c3d", ["PiG_Motion3_FF.c3d"], True),
    "KAD": ("PiGKad_Calibration.c3d", ["PiGKad_Motion.c3d"], False),
    "KAD, foot flat": ("PiGKad_Calibration_FootFlat.c3d", ["PiGKad_Motion_FootFlat.c3d"], True),
    "KAD + Med": ("PiGKadMed_Calibration.c3d", ["PiGKadMed_Motion.c3d"], False),
}


def test_nexus_label_variants_are_recognised():
    assert nexus_label_variants("LHipAngles") == ("LHipAngles", "LHipAnglesV", "LViconHipAngles")


def test_the_shipped_sample_conforms_and_the_cli_says_so(tmp_path):
    r = run_cli(
        "conform", "--static", str(PIG / "Static_trial.c3d"), "--trial", str(PIG / "Movement_trial.c3d"),
        "--out", str(tmp_path / "c"),
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert r.stdout.count("\n") == 1 and "CONFORMS" in r.stdout and "10 outputs" in r.stdout
    rows = list(csv.DictReader((tmp_path / "c" / "conformance.csv").open(encoding="utf-8")))
    assert len(rows) == 30 and {r["component"] for r in rows} == {"sagittal", "frontal", "transverse"}
    assert max(float(r["max_abs_deg"]) for r in rows) < 1e-4
    assert all(float(r["r"]) > 0.999999 for r in rows)
    summary = json.loads((tmp_path / "c" / "summary.json").read_text(encoding="utf-8"))
    assert summary["conforms"] is True and summary["tolerance_deg"] == {"mean": 1e-3, "max": 1e-2}
    cal = list(csv.DictReader((tmp_path / "c" / "calibration.csv").open(encoding="utf-8")))
    plant = {r["parameter"]: r for r in cal if "StaticPlantFlex" in r["parameter"]}
    assert plant and all(r["within"] == "true" for r in plant.values())


def test_a_trial_beyond_the_tolerance_exits_3_with_a_verdict_naming_it(tmp_path):
    """Foot flat given where the lab did not use it: the ankles differ, the verdict names them, the exit status is 3."""
    r = run_cli(
        "conform", "--static", str(PIG / "Static_trial.c3d"), "--trial", str(PIG / "Movement_trial.c3d"),
        "--foot-flat", "--out", str(tmp_path / "c"),
    )  # fmt: skip
    assert r.returncode == 3, r.stderr
    assert "DIFFERS" in r.stdout and "AnkleAngles" in r.stdout
    assert "run without --foot-flat" in r.stderr


def test_a_trial_without_nexus_outputs_is_said_so(tmp_path):
    walk = tmp_path / "walk.c3d"
    c = ezc3d.c3d(str(PIG / "Movement_trial.c3d"))
    labels = c["parameters"]["POINT"]["LABELS"]["value"]
    c["parameters"]["POINT"]["LABELS"]["value"] = [lab + "_x" if "Angles" in lab else lab for lab in labels]
    c.write(str(walk))
    result = conform_trials(PIG / "Static_trial.c3d", [walk])
    assert not result.within and "no Nexus angle output" in result.verdict()


@needs_corpus
@pytest.mark.parametrize("name", list(SETS))
def test_every_plug_in_gait_variant_of_the_corpus_is_nexus_to_its_tolerance(name):
    """Plain, foot flat, KAD, KAD with foot flat, KAD + medial malleoli: every angle output, both sides, three components,
    within mean 1e-3° and max 1e-2° of Nexus; the calibration (thigh and shank rotations, torsion, ankle ab/adduction, static
    offsets) within 1e-4 rad of the values Nexus stored."""
    static, trials, flat = SETS[name]
    result = conform_trials(OPENMA / static, [OPENMA / t for t in trials], foot_flat=flat)
    assert result.within, result.verdict()
    assert len(result.rows) == 30
    assert all(r["mean_abs_deg"] <= TOLERANCE_MEAN_DEG and r["max_abs_deg"] <= TOLERANCE_MAX_DEG for r in result.rows)
    assert result.calibration and all(r["within"] for r in result.calibration), result.calibration


@needs_corpus
def test_the_kad_map_is_read_off_the_statics_labels():
    assert plugin_gait_map(OPENMA / "PiGKadMed_Calibration.c3d").name.endswith(
        "(right KAD, right medial malleolus, left KAD, left medial malleolus)"
    )
    assert "KAD" not in plugin_gait_map(OPENMA / "PiG_Calibration3_FF.c3d").name


@needs_corpus
def test_foot_flat_is_recognised_from_nexuss_stored_offsets():
    result = conform_trials(OPENMA / "PiG_Calibration3_FF.c3d", [OPENMA / "PiG_Motion3_FF.c3d"])
    assert not result.within
    assert any("run with --foot-flat" in n for n in result.notes)


@needs_corpus
@pytest.mark.parametrize("child", ["HC002D", "HC033A", "HC036A", "HC038A"])
def test_childrens_full_body_sacr_10_mm_trials_are_nexus_straight_and_turning(child):
    """SACR, 10 mm markers, foot flat, a turn that takes the feet past ±180°: every output within the tolerance, except the
    one output whose Nexus values start, from a frame before the file's first, on the other side of a turn (HC036A's turn,
    left foot progression: see docs/pages/conformance.md)."""
    folder = ZOO / child
    static = next((folder / "Static").glob("*.c3d"))
    trials = [next((folder / kind).glob("*.c3d")) for kind in ("Straight", "Turn")]
    result = conform_trials(static, trials, foot_flat=True)
    assert "sacrum" in plugin_gait_map(static).pelvis.landmarks
    outside = {
        (r["trial"], r["side"], r["output"])
        for r in result.rows
        if not (r["mean_abs_deg"] <= TOLERANCE_MEAN_DEG and r["max_abs_deg"] <= TOLERANCE_MAX_DEG)
    }
    known = {("HC036A23.c3d", "left", "FootProgressAngles")} if child == "HC036A" else set()
    assert outside == known, result.verdict()
    assert len(result.rows) == 60


def test_angles_c3d_has_each_label_once_keeps_the_first_frame_and_the_events(tmp_path):
    """The sample holds Nexus's outputs under the same labels: angles.c3d keeps them renamed (``_Nexus``, listed in
    BONEPOSE:NEXUS_RENAMED), each label once; ezc3d reads the same frames, the first frame and the events back."""
    walk = tmp_path / "walk.c3d"
    c = ezc3d.c3d(str(PIG / "Movement_trial.c3d"))
    c.add_parameter("EVENT", "USED", [2])
    c.add_parameter("EVENT", "LABELS", ["Foot Strike", "Foot Off"])
    c.add_parameter("EVENT", "CONTEXTS", ["Left", "Right"])
    c.add_parameter("EVENT", "DESCRIPTIONS", ["heel", "toe"])
    c.add_parameter("EVENT", "SUBJECTS", ["Test", "Test"])
    c.add_parameter("EVENT", "TIMES", np.array([[0.0, 0.0], [3.0, 3.5]]))
    c.write(str(walk))
    r = run_cli(
        "reconstruct", "--model", "cgm1", "--method", "pig", "--static", str(PIG / "Static_trial.c3d"),
        "--trial", str(walk), "--markers", "plugin_gait", "--out", str(tmp_path / "out"),
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    out = tmp_path / "out" / "angles.c3d"
    written = ezc3d.c3d(str(out))
    labels = written["parameters"]["POINT"]["LABELS"]["value"]
    assert len(labels) == len(set(labels))
    renamed = written["parameters"]["BONEPOSE"]["NEXUS_RENAMED"]["value"]
    assert "LHipAngles_Nexus" in renamed and "LHipAngles_Nexus" in labels and "LHipAngles" in labels
    source = read_c3d_metadata(walk)
    back = read_c3d_metadata(out)
    assert back.first_frame == source.first_frame == 695
    assert written["data"]["points"].shape[2] == ezc3d.c3d(str(walk))["data"]["points"].shape[2]
    assert [(e.context, e.label) for e in back.events] == [("Left", "Foot Strike"), ("Right", "Foot Off")]
    assert np.allclose([e.time_s for e in back.events], [3.0, 3.5], atol=1e-6)
    ours = nexus_angles(out, ["LHipAngles"])["LHipAngles"][1]
    theirs = nexus_angles(walk, ["LHipAngles"])["LHipAngles"][1]
    assert np.abs(ours - theirs).max() < 1e-3  # float32 in the file; bonepose's values under the label


def test_write_c3d_refuses_a_label_twice(tmp_path):
    from bonepose.io.c3d import write_c3d
    from bonepose.io.trial import MarkerTrial

    t = MarkerTrial(("A", "A"), np.zeros((3, 2, 3)), 100.0, np.arange(3) / 100.0)
    with pytest.raises(ValueError, match="labels given twice: A"):
        write_c3d(tmp_path / "x.c3d", t)
    assert C3DEvent("Left", "Foot Strike", 1.0).description == ""
