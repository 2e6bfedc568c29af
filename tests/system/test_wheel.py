"""The package a lab installs: the wheel, with the core dependencies only, reconstructs a shipped trial.

Builds the wheel from this tree, installs it into a fresh environment with the core dependencies the lock
file pins (no extras: no matplotlib, rerun, numba or snakemake), and runs the installed command line on
subject01 with the shipped map found by name, outside the source tree.
"""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from helpers import ROOT

pytestmark = pytest.mark.slow

UV = ROOT / ".tools" / "bin" / "uv"


def _uv(*args: str, cwd: Path = ROOT) -> str:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("UV_PROJECT", "VIRTUAL_ENV"))}
    env["UV_PYTHON_DOWNLOADS"] = "never"
    run = subprocess.run([str(UV), *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, f"uv {' '.join(args)}:\n{run.stderr[-3000:]}"
    return run.stdout


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    if not UV.exists():
        pytest.skip("uv is bootstrapped by `make env` (.tools/bin/uv)")
    work = tmp_path_factory.mktemp("wheel")
    _uv("build", "--wheel", "--out-dir", str(work / "dist"), str(ROOT))
    (wheel,) = (work / "dist").glob("bonepose-*.whl")
    core = _uv("export", "--frozen", "--no-emit-project", "--no-hashes", "--no-header", "--no-dev")
    (work / "core.txt").write_text(core)
    venv = work / "venv"
    _uv("venv", "--python", sys.executable, str(venv))
    python = venv / "bin" / "python"
    _uv("pip", "install", "--python", str(python), "-r", str(work / "core.txt"), str(wheel))
    return work


def test_the_wheel_holds_the_maps_the_types_and_the_kernel_source(installed: Path):
    (wheel,) = (installed / "dist").glob("bonepose-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for name in (
        "bonepose/py.typed",
        "bonepose/__init__.pyi",
        "bonepose/data/markermaps/plugin_gait.yaml",
        "bonepose/data/markermaps/opensim_gait2354.yaml",
        "bonepose/data/motmaps/gait2354.yaml",
        "bonepose/methods/native/kernels.c",
    ):
        assert name in names, name
    assert not any("__pycache__" in n or n.endswith(".so") for n in names)


def test_the_core_install_has_no_extra(installed: Path):
    python = installed / "venv" / "bin" / "python"
    probe = "import importlib.util as u; print([m for m in ('matplotlib', 'rerun', 'numba', 'snakemake') if u.find_spec(m)])"
    run = subprocess.run([str(python), "-c", probe], capture_output=True, text=True)
    assert run.stdout.strip() == "[]", run.stdout + run.stderr


def test_the_installed_command_line_reconstructs_a_shipped_trial(installed: Path, tmp_path: Path):
    bonepose = installed / "venv" / "bin" / "bonepose"
    s01 = ROOT / "resources" / "opensim_subject01"
    env = {**os.environ, "BONEPOSE_CACHE_DIR": str(tmp_path / "cache")}
    out = tmp_path / "out"
    args = [str(bonepose), "reconstruct", "--static", str(s01 / "subject01_static.trc")]
    args += ["--trial", str(s01 / "subject01_walk1.trc"), "--markers", "opensim_gait2354", "--out", str(out)]
    run = subprocess.run(
        [*args, "--no-report", "--no-recording"], cwd=tmp_path, env=env, capture_output=True, text=True
    )
    assert run.returncode == 0, run.stderr
    for name in ("poses.parquet", "angles.csv", "angles.mot", "summary.json", "events.csv", "cycles.csv"):
        assert (out / name).stat().st_size > 0, name
    # the default outputs need the viz extra: one line that says so, nothing written
    again = subprocess.run(args[:-1] + [str(tmp_path / "again")], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert again.returncode == 1 and again.stderr.count("\n") == 1, again.stderr
    assert "bonepose[viz]" in again.stderr
    assert not (tmp_path / "again").exists()
