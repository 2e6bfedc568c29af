"""The CI regression check: a fresh run of the default workflow against tests/baselines/.

The checker is itself tested: it passes on an identical run, and fails, saying
where and by how much, on a shifted curve, a changed cell, a missing figure and
a changed seed.
"""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from bonepose._workflow.regression import check, compare_figures, compare_tables, recording_digest
from bonepose.io.tables import read_angle_table
from bonepose.viz.paper import fig1_typical_trial
from bonepose.viz.style import save
from helpers import ROOT, scratch_copy, small_config, snakemake, write_config

pytestmark = pytest.mark.slow

BASELINES = ROOT / "tests" / "baselines"


def test_default_run_matches_the_baselines(run_dir, tmp_path_factory):
    diffs_dir = tmp_path_factory.mktemp("regression")
    diffs = check(BASELINES, run_dir / "results", diffs_dir)
    assert not diffs, (
        "\n".join(map(str, diffs))
        + "\nThe default workflow's outputs differ from tests/baselines. Expected if the seed, the config, a method or a figure was changed on purpose:"
        + f" then refresh them with `make baselines` and say why in the commit. Otherwise a refactor changed a result. (Diff images in {diffs_dir}.)"
    )


def test_figures_are_byte_identical_when_drawn_twice(run_dir, tmp_path):
    r = run_dir / "results"
    truth = read_angle_table(r / "truth" / "angles.csv", side="right")
    methods = {m: read_angle_table(r / "angles" / m / "trial01.csv", side="right") for m in ("dm", "som", "gom")}
    a = save(fig1_typical_trial(truth, methods, title="x"), tmp_path / "a")
    b = save(fig1_typical_trial(truth, methods, title="x"), tmp_path / "b")
    for pa_, pb in zip(a, b, strict=True):
        assert pa_.read_bytes() == pb.read_bytes(), pa_.suffix


def _copy_results(run_dir, dest):
    shutil.copytree(run_dir / "results" / "tables", dest / "tables")
    shutil.copytree(run_dir / "results" / "figures", dest / "figures")
    return dest


# The checker's own tests take the run itself as the baseline, so they pass at any seed:
# only test_default_run_matches_the_baselines compares with the committed baselines.


def test_a_cell_changed_by_1e6_fails(run_dir, tmp_path):
    base, res = _copy_results(run_dir, tmp_path / "base"), _copy_results(run_dir, tmp_path / "r")
    p = res / "tables" / "joint_dislocation.csv"
    lines = p.read_text().splitlines()
    cells = lines[1].split(",")
    cells[3] = repr(float(cells[3]) + 1e-6)
    lines[1] = ",".join(cells)
    p.write_text("\n".join(lines) + "\n")
    assert not compare_tables(base, _copy_results(run_dir, tmp_path / "same"))
    diffs = compare_tables(base, res)
    assert len(diffs) == 1
    msg = str(diffs[0])
    assert "joint_dislocation row 1 column mean_cm" in msg and "tolerance abs 1e-09" in msg


def test_a_curve_shifted_by_a_few_pixels_fails(run_dir, tmp_path):
    base, res = _copy_results(run_dir, tmp_path / "base"), _copy_results(run_dir, tmp_path / "r")
    r = run_dir / "results"
    truth = read_angle_table(r / "truth" / "angles.csv", side="right")
    methods = {m: read_angle_table(r / "angles" / m / "trial01.csv", side="right") for m in ("dm", "som", "gom")}
    methods["gom"] = {j: a + 1.0 for j, a in methods["gom"].items()}  # one curve up by 1 deg: a few pixels
    save(
        fig1_typical_trial(truth, methods, title="A typical trial (trial01), right side"),
        res / "figures" / "fig1_typical_trial",
    )
    diffs = compare_figures(base, res, tmp_path / "diffs")
    assert [d.where for d in diffs] == ["figure fig1_typical_trial.png"]
    assert "RMS" in diffs[0].new and (tmp_path / "diffs" / "fig1_typical_trial-failed-diff.png").is_file()


def test_a_missing_figure_fails_clearly(run_dir, tmp_path):
    base, res = _copy_results(run_dir, tmp_path / "base"), _copy_results(run_dir, tmp_path / "r")
    (res / "figures" / "fig2_angle_errors.png").unlink()
    diffs = compare_figures(base, res, tmp_path / "diffs")
    assert (
        len(diffs) == 1
        and str(diffs[0]).startswith("figure fig2_angle_errors.png:")
        and "missing from the run" in str(diffs[0])
    )


def test_a_changed_seed_is_caught(small_run_dir, tmp_path):
    """The small config with another seed, checked against the small config's own run as the baseline."""
    d = scratch_copy(tmp_path / "w")
    small_config(d)
    write_config(d, seed=2000)
    r = snakemake(d)
    assert r.returncode == 0, r.stderr[-2000:]
    base = small_run_dir / "results"
    paper = ("joint_angle_errors", "joint_dislocation", "joint_centre_errors", "paper_comparison")
    diffs = compare_tables(base, d / "results", names=paper) + compare_figures(
        base, d / "results", tmp_path / "diffs", names=("fig2_angle_errors",)
    )
    where = {x.where.split(" row")[0] for x in diffs}
    assert {"table joint_angle_errors", "table joint_dislocation", "figure fig2_angle_errors.png"} <= where
    assert recording_digest(base / "recordings" / "trial01.rrd") != recording_digest(
        d / "results" / "recordings" / "trial01.rrd"
    )
    assert np.all([x.baseline != x.new for x in diffs])
