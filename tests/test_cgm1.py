"""CGM1 (Plug-in Gait) frame by frame against the Vicon sample's own Plug-in Gait output, and its bad inputs."""

import numpy as np
import pytest

from bonepose.cgm1 import ANGLE_NAMES, Subject, calibrate_cgm1, cgm1_angles, cgm1_segments, chord, progression_frame
from bonepose.exceptions import InputError
from bonepose.io.c3d import read_c3d
from bonepose.io.markermap import load_markermap
from bonepose.labtrial import read_trial
from helpers import MAPS, ROOT

PIG = ROOT / "resources" / "pycgm_vicon"


@pytest.fixture(scope="module")
def run():
    subject = Subject.from_vsk(PIG / "Test.vsk")
    cal = calibrate_cgm1(read_trial(PIG / "Static_trial.c3d"), load_markermap(MAPS / "plugin_gait.yaml"), subject)
    segs = cgm1_segments(read_trial(PIG / "Movement_trial.c3d"), cal)
    return cal, segs, cgm1_angles(segs, progression_frame(segs))


def test_every_angle_of_the_sample_is_plug_in_gaits_own(run):
    """All five outputs, three components, both sides, 323 frames: within 1e-4 deg (the issue asks 0.5 deg mean, 2 deg max)."""
    _, _, ang = run
    names = [p + n for p in "RL" for n in ANGLE_NAMES]
    ref = read_c3d(PIG / "Movement_trial.c3d", labels=names, vertical="Y")  # angle points: no axis mapping, stored in "mm" = deg
    for k, n in enumerate(names):
        r = 1e3 * ref.positions[:, k]
        assert ang[n].shape == (323, 3) and np.isfinite(ang[n]).all()
        assert np.abs(ang[n] - r).max() < 1e-4, (n, np.abs(ang[n] - r).max(axis=0))


def test_joint_centres_and_segment_axes_are_plug_in_gaits_bones(run):
    """HJC = the femur's proximal point, KJC = its origin, AJC = the tibia's origin (to 1 µm); each segment's axes point at its bone points."""
    _, segs, _ = run
    for side, sfx in (("R", "_r"), ("L", "_l")):
        b = read_c3d(PIG / "Movement_trial.c3d", labels=[f"{side}{x}" for x in ("FEP", "FEO", "TIO", "FEA", "FEL", "TIA", "TIL", "FOA", "FOL", "FOP", "FOO")])
        p = {lab[1:]: b.positions[:, k] for k, lab in enumerate(b.labels)}
        for centre, bone in (("HJC", "FEP"), ("KJC", "FEO"), ("AJC", "TIO")):
            assert np.linalg.norm(segs.centres[centre + sfx] - p[bone], axis=1).max() < 1e-6
        for seg, origin, axes in ((f"femur{sfx}", "FEO", ("FEA", "FEL", "FEP")), (f"tibia{sfx}", "TIO", ("TIA", "TIL", None)), (f"foot{sfx}", "FOO", ("FOA", "FOL", "FOP"))):
            for k, name in enumerate(axes):
                if name is None:
                    continue
                d = p[name] - p[origin]
                cos = np.sum(segs.R[seg][:, :, k] * d, axis=1) / np.linalg.norm(d, axis=1)
                assert np.degrees(np.arccos(np.clip(cos, -1, 1))).max() < 1e-3, (seg, name)


def test_the_static_foot_offsets_are_those_plug_in_gait_wrote_into_the_vsk(run):
    from bonepose.io.vsk import read_vsk

    cal, _, _ = run
    v = read_vsk(PIG / "Test.vsk")
    for side, prefix in (("right", "Right"), ("left", "Left")):
        assert cal.static_plantarflexion_rad[side] == pytest.approx(v[f"{prefix}StaticPlantFlex"], abs=1e-7)
        assert cal.static_rotation_rad[side] == pytest.approx(v[f"{prefix}StaticRotOff"], abs=1e-7)


def test_the_chord_function_is_its_geometry():
    """J at the offset from the lateral marker, the right angle at J, J in the plane, on the far side from the wand."""
    rng = np.random.default_rng(3)
    prox, wand, lat = rng.normal(size=(50, 3)) + [0, 0.45, 0], rng.normal(size=(50, 3)) * 0.05 + [0.08, 0.2, 0], rng.normal(size=(50, 3)) * 0.02 + [0.06, 0, 0]
    j = chord(prox, wand, lat, 0.08)
    assert np.allclose(np.linalg.norm(j - lat, axis=1), 0.08)
    assert np.allclose(np.sum((lat - j) * (prox - j), axis=1), 0.0, atol=1e-12)
    n = np.cross(prox - lat, wand - lat)
    assert np.allclose(np.sum((j - lat) * n, axis=1), 0.0, atol=1e-12)
    side = lambda x: np.sum(np.cross(prox - lat, x - lat) * n, axis=1)  # noqa: E731
    assert np.all(side(j) * side(wand) < 0)


@pytest.mark.parametrize(
    ("drop", "value", "message"),
    [("LeftLegLength", None, "LeftLegLength: missing"), ("RightKneeWidth", "0.139", r"in metres\? Vicon writes mm"), ("RightAnkleWidth", "nan", "RightAnkleWidth: is nan")],
)
def test_a_bad_vsk_is_one_line_naming_the_measurement(tmp_path, drop, value, message):
    text = (PIG / "Test.vsk").read_text(encoding="utf-8")
    import re

    if value is None:
        text = re.sub(rf'<StaticParameter NAME="{drop}"[^>]*/>', "", text)
    else:
        text = re.sub(rf'(<StaticParameter NAME="{drop}" VALUE=")[^"]*"', rf'\g<1>{value}"', text)
    bad = tmp_path / "bad.vsk"
    bad.write_text(text, encoding="utf-8")
    with pytest.raises(InputError, match=message) as e:
        Subject.from_vsk(bad)
    assert "\n" not in str(e.value) and str(bad) in str(e.value)


def test_a_map_without_feet_or_wands_is_refused(tmp_path):
    import yaml

    d = yaml.safe_load((MAPS / "plugin_gait.yaml").read_text(encoding="utf-8"))
    del d["right"]["foot"]
    p = tmp_path / "nofoot.yaml"
    p.write_text(yaml.safe_dump(d), encoding="utf-8")
    with pytest.raises(InputError, match="CGM1 needs the thigh, shank and foot"):
        calibrate_cgm1(read_trial(PIG / "Static_trial.c3d"), load_markermap(p), Subject.from_vsk(PIG / "Test.vsk"))


def test_without_travel_the_progression_is_where_the_pelvis_faces(run):
    """A treadmill trial: the pelvis does not travel, and the progression frame is the lab axis it faces (the walk's own here)."""
    from bonepose.cgm1 import CGM1Segments

    _, segs, _ = run
    still = CGM1Segments(R=segs.R, origin={**segs.origin, "pelvis": np.repeat(segs.origin["pelvis"][:1], len(segs.origin["pelvis"]), axis=0)}, centres=segs.centres)
    P = progression_frame(segs)
    assert np.array_equal(progression_frame(still), P)
    assert np.allclose(P.T @ P, np.eye(3)) and np.isclose(np.linalg.det(P), 1.0) and np.allclose(P[:, 2], [0, 1, 0])


def test_the_cli_writes_plug_in_gaits_angles_into_a_c3d_and_a_table(tmp_path):
    import csv
    import json

    import ezc3d

    from helpers import run_cli

    args = ["reconstruct", "--model", "cgm1", "--method", "pig", "--static", str(PIG / "Static_trial.c3d"), "--trial", str(PIG / "Movement_trial.c3d"), "--markers", str(MAPS / "plugin_gait.yaml")]
    r = run_cli(*args, "--vsk", str(PIG / "Test.vsk"), "--out", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["angles.c3d", "angles.csv", "summary.json"]
    c = ezc3d.c3d(str(tmp_path / "out" / "angles.c3d"))
    labels = c["parameters"]["POINT"]["LABELS"]["value"]
    ref = ezc3d.c3d(str(PIG / "Movement_trial.c3d"))
    ref_labels = ref["parameters"]["POINT"]["LABELS"]["value"]
    for name in [p + n for p in "RL" for n in ANGLE_NAMES]:
        ours = c["data"]["points"][:3, labels.index(name), :]
        theirs = ref["data"]["points"][:3, ref_labels.index(name), :]
        assert np.abs(ours - theirs).max() < 1e-3, name  # float32 in the file
    assert "LHipAngles" in c["parameters"]["POINT"]["ANGLES"]["value"]
    for m in ("RASI", "LTOE"):  # the trial's markers, in its own axes and mm
        assert np.abs(c["data"]["points"][:3, labels.index(m), :] - ref["data"]["points"][:3, ref_labels.index(m), :]).max() < 1e-2
    rows = list(csv.DictReader((tmp_path / "out" / "angles.csv").open(encoding="utf-8")))
    assert len(rows) == 10 * 323 and rows[0]["output"] == "RPelvisAngles"
    s = json.loads((tmp_path / "out" / "summary.json").read_text(encoding="utf-8"))
    assert s["frames"] == 323 and not any(s["frames_missing_per_output"].values())
    for extra, message in (([], "needs the subject's .vsk"), (["--vsk", str(PIG / "Test.vsk"), "--knee-axis", "sara"], "--knee-axis: is not used with --model cgm1")):
        r = run_cli(*args, *extra, "--out", str(tmp_path / "bad"))
        assert r.returncode == 1 and r.stderr.count("\n") == 1 and message in r.stderr, r.stderr
        assert not (tmp_path / "bad").exists()


@pytest.mark.slow
def test_the_real_data_stage_reproduces_plug_in_gait(run_dir):
    """The workflow's realdata_cgm1 table: every output, side and component within the issue's bounds (in fact 1e-5 deg)."""
    import pandas as pd

    t = pd.read_csv(run_dir / "results" / "tables" / "realdata_cgm1.csv")
    assert len(t) == 2 * 5 * 2 * 3 and (t.n_frames == 323).all() and sorted(set(t.method)) == ["gom", "pig"]
    pig = t[t.method == "pig"]
    assert (pig.mean_abs_diff_deg <= 1e-4).all() and (pig.max_abs_diff_deg <= 1e-4).all()
    for method in ("pig", "gom"):
        assert (run_dir / "results" / "realdata" / "cgm1" / method / "angles.c3d").stat().st_size > 0
