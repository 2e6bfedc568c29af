"""The tests' shared helpers: a scratch copy of the project with its config edited as
data, the workflow and the CLI run, a free port, and the comparison of two runs."""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import signal
import socket
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = Path(sys.executable).with_name("snakemake")

#: Lines a test wants in CI's log whatever pytest captures (e.g. the SLURM run's sbatch submissions); conftest prints them.
SUMMARY: list[str] = []

#: The shipped trials and maps the tests read.
RESOURCES = ROOT / "resources"
S01 = RESOURCES / "opensim_subject01"
PIG = RESOURCES / "pycgm_vicon"
MAPS = ROOT / "src" / "bonepose" / "data" / "markermaps"
#: Other labs' trials beside their references (never copied into the repository): ``$BONEPOSE_CORPUS``, else ``../shared``'s.
CORPUS = Path(os.environ.get("BONEPOSE_CORPUS", ROOT.parent / "shared" / "data" / "corpus"))
#: Skips a test where the corpus is not on the machine.
needs_corpus = pytest.mark.skipif(not CORPUS.is_dir(), reason=f"the corpus ({CORPUS}) is not on this machine")
STATIC = S01 / "subject01_static.trc"
WALK = S01 / "subject01_walk1.trc"
GAIT = MAPS / "opensim_gait2354.yaml"


def scratch_copy(dest: Path) -> Path:
    """Copy what the workflow needs (not results/) into ``dest``."""
    dest.mkdir(parents=True, exist_ok=True)
    for name in ("Snakefile", "config.yaml"):
        shutil.copy2(ROOT / name, dest / name)
    for name in ("workflow", "resources", "profiles", "config", "src/bonepose/data"):
        shutil.copytree(ROOT / name, dest / name, ignore=shutil.ignore_patterns("__pycache__"))
    return dest


def cohort_run(
    workdir: Path, *args: str, subjects: int = 2, trials: int = 2, real: bool = False, timeout: float = 600
) -> subprocess.CompletedProcess:
    """Write the example cohort (``subjects`` synthetic subjects of ``trials`` trials, the real two with ``real``) into
    ``workdir``'s results/cohort_example and run the cohort workflow on it with ``args``."""
    cmd = [
        sys.executable,
        "-m",
        "bonepose.cohort.example",
        "results/cohort_example",
        "--subjects",
        str(subjects),
        "--trials",
        str(trials),
        "--root",
        str(workdir),
    ]
    subprocess.run(cmd + ([] if real else ["--no-real"]), cwd=workdir, check=True, capture_output=True, timeout=120)
    return subprocess.run(
        [str(SNAKEMAKE), "--configfile", "config/cohort.yaml", *args],
        cwd=workdir,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def same_tree(a: Path, b: Path, *, at_least: int) -> None:
    """Every file under ``a`` (logs and benchmarks aside) is under ``b`` with the same bytes, recordings with the same logical content."""
    from bonepose._workflow.regression import recording_digest

    files = sorted(
        p.relative_to(a)
        for p in a.rglob("*")
        if p.is_file() and not ({"logs", ".benchmarks"} & set(p.relative_to(a).parts))
    )
    assert len(files) >= at_least, len(files)
    for rel in files:
        assert (b / rel).is_file(), f"{rel} is missing from {b}"
        if rel.suffix == ".rrd":
            assert recording_digest(a / rel) == recording_digest(b / rel), rel
        else:
            assert (a / rel).read_bytes() == (b / rel).read_bytes(), rel


def snakemake(workdir: Path, *args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(SNAKEMAKE), "--cores", "2", *args],
        cwd=workdir,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def stop_group(proc: subprocess.Popen, timeout: float = 10) -> bool:
    """SIGTERM a process started with ``start_new_session=True`` and its children; SIGKILL what is left after ``timeout``.

    Returns whether it had to SIGKILL.
    """
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGTERM)
    try:
        proc.wait(timeout=timeout)
        return False
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        return True


def write_config(workdir: Path, edit: Callable[[dict], None] | None = None, **top: object) -> dict:
    """Rewrite ``workdir/config.yaml`` through YAML: set top-level keys, and/or let ``edit`` change the dict; return it."""
    path = workdir / "config.yaml"
    cfg = yaml.safe_load(path.read_text(encoding="utf-8"))
    cfg.update(top)
    if edit is not None:
        edit(cfg)
    path.write_text(yaml.safe_dump(cfg, sort_keys=False), encoding="utf-8")
    return cfg


def small_config(workdir: Path, trials: int = 4) -> dict:
    """The end-to-end config for slow checks that need no full default run: a few trials, beyond and real data off, three seeds in the seed study, a small centre study, no CGM1 study, a small fidelity grid."""

    def edit(cfg: dict) -> None:
        cfg["beyond"]["enabled"] = False
        cfg["realdata"]["enabled"] = False
        cfg["seed_study"]["seeds"] = [cfg["seed"], 1, 2]
        cfg["centre_study"].update(trials=3, artefact_models=["sinusoid"], offsets_m=[0.02], score_scales=[0.0, 1.0])
        cfg["cgm1_study"]["enabled"] = (
            False  # the default run and tests/cgm1/test_gom.py cover it; one sbatch job less on SLURM
        )
        cfg["fidelity"].update(
            trials=6, sample=3, markers=[4, 8], spreads=[1.0]
        )  # the stage's whole path, 24 readings of 6 trials

    return write_config(workdir, edit, trials=trials)


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass
class CliResult:
    returncode: int
    stderr: str
    stdout: str


def run_cli(*args: str) -> CliResult:
    """``bonepose ARGS`` in this process (its exit status and what it printed), so the test pays no start-up.

    Without side jobs (:mod:`bonepose.lab.sidejob`): pytest's process runs threads (rerun's among them) that a fork
    should not copy. tests/lab/test_sidejob.py runs the command line as a process of its own, with them.
    """
    from bonepose.cli import main

    err, out = io.StringIO(), io.StringIO()
    before = os.environ.get("BONEPOSE_SIDE_JOBS")
    os.environ["BONEPOSE_SIDE_JOBS"] = "0"
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            rc = main(list(args))
        except SystemExit as e:  # argparse
            rc = int(e.code or 0)
        finally:
            if before is None:
                del os.environ["BONEPOSE_SIDE_JOBS"]
            else:
                os.environ["BONEPOSE_SIDE_JOBS"] = before
    return CliResult(rc, err.getvalue(), out.getvalue())


#: The result files two runs of the workflow are compared on.
COMPARED = (
    "tables/*.csv",
    "figures/*.png",
    "reconstructions/*/*.parquet",
    "trials/*/*",
    "angles/*/*.csv",
    "errors/*/*.csv",
    "truth/*",
    "calibration/model.json",
    "realdata/*/*.parquet",
    "realdata/*/*.json",
)


def same_outputs(a: Path, b: Path, *, at_least: int = 250) -> None:
    """Every result file of run ``a`` equals run ``b``'s byte for byte (recordings: logical content)."""
    from bonepose._workflow.regression import recording_digest

    files = sorted({p.relative_to(a) for pat in COMPARED for p in a.glob(pat)})
    assert len(files) >= at_least, len(files)
    for rel in files:
        assert (b / rel).is_file(), f"{rel} is missing from {b}"
        assert (a / rel).read_bytes() == (b / rel).read_bytes(), rel
    for rrd in sorted(a.glob("recordings/*.rrd")):
        assert recording_digest(rrd) == recording_digest(b / "recordings" / rrd.name), rrd.name


def readme_tables():
    """docs/readme_tables.py as a module: the tables of numbers of the README and the site."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("readme_tables", ROOT / "docs" / "readme_tables.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod
