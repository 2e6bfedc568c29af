"""Gap filling and the zero-lag low-pass: exact on what a cubic spline and a Butterworth filter must keep, and the CLI's flags."""

import csv
import json

import numpy as np
import pytest

from bonepose.exceptions import InputError
from bonepose.signal import fill_gaps, lowpass_markers, min_run_frames
from helpers import MAPS, ROOT, run_cli

S01 = ROOT / "resources" / "opensim_subject01"


def test_a_cubic_trajectory_is_filled_exactly_and_long_or_edge_gaps_are_not():
    t = np.arange(200) / 100.0
    x = np.stack([np.column_stack([t**3 - t, 2 * t**2, np.full_like(t, 0.3)])] * 2, axis=1)
    gappy = x.copy()
    gappy[50:56, 0] = np.nan  # 6 frames: filled
    gappy[120:160, 0] = np.nan  # 40 frames: too long
    gappy[:3, 1] = np.nan  # at the start: not filled
    out, filled = fill_gaps(gappy, 10)
    assert np.allclose(out[50:56, 0], x[50:56, 0], atol=1e-12)
    assert filled[50:56, 0].all() and filled.sum() == 6
    assert np.isnan(out[120:160, 0]).all() and np.isnan(out[:3, 1]).all()
    assert np.array_equal(out[~np.isnan(gappy).any(axis=-1)], x[~np.isnan(gappy).any(axis=-1)])


def test_the_low_pass_keeps_a_slow_signal_removes_a_fast_one_and_has_no_lag():
    rate = 100.0
    t = np.arange(1000) / rate
    slow = np.sin(2 * np.pi * 1.0 * t)
    fast = 0.2 * np.sin(2 * np.pi * 30.0 * t)
    x = np.zeros((t.size, 1, 3))
    x[:, 0, 0] = slow + fast
    y, short = lowpass_markers(x, rate, 6.0)
    inner = slice(100, -100)
    assert short == 0
    assert np.abs(y[inner, 0, 0] - slow[inner]).max() < 2e-3  # 1 Hz kept, no phase shift; 30 Hz gone
    assert np.argmax(np.correlate(y[:, 0, 0], slow, "full")) == t.size - 1  # zero lag


def test_each_run_is_filtered_alone_and_a_short_one_is_left_and_counted():
    x = np.random.default_rng(0).normal(size=(300, 1, 3))
    x[100:105] = np.nan
    x[105 : 105 + min_run_frames() - 1] = 5.0  # a run one frame too short
    x[105 + min_run_frames() - 1 : 140] = np.nan
    y, short = lowpass_markers(x, 100.0, 10.0)
    assert short == min_run_frames() - 1
    assert np.array_equal(y[105 : 105 + min_run_frames() - 1], x[105 : 105 + min_run_frames() - 1])
    assert np.isnan(y[100:105]).all() and np.isfinite(y[:100]).all() and not np.allclose(y[:100], x[:100])


def test_a_cut_off_above_nyquist_is_refused():
    with pytest.raises(InputError, match="below the trial's Nyquist frequency, 50 Hz"):
        lowpass_markers(np.zeros((100, 1, 3)), 100.0, 60.0)


def test_the_cli_flags_every_filled_sample(tmp_path):
    from bonepose.io.trc import read_trc, write_trc

    walk = read_trc(S01 / "subject01_walk1.trc")
    k = walk.labels.index("R.Thigh.Front")
    walk.positions[60:66, k] = np.nan
    write_trc(tmp_path / "gap.trc", walk)
    args = [
        "reconstruct",
        "--static",
        str(S01 / "subject01_static.trc"),
        "--trial",
        str(tmp_path / "gap.trc"),
        "--markers",
        str(MAPS / "opensim_gait2354.yaml"),
    ]
    r = run_cli(*args, "--fill-gaps", "8", "--filter-hz", "6", "--out", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    q = {
        row["marker"]: row for row in csv.DictReader((tmp_path / "out" / "markers_quality.csv").open(encoding="utf-8"))
    }
    assert (
        q["R.Thigh.Front"]["frames_filled"] == "6"
        and q["R.Thigh.Front"]["frames_missing"] == "0"
        and q["R.ASIS"]["frames_filled"] == "0"
    )
    s = json.loads((tmp_path / "out" / "summary.json").read_text(encoding="utf-8"))
    assert s["preprocessing"]["samples_filled"] == 6 and s["preprocessing"]["filter_hz"] == 6.0
    import pandas as pd

    flags = (
        pd.read_parquet(tmp_path / "out" / "poses.parquet")
        .drop_duplicates("frame")
        .set_index("frame")["markers_filled"]
    )
    assert flags.loc[60:65].eq(1).all() and flags.drop(range(60, 66)).eq(0).all()
    r = run_cli(*args, "--filter-hz", "40", "--out", str(tmp_path / "bad"))
    assert (
        r.returncode == 1
        and "--filter-hz: is 40 Hz; expected above 0 and below the trial's Nyquist frequency, 30 Hz" in r.stderr
        and r.stderr.count("\n") == 1
    )
    assert not (tmp_path / "bad").exists()


def test_a_drifting_marker_is_named(tmp_path):
    """One marker drifting 8 cm over the trial: the run names it as the worst fit, with its RMS and max."""
    from bonepose.io.trc import read_trc, write_trc

    walk = read_trc(S01 / "subject01_walk1.trc")
    k = walk.labels.index("L.Thigh.Front")
    walk.positions[:, k, 0] += np.linspace(0.0, 0.08, walk.n_frames)
    write_trc(tmp_path / "drift.trc", walk)
    args = [
        "reconstruct",
        "--static",
        str(S01 / "subject01_static.trc"),
        "--trial",
        str(tmp_path / "drift.trc"),
        "--markers",
        str(MAPS / "opensim_gait2354.yaml"),
    ]
    r = run_cli(*args, "--out", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    line = next(x for x in r.stderr.splitlines() if "markers fit poorly" in x)
    assert "worst first: L.Thigh.Front (RMS" in line


def test_a_gap_over_frames_without_any_marker_is_not_filled():
    """Every marker missing for 20 frames: filling each would invent the whole pose (the knee came out 46 deg off), so the
    frames stay missing; a gap of one marker beside present ones is still filled."""
    from bonepose.signal import fill_gaps

    t = np.linspace(0.0, 1.0, 100)
    pos = np.stack([np.c_[np.sin(t + k), np.cos(t + k), t] for k in range(3)], axis=1)
    pos[40:60] = np.nan
    out, filled = fill_gaps(pos, 50)
    assert np.isnan(out[40:60]).all() and not filled.any()
    pos[40:60] = np.stack([np.c_[np.sin(t + k), np.cos(t + k), t] for k in range(3)], axis=1)[40:60]
    pos[45:50, 1] = np.nan
    out, filled = fill_gaps(pos, 50)
    assert filled[45:50, 1].all() and filled.sum() == 5
