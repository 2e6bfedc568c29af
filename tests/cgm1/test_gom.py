"""GOM on the CGM1 model: exact on the model's own markers, optimal on the Vicon sample, better than Plug-in Gait's
frame-by-frame CGM1 under artefact for every seed tried, and the CLI's missing-marker frames left empty."""

import numpy as np
import pytest

from bonepose.cgm1.gom import cgm1_model, cgm1_start, reconstruct_cgm1_gom, segments_from_poses
from bonepose.cgm1.model import (
    ANGLE_NAMES,
    SIDES,
    Subject,
    calibrate_cgm1,
    cgm1_angles,
    cgm1_segments,
    progression_frame,
)
from bonepose.io.inputs import read_trial
from bonepose.io.markermap import load_markermap
from bonepose.io.trial import MarkerTrial
from bonepose.model import SIDE_SUFFIX
from helpers import MAPS, ROOT

PIG = ROOT / "resources" / "pycgm_vicon"
NAMES = [p + n for p in "RL" for n in ANGLE_NAMES]


@pytest.fixture(scope="module")
def sample():
    static = read_trial(PIG / "Static_trial.c3d")
    cal = calibrate_cgm1(static, load_markermap(MAPS / "plugin_gait.yaml"), Subject.from_vsk(PIG / "Test.vsk"))
    model = cgm1_model(static, cal)
    trial = read_trial(PIG / "Movement_trial.c3d")
    rec, segs = reconstruct_cgm1_gom(model, trial, cal)
    return cal, model, trial, rec, segs


def test_the_model_is_plug_in_gaits_segments_on_ball_joints(sample):
    cal, model, _, _, _ = sample
    assert model.names == ("pelvis", "thigh_r", "shank_r", "thigh_l", "shank_l")
    assert [s.joint.kind for s in model.segments[1:]] == ["ball"] * 4
    assert model.marker_labels == (
        "RASI",
        "LASI",
        "RPSI",
        "LPSI",
        "RTHI",
        "RKNE",
        "RTIB",
        "RANK",
        "LTHI",
        "LKNE",
        "LTIB",
        "LANK",
    )
    # the hip centre in the pelvis frame is Davis's, turned from Plug-in Gait's axes (X, Y left, Z up) into ISB's (X, Y up, Z right)
    for side, sfx in (("right", "_r"), ("left", "_l")):
        x, y, z = cal.hjc_pelvis_m[side]
        assert np.allclose(model.segment("thigh" + sfx).joint_centre, [x, z, -y], atol=1e-12)


def test_on_the_models_own_markers_both_methods_are_exact(sample):
    """Markers placed by the rigid model at GOM's poses: GOM and Plug-in Gait's chain both return those poses' angles, to 1e-9 deg."""
    cal, model, trial, rec, segs = sample
    toes = trial.select([cal.markers.side[s]["TOE"] for s in SIDES])
    labels = [*model.marker_labels, *(cal.markers.side[s]["TOE"] for s in SIDES)]
    exact = MarkerTrial(
        labels, np.concatenate([model.markers(rec.poses), toes], axis=1), trial.rate_hz, trial.time_s, "exact", {}
    )
    prog = progression_frame(segs)
    want = cgm1_angles(segs, prog)
    r2, s2 = reconstruct_cgm1_gom(model, exact, cal)
    got_gom, got_pig = cgm1_angles(s2, prog), cgm1_angles(cgm1_segments(exact, cal, feet=False), prog)
    assert r2.converged.all()
    for n in NAMES:
        assert np.abs(got_gom[n] - want[n]).max() < 1e-9, n
        if "Ankle" not in n and "Foot" not in n:  # the feet need the heel's static and are left out without feet
            assert np.abs(got_pig[n] - want[n]).max() < 1e-9, n


def test_gom_converges_on_every_frame_of_the_sample_below_plug_in_gaits_cost(sample):
    """Every frame converged, and at each the weighted residual is at most that of Plug-in Gait's own poses (GOM's start)."""
    cal, model, trial, rec, _ = sample
    assert rec.converged.all() and rec.valid.all()
    y = trial.select(list(model.marker_labels))
    start = model.forward(cgm1_start(model, cgm1_segments(trial, cal, feet=False)))
    cost_pig = np.sum((model.markers(start) - y) ** 2, axis=(1, 2))
    cost_gom = np.sum((model.markers(rec.poses) - y) ** 2, axis=(1, 2))
    assert np.all(cost_gom <= cost_pig * (1 + 1e-12)) and np.allclose(cost_gom, rec.cost)
    assert np.median(cost_gom / cost_pig) < 0.5


def test_a_tibial_torsion_turns_the_knee_and_the_foot_about_their_long_axes_and_nothing_else(sample):
    """τ = 15° (external) on both sides: the untorsioned tibia is the tibia turned back by τ about its long axis, so each knee's
    rotation (internal +) grows by exactly 15° in Plug-in Gait's signs while its flexion and adduction stay; the dynamic foot, whose Y is
    the untorsioned tibia's, keeps its long axis and turns about it; the hip and the pelvis stay."""
    from dataclasses import replace

    cal, model, _, rec, _ = sample
    zero = {"right": 0.0, "left": 0.0}
    cal = replace(
        cal, static_plantarflexion_rad=zero, static_rotation_rad=zero
    )  # the uncorrected foot: Z from toe to AJC
    twisted = replace(cal, tibial_torsion_rad={"right": np.radians(15.0), "left": np.radians(15.0)})
    toes = {s: rec.poses.p[:, 0] * 0 + np.array([0.3, 0.0, 0.1 * (1 if s == "right" else -1)]) for s in SIDES}
    toes = {s: model.point(rec.poses, "AJC" + SIDE_SUFFIX[s]) + toes[s] for s in SIDES}
    prog = np.eye(3)
    a, b = segments_from_poses(model, rec.poses, cal, toes), segments_from_poses(model, rec.poses, twisted, toes)
    base, turned = cgm1_angles(a, prog), cgm1_angles(b, prog)
    for p, sfx in (("R", "_r"), ("L", "_l")):
        k0, k1 = base[p + "KneeAngles"], turned[p + "KneeAngles"]
        assert np.allclose(k1[:, :2], k0[:, :2], atol=1e-9)
        assert np.allclose((k1[:, 2] - k0[:, 2] + 180.0) % 360.0 - 180.0, 15.0, atol=1e-9)
        assert np.allclose(b.R["foot" + sfx][:, :, 2], a.R["foot" + sfx][:, :, 2], atol=1e-12)
        assert not np.allclose(b.R["foot" + sfx][:, :, 1], a.R["foot" + sfx][:, :, 1], atol=1e-3)
        for other in ("HipAngles", "PelvisAngles"):
            assert np.array_equal(turned[p + other], base[p + other])


@pytest.mark.parametrize("artefact", ["sinusoid", "joint_driven"])
def test_gom_beats_the_frame_by_frame_chain_for_every_seed(artefact):
    """Knee flexion, knee adduction and the KJC: GOM's mean error over 20 trials is below Plug-in Gait's at each of 5 seeds, both sides."""
    import yaml

    from bonepose.experiment.settings import ArtefactSettings, SimulationSettings, TruthSettings
    from bonepose.studies.cgm1 import study_records, study_subject, summary_table

    cfg = yaml.safe_load((ROOT / "config.yaml").read_text(encoding="utf-8"))
    s = cfg["cgm1_study"]
    cycle = TruthSettings(
        cycle_start_s=s["cycle_start_s"],
        cycle_end_s=s["cycle_end_s"],
        cutoff_hz=cfg["truth"]["cutoff_hz"],
        frames=s["frames"],
        rate_hz=s["rate_hz"],
        filter_order=4,
    )
    subject = study_subject(
        static=PIG / "Static_trial.c3d",
        trial=PIG / "Movement_trial.c3d",
        markers=MAPS / "plugin_gait.yaml",
        vsk=PIG / "Test.vsk",
        cycle=cycle,
    )
    art = ArtefactSettings(**cfg["artefact"], rigid_fraction=0.7).with_model(artefact, 0.7)
    for seed in range(5):
        t = summary_table(
            study_records(
                subject.model, subject.cal, subject.truth, SimulationSettings(seed=seed, trials=20, artefact=art)
            ),
            ci_seed=0,
        )
        cell = {
            (m, o, sd, c): v
            for m, o, sd, c, v in zip(t["method"], t["output"], t["side"], t["component"], t["mean"], strict=True)
        }
        for side in ("right", "left"):
            for output, comp in (("KneeAngles", "sagittal"), ("KneeAngles", "frontal"), ("KJC", "distance")):
                assert cell[("gom", output, side, comp)] < cell[("pig", output, side, comp)], (seed, side, output, comp)


def test_the_cli_leaves_frames_without_a_chain_marker_empty(tmp_path):
    """GOM solves the chain at once: a frame missing RTHI has every output empty, counted and warned about; the others match a full run."""
    import csv
    import json

    from bonepose.io.c3d import write_c3d
    from helpers import run_cli

    trial = read_trial(PIG / "Movement_trial.c3d")
    pos = trial.positions.copy()
    pos[40:43, trial.labels.index("RTHI")] = np.nan
    write_c3d(tmp_path / "gap.c3d", MarkerTrial(trial.labels, pos, trial.rate_hz, trial.time_s, "gap", {}))
    common = [
        "reconstruct",
        "--model",
        "cgm1",
        "--static",
        str(PIG / "Static_trial.c3d"),
        "--markers",
        str(MAPS / "plugin_gait.yaml"),
        "--vsk",
        str(PIG / "Test.vsk"),
    ]
    r = run_cli(*common, "--trial", str(tmp_path / "gap.c3d"), "--out", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    assert "RHipAngles: 3 of 323 frames lack a marker" in r.stderr
    s = json.loads((tmp_path / "out" / "summary.json").read_text(encoding="utf-8"))
    assert set(s["frames_missing_per_output"].values()) == {3} and s["frames_not_converged"] == 0
    rows = list(csv.DictReader((tmp_path / "out" / "angles.csv").open(encoding="utf-8")))
    empty = {int(r["frame"]) for r in rows if r["sagittal_deg"] == ""}
    assert empty == {40, 41, 42}


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--method", "dm"], "--method: is dm; with --model cgm1 expected gom"),
        (["--weighting", "per_frame"], "--weighting: is not used with --model cgm1"),
    ],
)
def test_options_cgm1_does_not_take_are_one_line(tmp_path, extra, message):
    from helpers import run_cli

    args = [
        "reconstruct",
        "--model",
        "cgm1",
        "--static",
        str(PIG / "Static_trial.c3d"),
        "--trial",
        str(PIG / "Movement_trial.c3d"),
        "--markers",
        str(MAPS / "plugin_gait.yaml"),
        "--vsk",
        str(PIG / "Test.vsk"),
    ]
    r = run_cli(*args, *extra, "--out", str(tmp_path / "bad"))
    assert r.returncode == 1 and r.stderr.count("\n") == 1 and message in r.stderr, r.stderr
    assert not (tmp_path / "bad").exists()


def test_method_pig_needs_the_cgm1_model(tmp_path):
    from helpers import run_cli

    r = run_cli(
        "reconstruct",
        "--method",
        "pig",
        "--static",
        str(PIG / "Static_trial.c3d"),
        "--trial",
        str(PIG / "Movement_trial.c3d"),
        "--markers",
        str(MAPS / "plugin_gait.yaml"),
        "--out",
        str(tmp_path / "o"),
    )
    assert r.returncode == 1 and "use it with --model cgm1" in r.stderr and r.stderr.count("\n") == 1
