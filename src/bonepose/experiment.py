"""The paper's computer experiment, as plain functions of a config mapping.

The workflow's scripts and the tests call these, so there is one place
where a config becomes a calibrated model, a true motion and a simulated
trial. The config keys are documented in ``config.yaml`` and checked by
``workflow/schemas/config.schema.yaml``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING
import json
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from .errors import InputError
from .artefacts import JointDrivenArtefact, RigidClusterArtefact, SinusoidArtefact, amplitude_limits, sinusoid, trial_generators
from .calibration import calibrate
from .io.markermap import load_markermap
from .io.trc import read_trc
from .model import Model
from ._atomic import atomic_write_text

if TYPE_CHECKING:
    from .truth import Truth

# scipy (for the truth) and pyarrow (for the result files) are imported where
# they are used: every workflow job imports this module, and those imports
# would cost a per-trial job more time than its work.

Array = NDArray[np.float64]

__all__ = [
    "calibrate_from_config",
    "truth_from_config",
    "simulate_trial",
    "SimulatedTrial",
    "sides_of",
    "save_truth",
    "load_truth",
    "trial_names",
]


def trial_names(n_trials: int) -> list[str]:
    """``trial01`` ... (1-based, at least two digits), the workflow's trial ids."""
    width = max(2, len(str(n_trials)))
    return [f"trial{k + 1:0{width}d}" for k in range(n_trials)]


def sides_of(cfg: dict) -> tuple[str, ...]:
    side = cfg["data"].get("side", "right")
    return ("right", "left") if side == "both" else (side,)


def _path(cfg: dict, key: str, root: Path | None) -> Path:
    p = Path(cfg["data"][key])
    return p if p.is_absolute() or root is None else root / p


def calibrate_from_config(cfg: dict, root: Path | None = None) -> Model:
    """Calibrate the model from ``cfg["data"]["static"]`` and the marker map."""
    static = read_trc(_path(cfg, "static", root))
    mmap = load_markermap(_path(cfg, "marker_map", root))
    model = calibrate(static, mmap, sides_of(cfg))
    model.meta["static_trial"] = str(cfg["data"]["static"])
    return model


def truth_from_config(model: Model, cfg: dict, root: Path | None = None) -> Truth:
    """The true motion from ``cfg["data"]["walk"]`` and ``cfg["truth"]``."""
    from .truth import experimental_motion

    t = cfg["truth"]
    walk = read_trc(_path(cfg, "walk", root))
    expected = cfg["data"].get("walk_rate_hz")
    if expected is not None and abs(walk.rate_hz - float(expected)) > 1e-9:
        raise InputError(walk.source, "DataRate", f"the trial is sampled at {walk.rate_hz:g} Hz; config data.walk_rate_hz expects {float(expected):g} Hz")
    return experimental_motion(
        model,
        walk,
        cycle_start_s=float(t["cycle_start_s"]),
        cycle_end_s=float(t["cycle_end_s"]),
        cutoff_hz=float(t["cutoff_hz"]),
        n_frames=int(t["frames"]),
        rate_hz=float(t["rate_hz"]),
        filter_order=int(t.get("filter_order", 4)),
    )


@dataclass
class SimulatedTrial:
    """One simulated trial: measured markers (N, M, 3) in m and the artefact drawn."""

    index: int
    markers: Array
    artefact: SinusoidArtefact | JointDrivenArtefact | RigidClusterArtefact


def simulate_trial(model: Model, truth: Truth, cfg: dict, index: int) -> SimulatedTrial:
    """Trial ``index`` (0-based): the true markers plus its own artefact draw.

    The generator is the ``index``-th child of ``SeedSequence(cfg["seed"])``
    spawned ``cfg["trials"]`` times, so each trial is rebuilt alone, byte for
    byte, whatever else runs.
    """
    from .artefacts import MODELS, joint_driven, rigid_cluster

    a = cfg["artefact"]
    kind = a.get("model", "sinusoid")
    if kind not in MODELS:
        raise ValueError(f"unknown artefact model {kind!r}; expected one of {', '.join(MODELS)}")
    n_trials = int(cfg["trials"])
    if not 0 <= index < n_trials:
        raise IndexError(f"trial index {index} outside 0..{n_trials - 1}")
    rng = trial_generators(int(cfg["seed"]), n_trials)[index]
    limits = amplitude_limits(model, {k: float(v) for k, v in a["amplitude_max_m"].items()})
    omega_max = float(a["frequency_max_gait_multiple"]) * 2.0 * np.pi * truth.gait_frequency_hz
    phase_max = float(a.get("phase_max_rad", 2.0 * np.pi))
    if kind == "sinusoid":
        art = sinusoid(rng, limits, omega_max, phase_max)
    elif kind == "joint_driven":
        from .angles import joint_angles

        art = joint_driven(rng, model, limits, joint_angles(model, truth.poses), joint_sides(model))
    else:
        art = rigid_cluster(rng, model, truth.poses.R, limits, omega_max, float(a.get("rigid_fraction", 0.7)), phase_max)
    return SimulatedTrial(index=index, markers=truth.markers + art.displacement(truth.time_s), artefact=art)


def joint_sides(model: Model) -> dict[str, str]:
    """Side of each joint (``hip_r`` -> ``right``)."""
    return {name: model.segments[ic].side for name, _ip, ic in model.joints()}


def save_truth(truth: Truth, model: Model, folder: str | Path) -> None:
    """Write ``poses.parquet``, ``markers.parquet``, ``angles.csv`` and ``truth.json``."""
    from .angles import joint_angles
    from .io.results import write_angles, write_markers, write_poses

    folder = Path(folder)
    write_poses(folder / "poses.parquet", truth.poses, truth.time_s)
    write_markers(folder / "markers.parquet", model.marker_labels, truth.markers, truth.time_s)
    write_angles(folder / "angles.csv", joint_angles(model, truth.poses), joint_sides(model), truth.time_s)
    meta = {"frames": int(truth.time_s.size), "rate_hz": float(1.0 / (truth.time_s[1] - truth.time_s[0])), "gait_frequency_hz": truth.gait_frequency_hz}
    atomic_write_text(folder / "truth.json", json.dumps(meta, indent=2) + "\n")


def load_truth(model: Model, folder: str | Path) -> Truth:
    """Read what :func:`save_truth` wrote."""
    from .io.results import read_markers, read_poses
    from .truth import Truth

    folder = Path(folder)
    poses, time_s, _ = read_poses(folder / "poses.parquet")
    labels, markers, _ = read_markers(folder / "markers.parquet")
    if labels != model.marker_labels:
        raise ValueError(f"{folder}: truth markers {labels} do not match the model's {model.marker_labels}")
    meta = json.loads((folder / "truth.json").read_text(encoding="utf-8"))
    return Truth(coordinates=model.coordinates(poses), poses=poses, markers=markers, time_s=time_s, gait_frequency_hz=float(meta["gait_frequency_hz"]))


def beyond_records(model: Model, truth: Truth, cfg: dict, method: str, gom_options: dict | None = None) -> dict[str, list]:
    """Simulate ``cfg["trials"]`` trials with ``cfg["artefact"]`` and score one method: long records.

    Columns: ``trial`` (1-based) and the columns of
    :func:`bonepose.tables.trial_records`, one block per trial.
    """
    from .methods import reconstruct_trials
    from .tables import RECORD_COLUMNS, trial_records

    n = int(cfg["trials"])
    markers = [simulate_trial(model, truth, cfg, k).markers for k in range(n)]
    opts = (gom_options or {}) if method.startswith("gom") else {}
    out: dict[str, list] = {c: [] for c in ("trial", *RECORD_COLUMNS)}
    for k, rec in enumerate(reconstruct_trials(method, model, markers, **opts)):
        r = trial_records(model, rec.poses, truth.poses)
        out["trial"] += [k + 1] * len(r["measure"])
        for c in RECORD_COLUMNS:
            out[c] += r[c]
    return out


def split_records(long: dict[str, list]) -> list[dict[str, list]]:
    """The inverse of the ``trial`` blocks of :func:`beyond_records`: one record dict per trial."""
    from .tables import RECORD_COLUMNS

    trials: dict[str, dict[str, list]] = {}
    for i, t in enumerate(long["trial"]):
        d = trials.setdefault(str(t), {c: [] for c in RECORD_COLUMNS})
        for c in RECORD_COLUMNS:
            d[c].append(long[c][i])
    return [trials[k] for k in sorted(trials, key=lambda s: int(float(s)))]
