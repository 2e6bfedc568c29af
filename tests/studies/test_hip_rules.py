"""The hip-centre rules against OpenSim IK on a subject's own OpenSim model, solved by bonepose.osim."""

from __future__ import annotations

import pytest

from bonepose.osim.model import read_osim
from bonepose.studies.hip_rules import knee_flexion_sign, osim_hip_rules
from helpers import CORPUS, GAIT, S01, STATIC, WALK, needs_corpus


def test_the_shipped_subject_on_its_own_model() -> None:
    """subject01 on its scaled Gait2354 model and setup: with the model's own hip centres, bonepose's hip centres sit
    within a centimetre of the model's and knee flexion within a few degrees; a regression's centres are further."""
    rows = osim_hip_rules(static=STATIC, trial=WALK, markers=GAIT, osim=S01 / "subject01_simbody.osim",
                          setup=S01 / "subject01_Setup_IK.xml")  # fmt: skip
    by = {(r["hip_centre"], r["side"]): r for r in rows}
    assert {"bell", "harrington", "hara", "given", "harrington+gom_sc", "given+sara"} <= {k[0] for k in by}
    for side in ("right", "left"):
        given, bell = by[("given", side)], by[("bell", side)]
        assert given["hjc_distance_cm"] < 1.0 < bell["hjc_distance_cm"]
        assert abs(given["knee_flexion_offset_deg"]) < 5 and given["knee_flexion_r"] > 0.99
        assert given["reference"] == "osim_ik:subject01"


def test_knee_flexion_sign_by_the_models_range() -> None:
    assert knee_flexion_sign(read_osim(S01 / "subject01_simbody.osim")) == -1.0


@needs_corpus
def test_the_rajagopal_knee_flexes_positive() -> None:
    osim = CORPUS / "opensim_schreiber2019" / "2014001" / "scaling" / "2014001_scaledModelAdjusted.osim"
    assert knee_flexion_sign(read_osim(osim)) == 1.0


@pytest.mark.slow
@needs_corpus
def test_the_study_over_the_corpus(tmp_path) -> None:
    from bonepose._workflow.osim_study import COLUMNS, main

    assert main(["--out", str(tmp_path)]) == 0
    text = (tmp_path / "hip_rules.csv").read_text().splitlines()
    assert text[0].split(",")[: len(COLUMNS)] == list(COLUMNS) and len(text) == 1 + 9 * 16


def test_gom_weighting_under_the_paper_artefact_on_the_shipped_model() -> None:
    """Three artefact draws on subject01's model: a row per kept coordinate and weighting, errors finite and of the
    artefact's size (under 5 deg), the same draws for both weightings (the counts bounded by the trials)."""
    from bonepose.studies.osim_weighting import WEIGHTING_COLUMNS, weighting_rows

    rows = weighting_rows(model=S01 / "subject01_simbody.osim", trial=WALK, setup=S01 / "subject01_Setup_IK.xml",
                          trials=3, seed=7)  # fmt: skip
    assert rows and all(set(WEIGHTING_COLUMNS) <= set(r) for r in rows)
    knee = {r["weighting"]: r for r in rows if r["coordinate"] == "knee_angle_r"}
    assert set(knee) == {"setup", "trial_mean"}
    assert all(0 < r["rms_error_mean"] < 5 and 0 <= r["trials_gom_smaller"] <= 3 for r in knee.values())
    assert rows == weighting_rows(model=S01 / "subject01_simbody.osim", trial=WALK,
                                  setup=S01 / "subject01_Setup_IK.xml", trials=3, seed=7)  # fmt: skip


def test_the_study_without_the_corpus_is_skipped_with_a_message(tmp_path, capsys) -> None:
    from bonepose._workflow.osim_study import main

    assert main(["--corpus", str(tmp_path / "absent"), "--out", str(tmp_path / "out")]) == 0
    assert "osim-study: skipped: the corpus" in capsys.readouterr().out and not (tmp_path / "out").exists()


def test_the_figure_draws_from_the_tables() -> None:
    from bonepose.viz.studies import fig_osim_study

    rules = {"hip_centre": ["bell", "given", "bell", "given"], "knee_flexion_offset_deg": [-3.0, -1.0, -4.0, 0.5],
             "hjc_distance_cm": [3.0, 0.3, 2.5, 0.2]}  # fmt: skip
    weighting = {"coordinate": ["knee_angle_r"] * 2, "weighting": ["setup", "trial_mean"], "rms_error_mean": [1.3, 1.0]}
    fig = fig_osim_study(rules, weighting)
    assert len(fig.axes) == 3
    assert len(fig_osim_study(rules, None).axes) == 2
