"""Real trials in: C3D and TRC readers, the CLI, and agreement with OpenSim IK and Plug-in Gait."""

from __future__ import annotations

import json

import numpy as np
import pytest

from bonepose.angles import joint_angles
from bonepose.calibration.static import calibrate
from bonepose.experiment.metrics import joint_centres
from bonepose.io import load_markermap, read_trc
from bonepose.io.c3d import read_c3d, read_c3d_points, write_c3d
from bonepose.io.mot import read_mot
from bonepose.io.poses import read_poses
from bonepose.io.trial import MarkerTrial
from bonepose.methods import reconstruct
from bonepose.model import Model
from bonepose.studies.realdata import (
    angle_agreement,
    match_times,
    opensim_joint_centres,
    opensim_reference,
    pig_reference,
)
from bonepose.viz.recording import read_recording
from helpers import MAPS, PIG, S01, run_cli


def test_c3d_reader_units_axes_and_known_values():
    t = read_c3d(PIG / "Static_trial.c3d")
    assert t.rate_hz == 120.0 and t.n_frames == 498 and t.meta["units"] == "mm"
    assert {"RASI", "LASI", "RPSI", "LPSI", "RTHI", "RKNE", "RTIB", "RANK"} <= set(t.labels)
    raw = read_c3d_points(PIG / "Static_trial.c3d", ["RASI"])["RASI"][0] / 1000.0
    np.testing.assert_allclose(t.positions[0, t.labels.index("RASI")], [raw[0], raw[2], -raw[1]])  # Z-up -> Y-up
    # standing: the ASIS is about a metre above the floor on the new vertical axis
    assert (
        0.6 < np.nanmean(t.positions[:, t.labels.index("RASI"), 1]) < 1.2
    )  # the ASIS is high on the new vertical axis


def test_c3d_gap_reads_back_as_nan_at_exactly_those_frames(tmp_path, rng):
    pos = rng.normal(size=(30, 3, 3))
    pos[5:9, 1] = np.nan
    pos[20, 2] = np.nan
    write_c3d(tmp_path / "g.c3d", MarkerTrial(("A", "B", "C"), pos, 100.0, np.arange(30) / 100.0))
    back = read_c3d(tmp_path / "g.c3d")
    np.testing.assert_array_equal(np.isnan(back.positions[..., 0]), np.isnan(pos[..., 0]))
    np.testing.assert_allclose(back.positions, pos, atol=1e-6, equal_nan=True)


def test_y_up_and_z_up_inputs_give_the_same_poses(tmp_path):
    static, walk = read_trc(S01 / "subject01_static.trc"), read_trc(S01 / "subject01_walk1.trc")
    write_c3d(tmp_path / "s.c3d", static)
    write_c3d(tmp_path / "w.c3d", walk)
    mm = load_markermap(MAPS / "opensim_gait2354.yaml")
    angles = []
    for s, w in ((static, walk), (read_c3d(tmp_path / "s.c3d"), read_c3d(tmp_path / "w.c3d"))):
        m = calibrate(s, mm, ("right", "left"))
        rec = reconstruct("gom", m, w.select(list(m.marker_labels)))
        angles.append(joint_angles(m, rec.poses))
    for j in angles[0]:
        np.testing.assert_allclose(angles[1][j], angles[0][j], atol=1e-4)  # C3D stores float32


def _cli(*args: str):
    return run_cli("reconstruct", *args)


@pytest.fixture(scope="module")
def subject01_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("s01") / "out"
    r = _cli(
        "--static",
        str(S01 / "subject01_static.trc"),
        "--trial",
        str(S01 / "subject01_walk1.trc"),
        "--markers",
        str(MAPS / "opensim_gait2354.yaml"),
        "--side",
        "both",
        "--out",
        str(out),
    )
    assert r.returncode == 0, r.stderr
    return out


@pytest.fixture(scope="module")
def pig_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("pig") / "out"
    r = _cli(
        "--static",
        str(PIG / "Static_trial.c3d"),
        "--trial",
        str(PIG / "Movement_trial.c3d"),
        "--markers",
        str(MAPS / "plugin_gait.yaml"),
        "--vsk",
        str(PIG / "Test.vsk"),
        "--progress",
        "--out",
        str(out),
    )
    assert r.returncode == 0, r.stderr
    assert (
        "323/323 frames" in r.stderr and "calibrated pelvis" in r.stderr and "wrote poses.parquet" in r.stderr
    )  # progress, asked for
    return out


@pytest.mark.parametrize("which", ["subject01_out", "pig_out"])
def test_cli_outputs_open(which, request):
    out = request.getfixturevalue(which)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["frames_converged"] == summary["frames"] and summary["frames_flagged"] == 0
    t, cols = read_mot(out / "angles.mot")
    assert t.size == summary["frames"] and {"hip_flexion_r", "knee_angle_r", "hip_flexion_l", "knee_angle_l"} <= set(
        cols
    )
    data = read_recording(out / "recording.rrd")
    f, _ = data["/world/gom/segments/shank_l"]["Transform3D:translation"]
    np.testing.assert_array_equal(np.sort(f), np.arange(summary["frames"]))
    assert any(k.startswith("/residuals/gom/") for k in data)
    poses, _, flags = read_poses(out / "poses.parquet")
    assert poses.segments == ("pelvis", "thigh_r", "shank_r", "thigh_l", "shank_l")
    assert flags["converged"].all()


def test_mot_signs_follow_opensim(subject01_out):
    t, cols = read_mot(subject01_out / "angles.mot")
    ref_t, ref = read_mot(S01 / "subject01_walk1_ik_reference.mot")
    i, k = match_times(t, ref_t)
    assert np.corrcoef(cols["knee_angle_r"][i], ref["knee_angle_r"][k])[0, 1] > 0.98  # both negative in flexion


def test_against_opensim_ik(subject01_out):
    """Flexion agrees (r >= 0.98, offset-removed RMS <= 3 deg at the hip); the hip centres differ by a constant offset."""
    model = Model.load(subject01_out / "model.json")
    poses, t, _ = read_poses(subject01_out / "poses.parquet")
    ang = {k: np.degrees(v) for k, v in joint_angles(model, poses).items()}
    ref_t, mot = read_mot(S01 / "subject01_walk1_ik_reference.mot")
    i, k = match_times(t, ref_t)
    centres = joint_centres(model, poses)
    for side, sfx in (("right", "r"), ("left", "l")):
        ref = opensim_reference(ref_t, mot, side)
        hip = angle_agreement(ang[f"hip_{sfx}"][i, 0], ref[("hip", "flexion")][k])
        knee = angle_agreement(ang[f"knee_{sfx}"][i, 0], ref[("knee", "flexion")][k])
        assert hip["correlation"] >= 0.98 and knee["correlation"] >= 0.98, (side, hip, knee)
        assert hip["rms_offset_removed_deg"] <= 3.0, hip
        assert knee["rms_offset_removed_deg"] <= 4.0, (
            knee
        )  # OpenSim's 1-DOF coupled knee vs our ball knee: 3.1 / 3.7 deg
        # Bell's HJC vs OpenSim's scaled-model HJC: ~5 cm apart, but by a nearly constant offset in the pelvis frame
        tb, body = opensim_joint_centres(S01 / "subject01_walk1_body_poses_opensim46.csv", side)
        jb, kb = match_times(t, tb, tol=0.005)
        d = np.einsum("nji,nj->ni", poses.R[jb, 0], body["HJC"][kb] - centres[f"HJC_{sfx}"][jb])
        assert np.all(d.std(axis=0) < 0.01), d.std(axis=0)
        assert np.linalg.norm(d.mean(axis=0)) > 0.03  # the offset is real: the two HJC definitions differ


def test_against_plugin_gait(pig_out):
    model = Model.load(pig_out / "model.json")
    poses, _, _ = read_poses(pig_out / "poses.parquet")
    ang = {k: np.degrees(v) for k, v in joint_angles(model, poses).items()}
    points = read_c3d_points(PIG / "Movement_trial.c3d", ["RHipAngles", "RKneeAngles", "LHipAngles", "LKneeAngles"])
    for side, sfx in (("right", "r"), ("left", "l")):
        ref = pig_reference(points, side)
        for joint in ("hip", "knee"):
            a = angle_agreement(ang[f"{joint}_{sfx}"][:, 0], ref[(joint, "flexion")])
            assert a["correlation"] >= 0.95, (side, joint, a)


@pytest.mark.parametrize("method", ["som", "dm"])
def test_per_segment_methods_refuse_two_marker_segments(tmp_path, method):
    out = tmp_path / "o"
    r = _cli(
        "--static",
        str(PIG / "Static_trial.c3d"),
        "--trial",
        str(PIG / "Movement_trial.c3d"),
        "--markers",
        str(MAPS / "plugin_gait.yaml"),
        "--method",
        method,
        "--out",
        str(out),
    )
    assert r.returncode == 1
    assert f"segment thigh_r: has 2 cluster markers; {method.upper()} needs 3 per segment" in r.stderr
    assert "Traceback" not in r.stderr and not out.exists()


def test_cli_bad_input_is_one_line(tmp_path):
    out = tmp_path / "o"
    r = _cli(
        "--static",
        str(tmp_path / "nope.trc"),
        "--trial",
        str(S01 / "subject01_walk1.trc"),
        "--markers",
        str(MAPS / "opensim_gait2354.yaml"),
        "--out",
        str(out),
    )
    assert r.returncode == 1 and "nope.trc: file not found" in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()


@pytest.mark.parametrize("ankle", ["ball", "hinge"])
def test_feet_on_subject01(tmp_path, ankle):
    out = tmp_path / "o"
    r = _cli(
        "--static",
        str(S01 / "subject01_static.trc"),
        "--trial",
        str(S01 / "subject01_walk1.trc"),
        "--markers",
        str(MAPS / "opensim_gait2354.yaml"),
        "--feet",
        ankle,
        "--out",
        str(out),
    )
    assert r.returncode == 0, r.stderr
    model = Model.load(out / "model.json")
    assert model.names == ("pelvis", "thigh_r", "shank_r", "foot_r", "thigh_l", "shank_l", "foot_l")
    assert model.segment("foot_r").joint.kind == ankle
    s = json.loads((out / "summary.json").read_text())
    assert s["frames_converged"] == 151 and s["residual_rms_mm"]["foot_r"] < 20


def test_feet_zero_noise_recovery(rng):
    """A model with feet and hinge ankles recovers its own noise-free motion exactly."""
    from bonepose.model import Coordinates
    from bonepose.so3 import exp_so3

    model = calibrate(
        read_trc(S01 / "subject01_static.trc"),
        load_markermap(MAPS / "opensim_gait2354.yaml"),
        ("right", "left"),
        feet="hinge",
    )
    n = 20
    # modest joint rotations about the calibration posture, so the SOM start is meaningful
    rot = exp_so3(rng.normal(scale=0.3, size=(n, model.n_segments, 3)))
    for i, s in enumerate(model.segments[1:], start=1):
        rot[:, i] = s.joint.project(rot[:, i])
    q = Coordinates(rng.normal(scale=0.1, size=(n, 3)), rot)
    poses = model.forward(q)
    rec = reconstruct("gom", model, model.markers(poses))
    assert np.abs(rec.poses.R - poses.R).max() < 1e-6 and np.abs(rec.poses.p - poses.p).max() < 1e-6
