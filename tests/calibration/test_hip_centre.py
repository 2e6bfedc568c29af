"""Hip-centre regressions (Bell, Harrington, Hara) by their published formulas, and calibrate() with each rule."""

import numpy as np
import pytest

from bonepose.calibration.hip_centre import HipCentre, bell, hara, harrington
from bonepose.calibration.static import calibrate
from bonepose.exceptions import InputError
from bonepose.io.inputs import read_trial
from bonepose.io.markermap import load_markermap
from helpers import MAPS, STATIC


def test_regressions_by_their_published_numbers():
    # Harrington 2007 for PW 250 mm, PD 150 mm: x = -0.24*150 - 9.9, y = -0.30*250 - 10.9, z = 0.33*250 + 7.3 (mm)
    np.testing.assert_allclose(harrington(0.25, 0.15, +1), [-0.0459, -0.0859, 0.0898], atol=1e-12)
    np.testing.assert_allclose(harrington(0.25, 0.15, -1), [-0.0459, -0.0859, -0.0898], atol=1e-12)
    # Hara 2016 for LL 900 mm: x = 11 - 0.063*900, y = -9 - 0.078*900, z = 8 + 0.086*900 (mm)
    np.testing.assert_allclose(hara(0.9, +1), [-0.0457, -0.0792, 0.0854], atol=1e-12)
    np.testing.assert_allclose(bell(0.25, -1), [-0.0475, -0.075, -0.09], atol=1e-12)


@pytest.fixture(scope="module")
def subject01():
    return read_trial(STATIC), load_markermap(MAPS / "opensim_gait2354.yaml")


@pytest.mark.parametrize("rule", ["bell", "harrington", "hara"])
def test_calibrate_places_each_rules_centre_and_says_which(subject01, rule):
    st, mm = subject01
    m = calibrate(st, mm, ("right", "left"), hip=HipCentre(rule))
    for side, sfx in (("right", "_r"), ("left", "_l")):
        c = m.segment(f"thigh{sfx}").joint_centre
        np.testing.assert_allclose(c, m.meta["hip_joint_centres_m"][side], atol=0)
        assert (c[2] > 0) == (side == "right") and -0.10 < c[1] < -0.05 and -0.08 < c[0] < -0.02
    assert m.meta["hip_joint_centre"] == HipCentre(rule).label()


def test_harrington_uses_the_sacrum_as_the_posterior_point(subject01):
    st, mm = subject01
    m = calibrate(st, mm, ("right",), hip=HipCentre("harrington"))
    pl = mm.pelvis.landmarks
    pos = {k: np.nanmean(st.positions[:, st.labels.index(v)], axis=0) for k, v in pl.items()}
    depth = np.linalg.norm(0.5 * (pos["asis_r"] + pos["asis_l"]) - pos["sacrum"])
    width = np.linalg.norm(pos["asis_r"] - pos["asis_l"])
    np.testing.assert_allclose(
        m.segment("thigh_r").joint_centre, harrington(width, depth, +1), atol=2e-4
    )  # robust vs plain mean


def test_a_given_centre_is_used_as_given_and_checked(subject01):
    st, mm = subject01
    m = calibrate(st, mm, ("right",), hip=HipCentre("given", {"right": (-0.08, -0.1, 0.085)}))
    np.testing.assert_array_equal(m.segment("thigh_r").joint_centre, [-0.08, -0.1, 0.085])
    with pytest.raises(InputError, match="wrong side"):
        calibrate(st, mm, ("right",), hip=HipCentre("given", {"right": (-0.08, -0.1, -0.085)}))
    with pytest.raises(InputError, match="expected 0.02 to 0.30 m"):
        calibrate(st, mm, ("right",), hip=HipCentre("given", {"right": (-80.0, -100.0, 85.0)}))  # millimetres
    with pytest.raises(InputError, match="no point for the left side"):
        calibrate(st, mm, ("right", "left"), hip=HipCentre("given", {"right": (-0.08, -0.1, 0.085)}))


def test_an_unknown_rule_is_refused():
    with pytest.raises(InputError, match="expected one of bell, harrington, hara, functional, given"):
        HipCentre("davis")


def _cli(tmp_path, *extra):
    from helpers import WALK, run_cli

    return run_cli(
        "reconstruct",
        "--static",
        str(STATIC),
        "--trial",
        str(WALK),
        "--markers",
        str(MAPS / "opensim_gait2354.yaml"),
        "--out",
        str(tmp_path / "out"),
        *extra,
    )


def test_the_cli_uses_harrington_by_default_and_says_so(tmp_path):
    import json

    r = _cli(tmp_path)
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert (
        s["joint_centres"]["hip_rule"] == "Harrington et al. 2007" and s["joint_centres"]["knee_axis"] == "epicondyles"
    )
    assert -5.0 <= s["static_check"]["angles_deg"]["right"]["knee_flexion"] <= 15.0  # Bell's reads -5.6 deg


def test_a_functional_hip_from_walking_alone_is_refused_in_one_line_or_replaced_with_a_warning(tmp_path):
    import json

    r = _cli(tmp_path, "--hip-centre", "functional")
    assert r.returncode == 1 and r.stderr.count("\n") == 1 and "does not determine the right hip centre" in r.stderr
    assert not (tmp_path / "out").exists()
    r = _cli(tmp_path, "--hip-centre", "functional", "--functional-fallback", "harrington")
    assert r.returncode == 0 and r.stderr.count("Harrington et al. 2007's centre used instead") == 2
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert (
        s["joint_centres"]["functional"]["right"]["hip"]["determined"] is False
        and len(s["joint_centres"]["warnings"]) == 2
    )


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (
            ("--hip-centre", "given", "--hip-given-right", "-88,-109,83", "--hip-given-left", "-92,-103,-88"),
            "expected 0.02 to 0.30 m",
        ),
        (("--hip-given-right", "-0.088,-0.109,0.083"), "used only with --hip-centre given"),
        (("--hip-centre", "given", "--hip-given-right", "-0.088,-0.109"), "expected three numbers X,Y,Z in metres"),
        (
            ("--functional", str(STATIC)),
            "used only with --hip-centre functional, --knee-axis sara or --ankle-axis sara",
        ),
        (("--hip-centre", "davis"), "invalid choice"),
        (("--ankle-axis", "sara"), "a functional ankle axis needs the feet"),
        (("--feet", "ball", "--ankle-axis", "sara"), "does not determine the right ankle's axis"),
    ],
)
def test_bad_joint_centre_options_are_one_line(tmp_path, extra, message):
    r = _cli(tmp_path, *extra)
    assert r.returncode in (1, 2) and r.stderr.count("\n") == 1 and message in r.stderr, r.stderr
    assert r.stderr.startswith("bonepose: error: ")


@pytest.mark.slow
def test_the_real_data_stage_compares_every_hip_rule(run_dir):
    """OpenSim's own hip centres given: hip adduction follows OpenSim's; SCoRE from the walk is refused, with Harrington's in its place."""
    import pandas as pd

    t = pd.read_csv(run_dir / "results" / "tables" / "realdata_hip_centres.csv")
    assert set(t.hip_centre[t.reference == "opensim_ik"]) == {
        "bell",
        "harrington",
        "hara",
        "functional",
        "given",
        "harrington+sara",
        "given+sara",
        "harrington+gom_sc",
    }
    given = t[(t.reference == "opensim_ik") & (t.hip_centre == "given")]
    assert (given.hip_adduction_r >= 0.9).all() and (given.hjc_distance_cm <= 1.0).all()
    # with SARA's knee centres as well, the knee's flexion offset against OpenSim is within 2 deg on both sides
    given_sara = t[(t.reference == "opensim_ik") & (t.hip_centre == "given+sara")]
    assert (
        (given_sara.knee_flexion_offset_deg.abs() <= 2.0).all()
        and (given_sara.hip_adduction_r >= 0.9).all()
        and (given_sara.hjc_distance_cm <= 1.0).all()
    )
    bell = t[(t.reference == "opensim_ik") & (t.hip_centre == "bell")]
    assert (given.hjc_distance_cm.to_numpy() < bell.hjc_distance_cm.to_numpy() / 3).all()
    functional = t[(t.reference == "opensim_ik") & (t.hip_centre == "functional")]
    assert functional.note.str.contains("does not determine").all()
    harrington = t[(t.reference == "opensim_ik") & (t.hip_centre == "harrington")]
    assert (functional.knee_flexion_offset_deg.to_numpy() == harrington.knee_flexion_offset_deg.to_numpy()).all()
    assert (
        t[(t.reference == "opensim_ik") & (t.hip_centre == "harrington")].static_knee_flexion_deg.between(-5, 15).all()
    )
    # the Plug-in Gait sample: its two-marker thighs cannot be fitted by SCoRE (refused, Harrington's instead), and with its
    # own hip centres (RFEP, LFEP) given the HJC is theirs while the knee's offset, its CGM1 definitions, stays
    pig = t[t.reference == "plugin_gait"]
    assert set(pig.hip_centre) == {"bell", "harrington", "hara", "functional", "given", "harrington+gom_sc"}
    assert pig[pig.hip_centre == "functional"].note.str.contains("cannot be fitted").all()
    pig_given = pig[pig.hip_centre == "given"]
    assert (pig_given.hjc_distance_cm < 0.5).all() and (pig_given.knee_flexion_offset_deg > 10).all()
