"""``bonepose reconstruct --osim``: a lab's own OpenSim model through the command line, and its bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from bonepose.io.mot import read_mot
from bonepose.io.trc import read_trc, write_trc
from bonepose.io.trial import MarkerTrial
from helpers import S01, run_cli

MODEL = S01 / "subject01_simbody.osim"
SETUP = S01 / "subject01_Setup_IK.xml"
WALK = S01 / "subject01_walk1.trc"


def _short_walk(tmp_path: Path, frames: int = 12, edit=None, units: str = "mm") -> Path:
    tr = read_trc(WALK)
    k = slice(30, 30 + frames)
    labels, x = list(tr.labels), tr.positions[k].copy()
    if edit is not None:
        labels, x = edit(labels, x)
    out = tmp_path / "walk.trc"
    write_trc(out, MarkerTrial(tuple(labels), x, tr.rate_hz, tr.time_s[k]), units=units)
    return out


def test_the_shipped_subject_on_its_own_model(tmp_path: Path) -> None:
    r = run_cli("reconstruct", "--osim", str(MODEL), "--ik-setup", str(SETUP), "--trial", str(_short_walk(tmp_path)),
                "--out", str(tmp_path / "out"))  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["ik.mot", "marker_errors.csv", "summary.json"]
    t, cols = read_mot(tmp_path / "out" / "ik.mot")
    assert len(t) == 12 and "knee_angle_r" in cols and "bonepose_flagged" in cols
    assert -80 < cols["knee_angle_r"].min() and cols["knee_angle_r"].max() < 5  # degrees, not radians
    assert 0.8 < cols["pelvis_ty"].mean() < 1.2  # metres
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["frames"] == 12 and s["frames_converged"] == 12 and s["markers_lacking_in_trial"] == []
    assert 5 < s["marker_rms_mm_mean"] < 40


def test_a_marker_the_trial_lacks_is_named(tmp_path: Path) -> None:
    def rename(labels, x):
        labels[labels.index("R.ASIS")] = "RASIS_other"
        return labels, x

    r = run_cli("reconstruct", "--osim", str(MODEL), "--ik-setup", str(SETUP),
                "--trial", str(_short_walk(tmp_path, edit=rename)), "--out", str(tmp_path / "out"))  # fmt: skip
    assert r.returncode == 0 and "the setup weighs 1 markers the trial lacks: R.ASIS" in r.stderr
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["markers_lacking_in_trial"] == ["R.ASIS"]


def test_other_units_and_axes_are_refused(tmp_path: Path) -> None:
    def metres_as_mm(labels, x):
        return labels, x / 1000.0  # a file that says mm and holds metres

    r = run_cli("reconstruct", "--osim", str(MODEL), "--trial", str(_short_walk(tmp_path, edit=metres_as_mm)),
                "--out", str(tmp_path / "out"))  # fmt: skip
    assert r.returncode == 1 and "markers: fit the model with a median RMS error of" in r.stderr, r.stderr
    assert not (tmp_path / "out").exists()

    def z_up(labels, x):
        return labels, np.stack([x[..., 0], -x[..., 2], x[..., 1]], axis=-1)

    r = run_cli("reconstruct", "--osim", str(MODEL), "--trial", str(_short_walk(tmp_path, edit=z_up)),
                "--out", str(tmp_path / "out"))  # fmt: skip
    assert r.returncode == 1 and "axes: the model fits these markers only lying down" in r.stderr, r.stderr


def test_options_the_model_does_not_take(tmp_path: Path) -> None:
    walk = str(_short_walk(tmp_path))
    r = run_cli("reconstruct", "--osim", str(MODEL), "--trial", walk, "--out", str(tmp_path / "o"), "--method", "som")
    assert r.returncode == 1 and "--method: is not used with --osim" in r.stderr
    r = run_cli("reconstruct", "--osim", str(MODEL), "--trial", walk, "--out", str(tmp_path / "o"), "--static", walk)
    assert r.returncode == 1 and "--static: is not used with --osim" in r.stderr
    r = run_cli("reconstruct", "--ik-setup", str(SETUP), "--trial", walk, "--out", str(tmp_path / "o"))
    assert r.returncode == 1 and "--ik-setup: is used only with --osim" in r.stderr
    r = run_cli("reconstruct", "--osim", str(tmp_path / "none.osim"), "--trial", walk, "--out", str(tmp_path / "o"))
    assert r.returncode == 1 and "none.osim" in r.stderr and "\n" not in r.stderr.strip()


def test_gom_weights_on_the_model(tmp_path: Path) -> None:
    """--weighting trial_mean: each body's markers weigh 1/e of the body's rigid-fit residual (the largest 1), in
    place of the setup's; the setup's dropped markers stay dropped; other weightings are refused with --osim."""
    from bonepose.osim.ik import residual_weights
    from bonepose.osim.model import read_osim
    from bonepose.osim.setup import read_ik_setup

    walk = _short_walk(tmp_path)
    r = run_cli("reconstruct", "--osim", str(MODEL), "--ik-setup", str(SETUP), "--trial", str(walk),
                "--out", str(tmp_path / "gom"), "--weighting", "trial_mean")  # fmt: skip
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "gom" / "summary.json").read_text())
    w = s["marker_weights"]
    assert s["weighting"] == "trial_mean" and max(w.values()) == 1.0 and min(w.values()) > 0
    model, su = read_osim(MODEL), read_ik_setup(SETUP)
    assert w == pytest.approx(residual_weights(model, read_trc(walk), su.tasks))
    bodies = {model.markers[model.marker_names.index(n)].body for n in w}
    per_body = {b: {w[n] for n in w if model.markers[model.marker_names.index(n)].body == b} for b in bodies}
    assert all(len(v) == 1 for v in per_body.values()) and len({next(iter(v)) for v in per_body.values()}) > 2
    r = run_cli("reconstruct", "--osim", str(MODEL), "--trial", str(walk), "--out", str(tmp_path / "o"),
                "--weighting", "per_frame")  # fmt: skip
    assert r.returncode == 1 and "--weighting: is per_frame; with --osim expected setup or trial_mean" in r.stderr


def test_a_coordinate_no_marker_moves_is_left_empty_and_flagged(tmp_path: Path) -> None:
    """The right foot's markers off in three frames: its ankle is empty there (not the frame before's angle passed
    off as a solution) and the frames flagged; the toes, which no marker moves at all, are said once."""
    foot = ["R.Heel", "R.Midfoot.Sup", "R.Midfoot.Lat", "R.Toe.Lat", "R.Toe.Med", "R.Toe.Tip"]

    def drop(labels, x):
        for name in foot:
            x[3:6, labels.index(name)] = np.nan
        return labels, x

    r = run_cli("reconstruct", "--osim", str(MODEL), "--trial", str(_short_walk(tmp_path, edit=drop)),
                "--out", str(tmp_path / "out"))  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "in 3 of 12 frames no marker moves a coordinate (ankle_angle_r" in r.stderr
    assert "no marker of the trial moves mtp_angle_r, mtp_angle_l" in r.stderr
    t, cols = read_mot(tmp_path / "out" / "ik.mot")
    assert np.isnan(cols["ankle_angle_r"][3:6]).all() and np.isfinite(cols["ankle_angle_r"][[0, 1, 2, 6]]).all()
    assert cols["bonepose_flagged"][3:6].all() and np.isfinite(cols["knee_angle_r"]).all()
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["frames_undetermined"] == 3 and s["coordinates_no_marker_moves"] == ["mtp_angle_r", "mtp_angle_l"]
