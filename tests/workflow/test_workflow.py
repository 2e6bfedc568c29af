"""End to end: the Snakemake workflow on the default config, in a scratch copy."""

from __future__ import annotations

import csv

import matplotlib.image
import numpy as np
import pytest

from bonepose._workflow.codehash import dependencies
from helpers import ROOT, scratch_copy, snakemake, write_config

pytestmark = pytest.mark.slow

TABLE_COLUMNS = {
    "joint_angle_errors": [
        "method",
        "joint",
        "side",
        "component",
        "mean_abs_deg",
        "ci95_low",
        "ci95_high",
        "sd_deg",
        "rms_deg",
        "n_trials",
    ],
    "joint_dislocation": ["method", "joint", "side", "mean_cm", "ci95_low", "ci95_high", "sd_cm", "n_trials"],
    "joint_centre_errors": ["method", "joint_centre", "side", "mean_cm", "ci95_low", "ci95_high", "sd_cm", "n_trials"],
    "paper_comparison": ["quantity", "method", "joint", "ours", "paper", "unit", "note"],
    "convergence": ["method", "frames", "frames_flagged", "mean_iterations", "n_trials"],
}


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_tables_have_the_documented_columns_and_every_trial(run_dir, cfg):
    for name, cols in TABLE_COLUMNS.items():
        with open(run_dir / "results" / "tables" / f"{name}.csv", newline="") as f:
            header = next(csv.reader(f))
        assert header == cols, name
    for name in ("joint_angle_errors", "joint_dislocation", "joint_centre_errors", "convergence"):
        rows = _rows(run_dir / "results" / "tables" / f"{name}.csv")
        assert rows and all(r["n_trials"] == str(cfg["trials"]) for r in rows)
    conv = {r["method"]: r for r in _rows(run_dir / "results" / "tables" / "convergence.csv")}
    frames = cfg["trials"] * cfg["truth"]["frames"]
    assert all(r["frames"] == str(frames) and r["frames_flagged"] == "0" for r in conv.values())


def test_the_papers_ordering_holds_in_the_tables(run_dir):
    t = run_dir / "results" / "tables"
    ang = _rows(t / "joint_angle_errors.csv")
    for joint in ("hip", "knee"):
        for comp in ("adduction", "rotation"):
            e = {r["method"]: float(r["mean_abs_deg"]) for r in ang if r["joint"] == joint and r["component"] == comp}
            assert min(e, key=e.get) == "gom" and max(e, key=e.get) == "dm", (joint, comp, e)
    dis = {(r["method"], r["joint"]): float(r["mean_cm"]) for r in _rows(t / "joint_dislocation.csv")}
    for joint in ("hip", "knee"):
        assert dis[("dm", joint)] > dis[("som", joint)] > 0
        assert dis[("ta", joint)] == 0.0 and dis[("gom", joint)] == 0.0
    hjc = {r["method"]: float(r["mean_cm"]) for r in _rows(t / "joint_centre_errors.csv") if r["joint_centre"] == "HJC"}
    assert hjc["gom"] < hjc["som"] and hjc["gom"] < hjc["ta"]
    paper = _rows(t / "paper_comparison.csv")
    assert {r["paper"] for r in paper if r["quantity"] == "dislocation" and r["method"] == "dm"} == {"3.88", "3.24"}


def test_figures_are_valid_images(run_dir):
    for name in ("fig1_typical_trial", "fig2_angle_errors", "fig3_joint_centres"):
        png = run_dir / "results" / "figures" / f"{name}.png"
        img = matplotlib.image.imread(png)
        assert img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 400
        assert np.std(img[..., :3]) > 0.05  # not blank
        svg = (run_dir / "results" / "figures" / f"{name}.svg").read_text(encoding="utf-8")
        assert svg.lstrip().startswith("<?xml") and "</svg>" in svg
        assert "<dc:date>" not in svg


def test_documented_outputs_exist(run_dir):
    r = run_dir / "results"
    assert (r / "calibration" / "model.json").is_file()
    for f in ("poses.parquet", "markers.parquet", "angles.csv", "truth.json"):
        assert (r / "truth" / f).is_file()
    for m in ("dm", "som", "ta", "ba", "gom"):
        assert len(list((r / "reconstructions" / m).glob("trial*.parquet"))) == 20
        assert len(list((r / "angles" / m).glob("trial*.csv"))) == 20
    assert len(list((r / "trials").glob("trial*/markers.parquet"))) == 20


def test_a_second_run_does_nothing(run_dir):
    r = snakemake(run_dir, "-n")
    assert r.returncode == 0
    assert "Nothing to be done" in r.stdout + r.stderr


def test_negative_amplitude_is_rejected(tmp_path):
    d = scratch_copy(tmp_path / "w")
    write_config(d, lambda c: c["artefact"]["amplitude_max_m"].update(thigh=-0.03))
    r = snakemake(d)
    assert r.returncode != 0
    assert (
        "instance['artefact']['amplitude_max_m']['thigh']" in r.stderr
        and "-0.03 is less than the minimum of 0" in r.stderr
    )
    assert not (d / "results").exists()


def test_code_hash_follows_the_imports():
    scripts = ROOT / "workflow" / "scripts"
    rec = {p.name for p in dependencies(scripts / "reconstruct.py")}
    assert {
        "solver.py",
        "kernel.py",
        "kernels.c",
        "som.py",
        "dm.py",
        "model.py",
    } <= rec  # the C kernels count as their package's source
    assert "paper.py" not in rec
    fig = {p.relative_to(ROOT / "src" / "bonepose").as_posix() for p in dependencies(scripts / "figures.py")}
    assert {"viz/paper.py", "viz/style.py"} <= fig and "methods/gom/solver.py" not in fig
    # a name taken from a lazy package face: the module that defines it, and the face's stub
    run = {p.relative_to(ROOT / "src" / "bonepose").as_posix() for p in dependencies(scripts / "reconstruct.py")}
    assert {"methods/run.py", "methods/checks.py", "methods/__init__.pyi"} <= run


def test_code_hash_keeps_each_files_imports_by_its_contents(tmp_path):
    """The imports kept between processes (cachedir) give the hashes a cold parse gives; a script that changes is read
    again; a corrupt cache file is ignored, and rewritten."""
    import json
    import os
    import subprocess
    import sys

    from bonepose._workflow.codehash import CACHE_NAME, code_hash

    script = tmp_path / "script.py"
    cache = tmp_path / "cache"
    probe = "import sys; from bonepose._workflow.codehash import code_hash, dependencies; print(code_hash(sys.argv[1]), *sorted(p.name for p in dependencies(sys.argv[1])))"

    def run(path) -> list[str]:
        r = subprocess.run(
            [sys.executable, "-c", probe, str(path)],
            env={**os.environ, "BONEPOSE_CACHE_DIR": str(cache)},
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert r.returncode == 0, r.stderr
        return r.stdout.split()

    reconstruct = ROOT / "workflow" / "scripts" / "reconstruct.py"
    cold = run(reconstruct)
    assert (cache / CACHE_NAME).is_file()
    assert cold == run(reconstruct) and cold[0] == code_hash(reconstruct)
    script.write_text("from bonepose import so3\n", encoding="utf-8")
    first = run(script)
    assert "so3.py" in first and "angles.py" not in first
    script.write_text("from bonepose import angles\n", encoding="utf-8")
    assert "angles.py" in run(script)
    (cache / CACHE_NAME).write_text("{not json", encoding="utf-8")
    assert run(reconstruct) == cold
    assert isinstance(json.loads((cache / CACHE_NAME).read_text(encoding="utf-8")), dict)


def test_report_holds_every_figure_and_table(run_dir):
    import subprocess

    from helpers import SNAKEMAKE

    r = subprocess.run(
        [str(SNAKEMAKE), "--report", "results/report.html"], cwd=run_dir, capture_output=True, text=True, timeout=300
    )
    assert r.returncode == 0, r.stderr[-2000:]
    html = (run_dir / "results" / "report.html").read_text(errors="replace")
    for name in ("fig1_typical_trial.png", "fig2_angle_errors.png", "fig3_joint_centres.png"):
        assert name in html
    for name in TABLE_COLUMNS:
        assert f"{name}.csv" in html
    for caption in (
        "Equivalent of the paper",
        "Ensemble joint-angle errors",
        "Ensemble time-averaged joint dislocation",
    ):
        assert caption in html, caption
