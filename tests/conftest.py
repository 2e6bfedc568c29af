from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from bonepose.experiment import calibrate_from_config, simulate_trial, truth_from_config

ROOT = Path(__file__).resolve().parents[1]
RESOURCES = ROOT / "resources"


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def cfg() -> dict:
    with open(ROOT / "config.yaml", encoding="utf-8") as f:
        return yaml.safe_load(f)


@pytest.fixture(scope="session")
def model(cfg):
    return calibrate_from_config(cfg, ROOT)


@pytest.fixture(scope="session")
def truth(model, cfg):
    return truth_from_config(model, cfg, ROOT)


@pytest.fixture(scope="session")
def trials(model, truth, cfg):
    return [simulate_trial(model, truth, cfg, k) for k in range(int(cfg["trials"]))]


@pytest.fixture()
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


def random_rotations(rng: np.random.Generator, n: int) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return Rotation.random(n, random_state=rng).as_matrix()


@pytest.fixture(scope="session")
def run_dir(tmp_path_factory):
    """The default workflow, run once per session in a scratch copy."""
    from workflow_helpers import scratch_copy, snakemake

    d = scratch_copy(tmp_path_factory.mktemp("workflow"))
    r = snakemake(d)
    assert r.returncode == 0, r.stderr[-3000:]
    return d


#: Lines a test wants in CI's log whatever pytest captures (e.g. the SLURM run's sbatch submissions).
SUMMARY: list[str] = []


def pytest_terminal_summary(terminalreporter) -> None:
    if SUMMARY:
        terminalreporter.section("bonepose summary")
        for line in SUMMARY:
            terminalreporter.write_line(line)
