"""An output folder holds one run: a rerun into it leaves exactly its own outputs (and what is no bonepose output)."""

from __future__ import annotations

from pathlib import Path

from bonepose.cgm1.pipeline import CGM1_OUTPUTS
from bonepose.lab.pipeline import ALL_OUTPUTS, CALIBRATION_OUTPUTS, OUTPUTS, calibrate_files
from helpers import MAPS, ROOT, run_cli

S01 = ROOT / "resources" / "opensim_subject01"
PIG = ROOT / "resources" / "pycgm_vicon"
S01_ARGS = ("--static", str(S01 / "subject01_static.trc"), "--trial", str(S01 / "subject01_walk1.trc"))
PIG_ARGS = ("--static", str(PIG / "Static_trial.c3d"), "--trial", str(PIG / "Movement_trial.c3d"))


def _names(folder: Path) -> set[str]:
    return {p.name for p in folder.iterdir()}


def test_every_models_outputs_are_in_the_family_a_run_clears():
    assert set(OUTPUTS) | set(CGM1_OUTPUTS) | set(CALIBRATION_OUTPUTS) | {"markers.parquet"} == set(ALL_OUTPUTS)


def test_a_rerun_leaves_only_its_own_outputs_and_what_is_not_bonepose(tmp_path: Path):
    out = tmp_path / "out"
    first = run_cli("reconstruct", *S01_ARGS, "--markers", "opensim_gait2354", "--out", str(out))
    assert first.returncode == 0, first.stderr
    assert {"kinematics.png", "recording.rrd"} <= _names(out)
    (out / "notes.txt").write_text("the lab's own notes")
    # the other model's run: none of the first run's files stays beside it
    cgm1 = run_cli(
        "reconstruct", *PIG_ARGS, "--markers", "plugin_gait", "--vsk", str(PIG / "Test.vsk"),
        "--model", "cgm1", "--method", "pig", "--out", str(out),
    )  # fmt: skip
    assert cgm1.returncode == 0, cgm1.stderr
    assert _names(out) == set(CGM1_OUTPUTS) | {"notes.txt"}
    # a tables-only run: no figure or recording of an earlier run beside its tables
    tables = run_cli(
        "reconstruct", *S01_ARGS, "--markers", str(MAPS / "opensim_gait2354.yaml"), "--out", str(out),
        "--no-report", "--no-recording",
    )  # fmt: skip
    assert tables.returncode == 0, tables.stderr
    expected = {n for n in OUTPUTS if not n.startswith("kinematics.") and n != "recording.rrd"}
    assert _names(out) == expected | {"notes.txt"}
    assert (out / "notes.txt").read_text() == "the lab's own notes"


def test_a_calibration_into_a_trials_folder_leaves_the_calibration_alone(tmp_path: Path):
    out = tmp_path / "out"
    r = run_cli("reconstruct", *S01_ARGS, "--markers", "opensim_gait2354", "--out", str(out), "--no-report")
    assert r.returncode == 0, r.stderr
    calibrate_files(static=S01 / "subject01_static.trc", markers="opensim_gait2354", out=out)
    assert _names(out) == set(CALIBRATION_OUTPUTS)


def test_a_folder_of_earlier_outputs_alone_is_swapped_whole(tmp_path: Path):
    out = tmp_path / "out"
    for args in (("--no-recording",), ("--no-report", "--no-recording")):
        r = run_cli("reconstruct", *S01_ARGS, "--markers", "opensim_gait2354", "--out", str(out), *args)
        assert r.returncode == 0, r.stderr
    assert _names(out) == {n for n in OUTPUTS if not n.startswith("kinematics.") and n != "recording.rrd"}
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging folder or lock left


def test_without_a_vsk_the_widths_are_the_static_c3ds_own(tmp_path):
    """The map's widths are one subject's: on a Nexus C3D without --vsk the knee and ankle widths come from its PROCESSING
    group, so the Vicon sample without its .vsk gives the poses it gives with it, and says where the widths came from."""
    import json

    import numpy as np
    import pandas as pd

    from helpers import PIG, run_cli

    args = [
        "reconstruct", "--static", str(PIG / "Static_trial.c3d"), "--trial", str(PIG / "Movement_trial.c3d"),
        "--markers", "plugin_gait", "--no-report", "--no-recording",
    ]  # fmt: skip
    assert run_cli(*args, "--vsk", str(PIG / "Test.vsk"), "--out", str(tmp_path / "vsk")).returncode == 0
    assert run_cli(*args, "--out", str(tmp_path / "c3d")).returncode == 0
    a, b = (pd.read_parquet(tmp_path / d / "poses.parquet") for d in ("vsk", "c3d"))
    assert np.allclose(a[["px", "py", "pz"]].to_numpy(), b[["px", "py", "pz"]].to_numpy(), atol=1e-9, equal_nan=True)
    name = json.loads((tmp_path / "c3d" / "summary.json").read_text(encoding="utf-8"))["marker_map"]
    assert name.endswith("the knee and ankle widths from the static's PROCESSING group")
