from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from bonepose.experiment.settings import ArtefactSettings, DataSettings, SimulationSettings, TruthSettings
from bonepose.experiment.simulation import calibrate_experiment, simulate_trials, true_motion
from bonepose.methods.gom import GomOptions

ROOT = Path(__file__).resolve().parents[1]
RESOURCES = ROOT / "resources"


def _with_defaults(value: object, schema: dict) -> object:
    """``value`` with every default of the JSON schema ``schema`` filled in where it is absent (objects, recursively)."""
    if not isinstance(value, dict):
        return value
    for key, sub in schema.get("properties", {}).items():
        if key not in value and "default" in sub:
            value[key] = sub["default"]
        if key in value:
            value[key] = _with_defaults(value[key], sub)
    return value


def load_config(path: Path = ROOT / "config.yaml") -> dict:
    """The workflow's config with the schema's defaults filled, as the workflow reads it; read with PyYAML alone, so
    that the library's fixtures need no Snakemake (the workflow tests validate it with Snakemake's own check)."""
    with open(path, encoding="utf-8") as f:
        cfg = yaml.safe_load(f)
    with open(ROOT / "workflow" / "schemas" / "config.schema.yaml", encoding="utf-8") as f:
        schema = yaml.safe_load(f)
    out = _with_defaults(cfg, schema)
    assert isinstance(out, dict)
    return out


def simulation_settings(cfg: dict) -> SimulationSettings:
    """The config's draw of trials, as the simulate rule builds it."""
    return SimulationSettings(
        seed=int(cfg["seed"]), trials=int(cfg["trials"]), artefact=ArtefactSettings(**cfg["artefact"])
    )


@pytest.fixture(scope="session")
def cfg() -> dict:
    return load_config()


@pytest.fixture(scope="session")
def data(cfg) -> DataSettings:
    return DataSettings(**cfg["data"]).under(ROOT)


@pytest.fixture(scope="session")
def sim(cfg) -> SimulationSettings:
    return simulation_settings(cfg)


@pytest.fixture(scope="session")
def model(data):
    return calibrate_experiment(data)


@pytest.fixture(scope="session")
def truth(model, data, cfg):
    return true_motion(model, data, TruthSettings(**cfg["truth"]), GomOptions(**cfg["gom"]))


@pytest.fixture(scope="session")
def trials(model, truth, sim):
    return simulate_trials(model, truth, sim)


@pytest.fixture()
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


def random_rotations(rng: np.random.Generator, n: int) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return Rotation.random(n, random_state=rng).as_matrix()


@pytest.fixture(scope="session")
def run_dir(tmp_path_factory):
    """The default workflow, run once per session in a scratch copy."""
    from helpers import scratch_copy, snakemake

    d = scratch_copy(tmp_path_factory.mktemp("workflow"))
    r = snakemake(d)
    assert r.returncode == 0, r.stderr[-3000:]
    return d


@pytest.fixture(scope="session")
def small_run_dir(tmp_path_factory):
    """The small end-to-end config (4 trials, beyond and real data off), run once per session in a scratch copy."""
    from helpers import scratch_copy, small_config, snakemake

    d = scratch_copy(tmp_path_factory.mktemp("small"))
    small_config(d)
    r = snakemake(d)
    assert r.returncode == 0, r.stderr[-3000:]
    return d


def pytest_terminal_summary(terminalreporter) -> None:
    from helpers import SUMMARY

    if SUMMARY:
        terminalreporter.section("bonepose summary")
        for line in SUMMARY:
            terminalreporter.write_line(line)


#: The SLURM run started in the background (tests/workflow/test_slurm.py), if a slurm test was collected.
_SLURM: dict = {}


def pytest_collection_finish(session) -> None:
    """Start the SLURM run as soon as collection ends when a slurm test will run, so its sbatch round trips overlap the suite."""
    if not any(item.get_closest_marker("slurm") for item in session.items):
        return
    import tempfile

    from slurm_helpers import start_background

    root = Path(tempfile.mkdtemp(prefix="bonepose-slurm-"))
    try:
        _SLURM["run"] = start_background(root)
    except Exception as e:  # noqa: BLE001 - reported by the test itself
        _SLURM["error"] = e


@pytest.fixture(scope="session")
def slurm_background():
    """The background SLURM run (None without SLURM); an error starting it fails the test that needs it."""
    if "error" in _SLURM:
        raise _SLURM["error"]
    return _SLURM.get("run")


def pytest_sessionfinish(session, exitstatus) -> None:
    run = _SLURM.pop("run", None)
    if run is not None:
        run.close()
