"""A lab trial's gait outputs through the CLI: subject01 (treadmill, force plates in a GRF file) and the Vicon sample (stairs, a
C3D's own plates), the .mot's mapping, the normative band, and bad options."""

import csv
import json

import numpy as np
import pytest

from helpers import MAPS, ROOT, run_cli

S01 = ROOT / "resources" / "opensim_subject01"
PIG = ROOT / "resources" / "pycgm_vicon"
S01_ARGS = [
    "reconstruct",
    "--static",
    str(S01 / "subject01_static.trc"),
    "--trial",
    str(S01 / "subject01_walk1.trc"),
    "--markers",
    str(MAPS / "opensim_gait2354.yaml"),
]
PIG_ARGS = [
    "reconstruct",
    "--static",
    str(PIG / "Static_trial.c3d"),
    "--trial",
    str(PIG / "Movement_trial.c3d"),
    "--markers",
    str(MAPS / "plugin_gait.yaml"),
    "--vsk",
    str(PIG / "Test.vsk"),
]


def _rows(path):
    return list(csv.DictReader(path.open(encoding="utf-8")))


@pytest.fixture(scope="module")
def s01(tmp_path_factory):
    out = tmp_path_factory.mktemp("s01") / "out"
    r = run_cli(*S01_ARGS, "--feet", "ball", "--grf", str(S01 / "subject01_walk1_grf.mot"), "--out", str(out))
    assert r.returncode == 0, r.stderr
    return out, r


def test_subject01_gets_every_gait_output(s01):
    out, r = s01
    assert {p.name for p in out.iterdir()} >= {
        "events.csv",
        "cycles.csv",
        "cycles_mean.csv",
        "spatiotemporal.csv",
        "kinematics.png",
        "kinematics.svg",
    }
    ang = _rows(out / "angles.csv")
    assert {(a["joint"], a["side"]) for a in ang} == {
        (j, s) for j in ("pelvis", "hip", "knee", "ankle", "foot_progression") for s in ("right", "left")
    }
    assert all(a["sagittal_deg"] == "" for a in ang if a["joint"] == "foot_progression")
    header = (out / "angles.mot").read_text(encoding="utf-8").split("endheader\n")[1].splitlines()[0].split("\t")
    assert {"pelvis_tilt", "pelvis_list", "pelvis_rotation", "ankle_angle_r", "ankle_angle_l", "knee_angle_r"} <= set(
        header
    )
    assert "warning" not in r.stderr


def test_subject01s_marker_events_hold_against_its_plates_and_give_a_cycle_per_side(s01):
    out, _ = s01
    s = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    agree = s["events"]["markers_vs_force_plate_frames"]
    assert (
        agree["heel_strike"]["matched"] == agree["heel_strike"]["of"] >= 4 and agree["heel_strike"]["max_frames"] <= 2
    )
    assert agree["toe_off"]["max_frames"] <= 2
    assert s["events"]["cycles_from"] == "markers" and s["cycles"] == {"right": 1, "left": 1}
    cycles = _rows(out / "cycles.csv")
    for side in ("right", "left"):
        knee = [float(c["sagittal_deg"]) for c in cycles if c["side"] == side and c["joint"] == "knee"]
        assert len(knee) == 101 and 50 < max(knee) < 75 and min(knee) < 10  # swing flexion of a normal walk
    st = {r["side"]: r for r in _rows(out / "spatiotemporal.csv")}
    for side in ("right", "left"):
        assert 90 < float(st[side]["cadence_steps_per_min"]) < 110 and 60 < float(st[side]["stance_pct"]) < 70
        assert 0.5 < float(st[side]["step_length_m"]) < 0.8 and 0.9 < float(st[side]["walking_speed_m_per_s"]) < 1.3
    events = _rows(out / "events.csv")
    assert {e["source"] for e in events} == {"markers", "force_plate"} and list(events[0]) == [
        "side",
        "event",
        "frame",
        "time_s",
        "source",
    ]


def test_the_recording_holds_the_clinical_angles(s01):
    from bonepose.viz.recording import read_recording

    out, _ = s01
    rec = read_recording(out / "recording.rrd")
    assert "/clinical/ankle_left/sagittal" in rec and "/clinical/pelvis_right/frontal" in rec
    assert (
        "/clinical/foot_progression_right/transverse" in rec and "/clinical/foot_progression_right/sagittal" not in rec
    )


@pytest.mark.slow  # a compile (or a whole CLI run on a long trial): the slow tier
def test_the_vicon_stairs_warn_that_zenis_heel_strikes_are_not_the_plates(tmp_path):
    """Stair descent lands on the forefoot: the C3D's plates see the contacts 13 frames from Zeni's heel strikes, and the run says so."""
    r = run_cli(*PIG_ARGS, "--out", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    assert "frames) on average from the force plates'" in r.stderr and "ms (" in r.stderr
    s = json.loads((tmp_path / "out" / "summary.json").read_text(encoding="utf-8"))
    assert s["events"]["counts"]["force_plate"]["right"]["heel_strike"] >= 1 and s["cycles"]["right"] >= 1
    assert 0.4 < s["spatiotemporal"]["right"]["walking_speed_m_per_s"] < 0.6  # the SOURCE note's pelvis speed, 0.5 m/s
    r = run_cli(*PIG_ARGS, "--events", "force_plate", "--out", str(tmp_path / "fp"))
    assert (
        r.returncode == 0
        and json.loads((tmp_path / "fp" / "summary.json").read_text(encoding="utf-8"))["events"]["cycles_from"]
        == "force_plate"
    )


def test_a_mot_map_names_the_columns(tmp_path):
    (tmp_path / "m.yaml").write_text(
        "name: mine\ncolumns:\n  hip_flex_r: {angle: hip.right.sagittal}\n  pelvis_up: {angle: pelvis.left.frontal, sign: -1}\n",
        encoding="utf-8",
    )
    r = run_cli(*S01_ARGS, "--mot-map", str(tmp_path / "m.yaml"), "--out", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    from bonepose.io.mot import read_mot

    _, cols = read_mot(tmp_path / "out" / "angles.mot")
    ang = [a for a in _rows(tmp_path / "out" / "angles.csv") if a["joint"] == "pelvis" and a["side"] == "left"]
    assert list(cols) == ["hip_flex_r", "pelvis_up", "bonepose_flagged"]  # the map's columns, then the frames' flags
    assert np.allclose(cols["pelvis_up"], [-float(a["frontal_deg"]) for a in ang], atol=1e-6)
    assert set(cols["bonepose_flagged"]) <= {0.0, 1.0}


def test_the_shipped_gait2354_map_is_the_built_in_default():
    from bonepose.io.mot import GAIT2354, load_mot_map

    assert load_mot_map(ROOT / "src" / "bonepose" / "data" / "motmaps" / "gait2354.yaml").columns == GAIT2354.columns


def test_a_normative_band_goes_behind_the_report(tmp_path):
    rows = ["joint,component,percent,mean_deg,sd_deg"] + [
        f"knee,sagittal,{p},{30 * np.sin(np.pi * p / 100):.3f},5" for p in range(0, 101, 2)
    ]
    (tmp_path / "band.csv").write_text("\n".join(rows) + "\n", encoding="utf-8")
    r = run_cli(*S01_ARGS, "--normative", str(tmp_path / "band.csv"), "--out", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "out" / "summary.json").read_text(encoding="utf-8"))["normative_band"] == str(
        tmp_path / "band.csv"
    )
    from matplotlib.colors import to_rgba

    from bonepose.gait.trial import read_normative
    from bonepose.io.tables import read_table
    from bonepose.viz.kinematics import fig_kinematics

    mean = read_table(tmp_path / "out" / "cycles_mean.csv")
    fig = fig_kinematics(
        mean, {"right": 60.0, "left": 61.0}, title="t", normative=read_normative(tmp_path / "band.csv")
    )
    knee = next(ax for ax in fig.axes if ax.get_title() == "Knee flexion")
    grey = [c for c in knee.collections if np.allclose(c.get_facecolor()[0], to_rgba("0.85"))]
    assert len(grey) == 1 and all(
        not np.allclose(c.get_facecolor()[0], to_rgba("0.85"))
        for ax in fig.axes
        if ax is not knee
        for c in ax.collections
    )
    assert [ln.get_xdata()[0] for ln in knee.lines if ln.get_linestyle() == "--"] == [
        61.0,
        60.0,
    ]  # the toe-off lines, left then right


@pytest.mark.parametrize(
    ("extra", "content", "message"),
    [
        (["--progression", "+y"], None, "--progression: expected one of +x, -x, +z, -z"),
        (["--events", "c3d"], None, "c3d events asked for, but the trial is not a C3D"),
        (["--events", "force_plate"], None, "no --grf is given"),
        (["--mot-map"], "columns:\n  a: {angle: hip.middle.sagittal}\n", "columns.a.angle: is 'hip.middle.sagittal'"),
        (["--normative"], "joint,component,percent,mean_deg\nknee,sagittal,0,1\n", "no column 'sd_deg'"),
        (
            ["--normative"],
            "joint,component,percent,mean_deg,sd_deg\nknee,sagittal,120,1,1\n",
            "line 2: expected percent in 0–100",
        ),
    ],
)
def test_bad_gait_options_are_one_line(tmp_path, extra, content, message):
    if content is not None:
        (tmp_path / "f").write_text(content, encoding="utf-8")
        extra = [*extra, str(tmp_path / "f")]
    r = run_cli(*S01_ARGS, *extra, "--out", str(tmp_path / "out"))
    assert r.returncode == 1 and r.stderr.count("\n") == 1 and message in r.stderr, r.stderr
    assert not (tmp_path / "out").exists()


def test_the_workflow_declares_every_file_reconstruct_writes():
    import re

    from bonepose.lab.pipeline import OUTPUTS

    text = (ROOT / "workflow" / "rules" / "realdata.smk").read_text(encoding="utf-8")
    lists = {
        name: re.search(rf"^{name} = (\[.*?\])", text, re.M) for name in ("GAIT_FILES", "REPORT_FILES", "LAB_FILES")
    }
    assert all(lists.values())
    gait, report, lab = (eval(m.group(1)) for m in lists.values())  # noqa: S307 - literal lists of our own rules file
    assert tuple(lab + gait + report) == OUTPUTS


@pytest.mark.slow
def test_the_default_run_writes_both_trials_gait_outputs_and_declares_every_file(run_dir):
    """results/tables/realdata_events.csv: subject01's heel strikes within 2 frames of its plates; both reports drawn; nothing untracked."""
    import subprocess

    import pandas as pd

    from helpers import SNAKEMAKE

    t = pd.read_csv(run_dir / "results" / "tables" / "realdata_events.csv")
    s01 = t[t.trial == "subject01"]
    assert (s01.event == "heel_strike").sum() == 4 and s01.difference_frames.abs().max() <= 2
    for trial in ("subject01", "pig"):
        assert (run_dir / "results" / "figures" / f"kinematics_{trial}.png").stat().st_size > 10_000
        cyc = pd.read_csv(run_dir / "results" / "realdata" / "gait" / trial / "cycles.csv")
        assert set(cyc.side) == {"right", "left"}
    r = subprocess.run([str(SNAKEMAKE), "--list-untracked"], cwd=run_dir, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and not [
        ln for ln in (r.stdout + r.stderr).splitlines() if ln.strip().startswith("results/")
    ], r.stdout[-2000:]


def test_a_map_without_feet_says_there_are_no_events_and_still_writes_every_file(tmp_path):
    import yaml

    d = yaml.safe_load((MAPS / "opensim_gait2354.yaml").read_text(encoding="utf-8"))
    for side in ("right", "left"):
        del d[side]["foot"]
    (tmp_path / "nofoot.yaml").write_text(yaml.safe_dump(d), encoding="utf-8")
    args = [
        "reconstruct",
        "--static",
        str(S01 / "subject01_static.trc"),
        "--trial",
        str(S01 / "subject01_walk1.trc"),
        "--markers",
        str(tmp_path / "nofoot.yaml"),
    ]
    r = run_cli(*args, "--out", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    assert (
        "no heel and toe markers for the right, left side" in r.stderr
        and "no complete gait cycle on the right side" in r.stderr
    )
    from bonepose.lab.pipeline import OUTPUTS

    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == sorted(OUTPUTS)
    assert _rows(tmp_path / "out" / "cycles.csv") == [] and _rows(tmp_path / "out" / "events.csv") == []


def test_no_recording_skips_the_recording_alone(tmp_path):
    from bonepose.lab.pipeline import OUTPUTS

    r = run_cli(*S01_ARGS, "--no-recording", "--out", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == sorted(f for f in OUTPUTS if f != "recording.rrd")


def test_no_report_skips_the_figure_and_refuses_a_normative_band(tmp_path):
    from bonepose.lab.pipeline import OUTPUTS

    r = run_cli(*S01_ARGS, "--no-report", "--out", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == sorted(
        f for f in OUTPUTS if not f.startswith("kinematics.")
    )
    (tmp_path / "band.csv").write_text(
        "joint,component,percent,mean_deg,sd_deg\nknee,sagittal,0,1,1\n", encoding="utf-8"
    )
    r = run_cli(*S01_ARGS, "--no-report", "--normative", str(tmp_path / "band.csv"), "--out", str(tmp_path / "bad"))
    assert (
        r.returncode == 1
        and "--normative: is drawn in the kinematics report, which --no-report turns off" in r.stderr
        and not (tmp_path / "bad").exists()
    )


def test_a_standing_trial_has_no_events_and_no_cycles_and_says_so(tmp_path):
    """The static trial given as the movement trial: no heel strike, cycle, cadence or stride is invented."""
    import json

    from helpers import MAPS, run_cli

    s01 = ROOT / "resources" / "opensim_subject01"
    out = tmp_path / "out"
    r = run_cli(
        "reconstruct", "--static", str(s01 / "subject01_static.trc"), "--trial", str(s01 / "subject01_static.trc"),
        "--markers", str(MAPS / "opensim_gait2354.yaml"), "--feet", "ball", "--out", str(out), "--no-report",
        "--no-recording",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    for side in ("right", "left"):
        assert f"the {side} heel moves" in r.stderr and "no walking there" in r.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["cycles"] == {"right": 0, "left": 0}
    counts = summary["events"]["counts"]["markers"]
    assert all(v == 0 for side in counts.values() for v in side.values())
    assert (out / "events.csv").read_text().count("\n") == 1  # the header alone
    assert (out / "cycles.csv").read_text().count("\n") == 1
