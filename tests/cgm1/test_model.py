"""CGM1 (Plug-in Gait) frame by frame against the Vicon sample's own Plug-in Gait output, and its bad inputs."""

import numpy as np
import pytest

from bonepose.cgm1.model import (
    ANGLE_NAMES,
    Subject,
    calibrate_cgm1,
    cgm1_angles,
    cgm1_segments,
    chord,
    progression_frame,
)
from bonepose.exceptions import InputError
from bonepose.io.c3d import read_c3d
from bonepose.io.inputs import read_trial
from bonepose.io.markermap import load_markermap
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
    ref = read_c3d(
        PIG / "Movement_trial.c3d", labels=names, vertical="Y"
    )  # angle points: no axis mapping, stored in "mm" = deg
    for k, n in enumerate(names):
        r = 1e3 * ref.positions[:, k]
        assert ang[n].shape == (323, 3) and np.isfinite(ang[n]).all()
        assert np.abs(ang[n] - r).max() < 1e-4, (n, np.abs(ang[n] - r).max(axis=0))


def test_joint_centres_and_segment_axes_are_plug_in_gaits_bones(run):
    """HJC = the femur's proximal point, KJC = its origin, AJC = the tibia's origin (to 1 µm); each segment's axes point at its bone points."""
    _, segs, _ = run
    for side, sfx in (("R", "_r"), ("L", "_l")):
        b = read_c3d(
            PIG / "Movement_trial.c3d",
            labels=[
                f"{side}{x}" for x in ("FEP", "FEO", "TIO", "FEA", "FEL", "TIA", "TIL", "FOA", "FOL", "FOP", "FOO")
            ],
        )
        p = {lab[1:]: b.positions[:, k] for k, lab in enumerate(b.labels)}
        for centre, bone in (("HJC", "FEP"), ("KJC", "FEO"), ("AJC", "TIO")):
            assert np.linalg.norm(segs.centres[centre + sfx] - p[bone], axis=1).max() < 1e-6
        for seg, origin, axes in (
            (f"femur{sfx}", "FEO", ("FEA", "FEL", "FEP")),
            (f"tibia{sfx}", "TIO", ("TIA", "TIL", None)),
            (f"foot{sfx}", "FOO", ("FOA", "FOL", "FOP")),
        ):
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
    prox, wand, lat = (
        rng.normal(size=(50, 3)) + [0, 0.45, 0],
        rng.normal(size=(50, 3)) * 0.05 + [0.08, 0.2, 0],
        rng.normal(size=(50, 3)) * 0.02 + [0.06, 0, 0],
    )
    j = chord(prox, wand, lat, 0.08)
    assert np.allclose(np.linalg.norm(j - lat, axis=1), 0.08)
    assert np.allclose(np.sum((lat - j) * (prox - j), axis=1), 0.0, atol=1e-12)
    n = np.cross(prox - lat, wand - lat)
    assert np.allclose(np.sum((j - lat) * n, axis=1), 0.0, atol=1e-12)
    side = lambda x: np.sum(np.cross(prox - lat, x - lat) * n, axis=1)  # noqa: E731
    assert np.all(side(j) * side(wand) < 0)


@pytest.mark.parametrize(
    ("drop", "value", "message"),
    [
        ("LeftLegLength", None, "LeftLegLength: missing"),
        ("RightKneeWidth", "0.139", r"in metres\? Vicon writes mm"),
        ("RightAnkleWidth", "nan", "RightAnkleWidth: is nan"),
    ],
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
    from bonepose.cgm1.model import CGM1Segments

    _, segs, _ = run
    still = CGM1Segments(
        R=segs.R,
        origin={**segs.origin, "pelvis": np.repeat(segs.origin["pelvis"][:1], len(segs.origin["pelvis"]), axis=0)},
        centres=segs.centres,
    )
    P = progression_frame(segs)
    assert np.array_equal(progression_frame(still), P)
    assert np.allclose(P.T @ P, np.eye(3)) and np.isclose(np.linalg.det(P), 1.0) and np.allclose(P[:, 2], [0, 1, 0])


def test_the_cli_writes_plug_in_gaits_angles_into_a_c3d_and_a_table(tmp_path):
    import csv
    import json

    import ezc3d

    from helpers import run_cli

    args = [
        "reconstruct",
        "--model",
        "cgm1",
        "--method",
        "pig",
        "--static",
        str(PIG / "Static_trial.c3d"),
        "--trial",
        str(PIG / "Movement_trial.c3d"),
        "--markers",
        str(MAPS / "plugin_gait.yaml"),
    ]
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
        assert (
            np.abs(
                c["data"]["points"][:3, labels.index(m), :] - ref["data"]["points"][:3, ref_labels.index(m), :]
            ).max()
            < 1e-2
        )
    rows = list(csv.DictReader((tmp_path / "out" / "angles.csv").open(encoding="utf-8")))
    assert len(rows) == 10 * 323 and rows[0]["output"] == "RPelvisAngles"
    s = json.loads((tmp_path / "out" / "summary.json").read_text(encoding="utf-8"))
    assert s["frames"] == 323 and not any(s["frames_missing_per_output"].values())
    for extra, message in (
        (["--vsk", str(PIG / "Test.vsk"), "--knee-axis", "sara"], "--knee-axis: is not used with --model cgm1"),
    ):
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


# ---- the KAD variant ---------------------------------------------------------------------------------------------


def _kad_map(tmp_path, sides=("right",), names=("kad_axis", "kad_1", "kad_2")):
    import yaml

    d = yaml.safe_load((MAPS / "plugin_gait.yaml").read_text(encoding="utf-8"))
    for side in sides:
        p = side[0].upper()
        d[side]["thigh"]["landmarks"].update({k: f"{p}{m}" for k, m in zip(names, ("KAX", "KD1", "KD2"), strict=False)})
    path = tmp_path / "kad.yaml"
    path.write_text(yaml.safe_dump(d), encoding="utf-8")
    return path


def _kad_static(theta_rad, side="right", arm_m=0.1, stretch=1.0):
    """The Vicon static with a KAD on ``side`` and no KNE there: its vertex on the KNE marker, its axis arm along the line from the KJC
    of the chord turned by ``theta_rad`` about the femur's axis (:func:`chord`'s rotation) through KNE, the other arms perpendicular
    (KD1's ``stretch`` times longer)."""
    from bonepose.io.trial import MarkerTrial
    from bonepose.so3 import normalize

    static = read_trial(PIG / "Static_trial.c3d")
    subject = Subject.from_vsk(PIG / "Test.vsk")
    cal = calibrate_cgm1(static, load_markermap(MAPS / "plugin_gait.yaml"), subject)
    segs = cgm1_segments(static, cal)
    p, sfx = side[0].upper(), "_r" if side == "right" else "_l"
    kne, thi = static.select([p + "KNE"])[:, 0], static.select([p + "THI"])[:, 0]
    hjc = segs.centres["HJC" + sfx]
    kjc = chord(hjc, thi, kne, 0.5 * subject.knee_width_m[side] + 0.007, theta_rad)
    axis = normalize(kne - kjc)
    e1 = normalize(np.cross(axis, normalize(hjc - kne)))
    e2 = np.cross(axis, e1)
    keep = [lab for lab in static.labels if lab != p + "KNE"]
    kad = np.stack([kne + arm_m * axis, kne + stretch * arm_m * e1, kne + arm_m * e2], axis=1)
    trial = MarkerTrial(
        [*keep, p + "KAX", p + "KD1", p + "KD2"],
        np.concatenate([static.select(keep), kad], axis=1),
        static.rate_hz,
        static.time_s,
        "kad static",
        {},
    )
    return trial, segs, kne


@pytest.mark.parametrize("theta_deg", [0.0, 10.0, -25.0])
def test_the_kad_finds_its_vertex_and_its_thigh_rotation_offset(tmp_path, theta_deg):
    """The KAD's vertex is the KNE it sat on (1e-12 m); the thigh rotation offset is the KAD's turn from the wand's plane about the
    femur's axis (1e-9 rad), and in the movement trial the wand's angle about the femur's axis from the KNE is that offset in every
    frame, with the KJC at the knee's offset from KNE and a right angle HJC-KJC-KNE; the other side is the wand-only calibration's."""
    from bonepose.cgm1.model import angle_about, cgm1_static_segments, kad_vertex
    from bonepose.so3 import normalize

    static, wand_segs, kne = _kad_static(np.radians(theta_deg))
    subject = Subject.from_vsk(PIG / "Test.vsk")
    kax, kd1, kd2 = (static.select([m])[:, 0] for m in ("RKAX", "RKD1", "RKD2"))
    vertex, axis = kad_vertex(kax, kd1, kd2, wand_segs.R["pelvis"][..., 1])
    assert np.abs(vertex - kne).max() < 1e-12 and np.allclose(axis, normalize(kne - kax))
    cal = calibrate_cgm1(static, load_markermap(_kad_map(tmp_path)), subject)
    assert cal.thigh_rotation_rad["right"] == pytest.approx(np.radians(theta_deg), abs=1e-9)
    assert cal.thigh_rotation_rad["left"] == 0.0 and cal.shank_rotation_rad["left"] == 0.0
    assert cal.nexus_offsets()["RThighRotation"] == cal.thigh_rotation_rad["right"]
    assert np.abs(cgm1_static_segments(static, cal).centres["HJC_r"] - wand_segs.centres["HJC_r"]).max() < 1e-12
    wand = calibrate_cgm1(read_trial(PIG / "Static_trial.c3d"), load_markermap(MAPS / "plugin_gait.yaml"), subject)
    movement = read_trial(PIG / "Movement_trial.c3d")
    a, b = cgm1_segments(movement, wand), cgm1_segments(movement, cal)
    m, thi = movement.select(["RKNE"])[:, 0], movement.select(["RTHI"])[:, 0]
    hjc, kjc = b.centres["HJC_r"], b.centres["KJC_r"]
    turn = angle_about(thi - kjc, m - kjc, normalize(hjc - kjc))
    assert np.abs(turn - np.radians(theta_deg)).max() < 1e-9
    assert np.allclose(np.linalg.norm(kjc - m, axis=1), 0.5 * 0.139 + 0.007, atol=1e-12)
    assert np.abs(np.sum(normalize(hjc - kjc) * normalize(m - kjc), axis=1)).max() < 1e-12
    for n in ("LKneeAngles", "LAnkleAngles", "LHipAngles"):
        pa, pb = cgm1_angles(a, progression_frame(a)), cgm1_angles(b, progression_frame(b))
        assert np.array_equal(pa[n], pb[n])


@pytest.mark.parametrize("torsion_deg", [0.0, 15.0, -10.0])
def test_with_a_kad_the_static_knee_has_no_rotation_whatever_the_torsion(tmp_path, torsion_deg):
    """With a KAD, the ankle's axis is the knee's turned by the tibial torsion and the untorsioned tibia turns it back, so the static
    knee rotation is near zero (0.35 deg from the chord's axis not being the tibia's own); the wand-only calibration reads -24.7 deg here."""
    from dataclasses import replace

    from bonepose.cgm1.model import cgm1_static_segments

    static, wand_segs, _ = _kad_static(0.0)
    subject = Subject.from_vsk(PIG / "Test.vsk")
    subject = replace(subject, tibial_torsion_rad={"right": np.radians(torsion_deg), "left": 0.0})
    cal = calibrate_cgm1(static, load_markermap(_kad_map(tmp_path)), subject)
    knee = cgm1_angles(cgm1_static_segments(static, cal), progression_frame(wand_segs))["RKneeAngles"]
    assert abs(knee[:, 2].mean()) < 0.5
    wand = cgm1_angles(wand_segs, progression_frame(wand_segs))["RKneeAngles"]
    assert wand[:, 2].mean() < -20.0


def test_a_kad_the_static_lacks_or_one_that_is_no_cube_corner_is_one_line(tmp_path):
    with pytest.raises(InputError, match="right KAD markers RKAX, RKD1, RKD2: not in the static trial") as e:
        calibrate_cgm1(
            read_trial(PIG / "Static_trial.c3d"), load_markermap(_kad_map(tmp_path)), Subject.from_vsk(PIG / "Test.vsk")
        )
    assert "\n" not in str(e.value)
    bent, _, _ = _kad_static(0.0, stretch=1.3)
    with pytest.raises(InputError, match="their distances differ by up to"):
        calibrate_cgm1(bent, load_markermap(_kad_map(tmp_path)), Subject.from_vsk(PIG / "Test.vsk"))
    with pytest.raises(InputError, match="the KAD needs all three of kad_axis, kad_1, kad_2"):
        calibrate_cgm1(
            bent, load_markermap(_kad_map(tmp_path, names=("kad_axis", "kad_1"))), Subject.from_vsk(PIG / "Test.vsk")
        )


def test_the_cli_refuses_a_kad_map_on_a_static_without_one(tmp_path):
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
        str(_kad_map(tmp_path)),
    ]
    r = run_cli(*args, "--vsk", str(PIG / "Test.vsk"), "--out", str(tmp_path / "out"))
    assert (
        r.returncode == 1
        and r.stderr.count("\n") == 1
        and "KAD markers RKAX, RKD1, RKD2: not in the static trial" in r.stderr
    ), r.stderr
    assert not (tmp_path / "out").exists()


def test_gom_on_cgm1_calibrates_from_a_kad_static(tmp_path):
    """The CGM1 model of a KAD static: the KNE sits at the KAD's vertex, so with the KAD on the wand's plane the thigh is the wand-only one."""
    from bonepose.cgm1.gom import cgm1_model

    static, _, _ = _kad_static(0.0)
    subject = Subject.from_vsk(PIG / "Test.vsk")
    kad = cgm1_model(static, calibrate_cgm1(static, load_markermap(_kad_map(tmp_path)), subject))
    wand = cgm1_model(
        read_trial(PIG / "Static_trial.c3d"),
        calibrate_cgm1(read_trial(PIG / "Static_trial.c3d"), load_markermap(MAPS / "plugin_gait.yaml"), subject),
    )
    assert kad.marker_labels == wand.marker_labels
    for name in ("thigh_r", "thigh_l", "shank_l"):
        assert np.abs(kad.segment(name).marker_local - wand.segment(name).marker_local).max() < 1e-9, name
    assert (
        np.abs(kad.segment("shank_r").marker_local - wand.segment("shank_r").marker_local).max() > 0.01
    )  # the KAD's ankle axis, not the TIB wand's
