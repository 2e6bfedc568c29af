"""Reliability: gaps, non-convergence, interrupted runs, byte-identical reruns, and properties."""

from __future__ import annotations

import subprocess
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from bonepose.angles import cardan_zxy, rotation_from_cardan_zxy
from bonepose.io import read_trc, write_trc
from bonepose.io.trial import MarkerTrial
from bonepose.methods import reconstruct
from bonepose.so3 import rigid_fit
from helpers import MAPS, SNAKEMAKE, same_outputs, scratch_copy, small_config, snakemake, stop_group

# ---- gaps ----------------------------------------------------------------------


@pytest.mark.parametrize("removed", [1, 2])
def test_gom_bridges_thigh_gaps_som_flags_them(model, truth, trials, removed):
    """Remove 1, then 2, of the thigh's 4 markers over frames 10-29 of a noisy trial.

    GOM solves from the rest, and the gap costs it little beside its error
    without the gap: at most 2 mm more at the thigh's origin (the hip centre)
    and 10 deg (one marker gone) or 20 deg (two) more in orientation. Over
    19 seeds the gap added at most 0.7 mm, and 6.2 and 14.8 deg (seed
    1999: 5.4 mm and 4.0 deg without the gap, 5.5 mm and 12.6 deg with two
    gone). The bounds are relative because the error without the gap is the
    draw's: 5 to 11 mm at this trial over those seeds. SOM still fits 3
    markers, and flags the frames where only 2 are left.
    """
    thigh = model.names.index("thigh_r")
    cols = [model.marker_labels.index(m) for m in model.segment("thigh_r").markers[:removed]]
    markers = trials[4].markers.copy()
    markers[10:30, cols] = np.nan
    gom = reconstruct("gom", model, markers)
    som = reconstruct("som", model, markers)
    assert gom.valid.all() and gom.converged.all()
    assert np.all(gom.markers_used[10:30] == len(model.marker_labels) - removed)
    gap = slice(10, 30)

    def errors(poses):
        dp = np.linalg.norm(poses.p[gap, thigh] - truth.poses.p[gap, thigh], axis=-1)
        dR = Rotation.from_matrix(np.swapaxes(poses.R[gap, thigh], -1, -2) @ truth.poses.R[gap, thigh]).magnitude()
        return dp, np.degrees(dR)

    (dp, dR), (dp0, dR0) = errors(gom.poses), errors(reconstruct("gom", model, trials[4].markers).poses)
    assert np.all(dp <= dp0 + 0.002) and np.all(dR <= dR0 + (10.0 if removed == 1 else 20.0)), (
        np.max(dp - dp0),
        np.max(dR - dR0),
    )
    if removed == 2:
        assert not som.valid[gap].any() and som.valid[:10].all() and som.valid[30:].all()
        assert np.isnan(som.poses.R[gap, thigh]).all()
    else:
        assert som.valid.all()


def test_non_convergence_is_flagged(model, trials):
    rec = reconstruct("gom", model, trials[0].markers, max_iter=1)
    assert (~rec.converged).sum() >= 40  # a single LM step does not reach 1e-12
    assert np.all(rec.iterations == 1)
    assert np.all(rec.cost <= rec.initial_cost)
    from bonepose.experiment.tables import convergence_table

    table = convergence_table({"gom": [{"valid": rec.valid, "converged": rec.converged, "iterations": rec.iterations}]})
    assert table["frames_flagged"] == [int((~rec.converged).sum())]
    assert table["frames"] == [rec.n_frames] and table["mean_iterations"] == [1.0]


def test_cli_counts_flagged_frames(tmp_path):
    import json

    from conftest import RESOURCES
    from helpers import run_cli

    s01 = RESOURCES / "opensim_subject01"
    out = tmp_path / "o"
    r = run_cli(
        "reconstruct",
        "--static",
        str(s01 / "subject01_static.trc"),
        "--trial",
        str(s01 / "subject01_walk1.trc"),
        "--markers",
        str(MAPS / "opensim_gait2354.yaml"),
        "--max-iter",
        "1",
        "--out",
        str(out),
    )
    rc, err = r.returncode, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert rc == 0 and s["frames_flagged"] > 100 and f"warning: {s['frames_flagged']} frames flagged" in err


# ---- interrupted runs and determinism ----------------------------------------------


@pytest.mark.slow
def test_interrupted_run_completes_identically(small_run_dir, tmp_path):
    """SIGTERM mid-run (then SIGKILL for whatever is left, and --unlock after it); the next `snakemake` completes, with the same bytes."""
    d = scratch_copy(tmp_path / "w")
    small_config(d)
    proc = subprocess.Popen(
        [str(SNAKEMAKE), "--cores", "2", "-q"],
        cwd=d,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    deadline = time.monotonic() + 120
    while len(list((d / "results").glob("trials/*/markers.parquet"))) < 2 and time.monotonic() < deadline:
        time.sleep(0.1)
    assert proc.poll() is None, "the run ended before it could be interrupted"
    killed = stop_group(
        proc, timeout=120
    )  # Snakemake's SIGTERM clean-up (its lock, its jobs) can take more than 30 s on a busy machine
    assert not (d / "results" / "tables" / "joint_angle_errors.csv").exists()  # it really stopped half way
    if killed:  # a SIGKILL cannot be caught: Snakemake's lock stays, and its documented remedy is --unlock
        assert snakemake(d, "--unlock").returncode == 0
    r = snakemake(d)
    assert r.returncode == 0, r.stderr[-2000:]
    same_outputs(small_run_dir / "results", d / "results", at_least=60)


@pytest.mark.slow
def test_one_core_gives_the_same_bytes_as_two(small_run_dir, tmp_path):
    d = scratch_copy(tmp_path / "w")
    small_config(d)
    r = subprocess.run([str(SNAKEMAKE), "--cores", "1", "-q"], cwd=d, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    same_outputs(small_run_dir / "results", d / "results", at_least=60)


# ---- properties -------------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(3, 8))
def test_som_is_invariant_under_a_rigid_motion_of_its_data(seed, m):
    rng = np.random.default_rng(seed)
    local = rng.normal(scale=0.1, size=(m, 3))
    y = local[None] + rng.normal(scale=0.01, size=(5, m, 3))
    R = Rotation.random(random_state=rng).as_matrix()
    t = rng.normal(size=3)
    R1, v1, e1 = rigid_fit(local, y)
    R2, v2, e2 = rigid_fit(local, y @ R.T + t)
    np.testing.assert_allclose(R2, R @ R1, atol=1e-9)
    np.testing.assert_allclose(v2, v1 @ R.T + t, atol=1e-9)
    np.testing.assert_allclose(e2, e1, rtol=1e-7, atol=1e-15)


@settings(max_examples=200, deadline=None)
@given(st.floats(-3.1, 3.1), st.floats(-1.5, 1.5), st.floats(-3.1, 3.1))
def test_grood_suntay_round_trip(a, b, c):
    abc = np.array([[a, b, c]])
    back = cardan_zxy(np.eye(3)[None], rotation_from_cardan_zxy(abc))
    np.testing.assert_allclose(back, abc, atol=1e-9)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.0, 0.05))
def test_gom_cost_never_rises(model, truth, seed, scale):
    rng = np.random.default_rng(seed)
    markers = truth.markers[:8] + rng.normal(scale=scale + 1e-9, size=truth.markers[:8].shape)
    rec = reconstruct("gom", model, markers, **{"max_iter": int(rng.integers(1, 30))})
    assert np.all(rec.cost <= rec.initial_cost)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from(["mm", "m"]))
def test_trc_reader_round_trips_the_writer(tmp_path_factory, seed, units):
    rng = np.random.default_rng(seed)
    n, m = int(rng.integers(1, 12)), int(rng.integers(1, 6))
    pos = rng.normal(size=(n, m, 3))
    pos[rng.random((n, m)) < 0.2] = np.nan
    rate = float(rng.integers(10, 500))
    t = MarkerTrial(tuple(f"M{k}" for k in range(m)), pos, rate, np.arange(n) / rate)
    p = tmp_path_factory.mktemp("trc") / "x.trc"
    write_trc(p, t, units=units)
    back = read_trc(p)
    assert back.labels == t.labels and back.rate_hz == t.rate_hz and back.meta["dropped_frames"] == 0
    np.testing.assert_allclose(back.time_s, t.time_s, atol=1e-6)
    np.testing.assert_allclose(back.positions, pos, rtol=1e-12, atol=1e-15, equal_nan=True)
