"""The centre study: its displaced models, its scoring against the paper's, SCoRE's artefact-free check, its report."""

from dataclasses import replace

import numpy as np
import pytest

import bonepose.studies.centres as cs
from bonepose.experiment.simulation import score_trials


def test_the_conditions_and_the_displaced_models(model):
    names = [c.name for c in cs.conditions([0.01, 0.02])]
    assert names == ["none", "harrington_sd", "x+1cm", "x+2cm", "y+1cm", "y+2cm", "z+1cm", "z+2cm"]
    same = cs.displaced(model, np.zeros(3))
    for a, b in zip(model.segments, same.segments, strict=True):
        assert (
            np.abs(a.marker_local - b.marker_local).max() <= 1e-15
            and np.abs(a.joint_centre - b.joint_centre).max() <= 1e-15
        )
    moved = cs.displaced(model, np.array([0.0, 0.0, 0.02]))
    for side, sign in (("right", 1.0), ("left", -1.0)):
        if side in model.meta["hip_joint_centres_m"]:
            d = np.subtract(moved.meta["hip_joint_centres_m"][side], model.meta["hip_joint_centres_m"][side])
            assert d == pytest.approx([0.0, 0.0, 0.02 * sign], abs=1e-12)  # lateral on each side
    assert moved.segments[0].marker_local == pytest.approx(
        model.segments[0].marker_local, abs=1e-15
    )  # the pelvis is untouched


def test_with_the_true_centre_the_study_scores_gom_as_the_paper_does(model, truth, sim):
    s = replace(sim, trials=3)
    rec = cs.study_records(model, truth, s, [cs.Condition("none", "", (0.0, 0.0, 0.0))], methods=("gom",))
    paper = score_trials(model, truth, s, "gom")
    for k, trial in enumerate(paper):
        want = {
            (m, j, sd, c): v
            for m, j, sd, c, v in zip(
                trial["measure"], trial["joint"], trial["side"], trial["component"], trial["value"], strict=True
            )
            if m in cs.MEASURES
        }
        got = {
            (m, j, sd, c): v
            for t, m, j, sd, c, v in zip(
                rec["trial"], rec["measure"], rec["joint"], rec["side"], rec["component"], rec["value"], strict=True
            )
            if t == k
        }
        assert got == want


def test_gom_sc_undoes_most_of_an_anterior_hip_centre_error_under_the_papers_artefact(model, truth, sim):
    s = replace(sim, trials=5)
    rec = cs.study_records(model, truth, s, [cs.Condition("x+2cm", "x", (0.02, 0.0, 0.0))], methods=("gom", "gom_sc"))
    hjc = {
        m: [
            v
            for mm, meas, j, sd, v in zip(
                rec["method"], rec["measure"], rec["joint"], rec["side"], rec["value"], strict=True
            )
            if mm == m and meas == "joint_centre_error_cm" and j == "HJC" and sd == "right"
        ]
        for m in ("gom", "gom_sc")
    }
    assert np.mean(hjc["gom"]) == pytest.approx(2.0, abs=0.3)
    assert np.mean(hjc["gom_sc"]) < 0.7 * np.mean(hjc["gom"])


def test_score_finds_the_true_centre_without_artefact_and_the_report_says_what_it_found(model, truth, sim):
    s = replace(sim, trials=4)
    sweep = cs.score_sweep(model, truth, s, [0.0, 1.0], ci_seed=1)
    zero = [k for k, x in enumerate(sweep["scale"]) if x == 0.0]
    assert zero and all(sweep["mean_error_cm"][k] < 1e-6 for k in zero)
    rec = cs.study_records(model, truth, s, cs.conditions([0.02]))
    summ, tests = cs.summary_table(rec, ci_seed=1), cs.tests_table(rec)
    assert set(summ["n_trials"]) == {4}  # every condition pools its trials, the random draw's too
    assert set(tests["n_trials"]) == {4}
    text = cs.study_report(
        {"sinusoid": summ}, {"sinusoid": tests}, sweep, offsets_m=[0.02], hip_range_deg=(40.0, 12.0, 9.0)
    )
    for phrase in (
        "How fast each method degrades",
        "GOM against SOM",
        "SCoRE from the same trial",
        "gom_sc against GOM",
        "Why SCoRE cannot",
    ):
        assert phrase in text
    assert set(tests["method"]) == {"dm", "som", "gom_score", "gom_sc"}
