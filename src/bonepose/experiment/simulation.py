"""The paper's computer experiment: a calibrated model, a true motion, simulated trials, scored.

The workflow's scripts and the tests call these with typed settings
(:mod:`bonepose.experiment.settings`), so there is one place where the experiment's
settings become a calibrated model, a true motion, a simulated trial and a
method's error records.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from bonepose._shared.atomic import atomic_write_text
from bonepose.angles import joint_angles
from bonepose.calibration.hip_centre import PAPER_HIP_CENTRE, HipCentre
from bonepose.calibration.static import calibrate
from bonepose.exceptions import InputError
from bonepose.experiment.artefacts import (
    JointDrivenArtefact,
    RigidClusterArtefact,
    SinusoidArtefact,
    amplitude_limits,
    joint_driven,
    rigid_cluster,
    sinusoid,
    trial_generators,
)
from bonepose.experiment.settings import DataSettings, SimulationSettings, TruthSettings
from bonepose.experiment.tables import trial_records
from bonepose.experiment.truth import Truth, experimental_motion
from bonepose.io.markermap import load_markermap
from bonepose.io.poses import read_markers, read_poses, write_markers, write_poses
from bonepose.io.tables import write_angles
from bonepose.io.trc import read_trc
from bonepose.methods import reconstruct_trials
from bonepose.methods.checks import check_determined
from bonepose.methods.gom import GomOptions
from bonepose.model import Model

if TYPE_CHECKING:
    from bonepose.experiment.truth import Truth

# scipy (for the truth) and pyarrow (for the result files) are imported where
# they are used: every workflow job imports this module, and those imports
# would cost a per-trial job more time than its work.

Array = NDArray[np.float64]

__all__ = [
    "calibrate_experiment",
    "true_motion",
    "simulate_trial",
    "simulate_trials",
    "SimulatedTrial",
    "save_truth",
    "save_artefact",
    "load_truth",
    "trial_names",
    "score_trials",
]


def trial_names(n_trials: int) -> list[str]:
    """``trial01`` ... (1-based, at least two digits), the workflow's trial ids."""
    width = max(2, len(str(n_trials)))
    return [f"trial{k + 1:0{width}d}" for k in range(n_trials)]


def calibrate_experiment(data: DataSettings) -> Model:
    """Calibrate the model from ``data.static`` and the marker map, for ``data.side``."""
    static = read_trc(data.static)
    mmap = load_markermap(data.marker_map)
    model = calibrate(static, mmap, data.sides, hip=HipCentre(PAPER_HIP_CENTRE))
    check_determined(model, static.source)
    model.meta["static_trial"] = str(data.static)
    return model


def true_motion(
    model: Model, data: DataSettings, truth: TruthSettings, gom_options: GomOptions = GomOptions()
) -> Truth:
    """The true motion from ``data.walk``, reconstructed by GOM with ``gom_options`` (see :mod:`bonepose.experiment.truth`)."""

    walk = read_trc(data.walk)
    expected = data.walk_rate_hz
    if expected is not None and abs(walk.rate_hz - float(expected)) > 1e-9:
        raise InputError(
            walk.source,
            "DataRate",
            f"the trial is sampled at {walk.rate_hz:g} Hz; the experiment expects {float(expected):g} Hz (walk_rate_hz)",
        )
    return experimental_motion(model, walk, truth, gom_options)


@dataclass
class SimulatedTrial:
    """One simulated trial: measured markers (N, M, 3) in m and the artefact drawn."""

    index: int
    markers: Array
    artefact: SinusoidArtefact | JointDrivenArtefact | RigidClusterArtefact


def simulate_trial(model: Model, truth: Truth, sim: SimulationSettings, index: int) -> SimulatedTrial:
    """Trial ``index`` (0-based): the true markers plus its own artefact draw.

    The generator is the ``index``-th child of ``SeedSequence(sim.seed)``
    spawned ``sim.trials`` times, so each trial is rebuilt alone, byte for
    byte, whatever else runs.
    """

    a = sim.artefact
    n_trials = int(sim.trials)
    if not 0 <= index < n_trials:
        raise IndexError(f"trial index {index} outside 0..{n_trials - 1}")
    rng = trial_generators(int(sim.seed), n_trials)[index]
    limits = amplitude_limits(model, dict(a.amplitude_max_m))
    omega_max = float(a.frequency_max_gait_multiple) * 2.0 * np.pi * truth.gait_frequency_hz
    phase_max = float(a.phase_max_rad)
    art: SinusoidArtefact | JointDrivenArtefact | RigidClusterArtefact
    if a.model == "sinusoid":
        art = sinusoid(rng, limits, omega_max, phase_max)
    elif a.model == "joint_driven":
        art = joint_driven(rng, model, limits, joint_angles(model, truth.poses))
    else:
        art = rigid_cluster(rng, model, truth.poses.R, limits, omega_max, float(a.rigid_fraction), phase_max)
    return SimulatedTrial(index=index, markers=truth.markers + art.displacement(truth.time_s), artefact=art)


def simulate_trials(model: Model, truth: Truth, sim: SimulationSettings) -> list[SimulatedTrial]:
    """Every trial of ``sim``, in order."""
    return [simulate_trial(model, truth, sim, k) for k in range(int(sim.trials))]


def save_artefact(path: str | Path, trial: SimulatedTrial, sim: SimulationSettings, labels: tuple[str, ...]) -> None:
    """Write one trial's artefact draw as JSON: its index, the seed, the marker order and the draw's parameters."""
    doc = {"trial_index": int(trial.index), "seed": int(sim.seed), "markers": list(labels), **trial.artefact.to_dict()}
    atomic_write_text(path, json.dumps(doc, indent=1) + "\n")


def save_truth(truth: Truth, model: Model, folder: str | Path) -> None:
    """Write ``poses.parquet``, ``markers.parquet``, ``angles.csv`` and ``truth.json``."""

    folder = Path(folder)
    write_poses(folder / "poses.parquet", truth.poses, truth.time_s)
    write_markers(folder / "markers.parquet", model.marker_labels, truth.markers, truth.time_s)
    write_angles(folder / "angles.csv", joint_angles(model, truth.poses), model.joint_map(), truth.time_s)
    meta = {
        "frames": int(truth.time_s.size),
        "rate_hz": float(1.0 / (truth.time_s[1] - truth.time_s[0])),
        "gait_frequency_hz": truth.gait_frequency_hz,
    }
    atomic_write_text(folder / "truth.json", json.dumps(meta, indent=2) + "\n")


def load_truth(model: Model, poses: str | Path, markers: str | Path, meta: str | Path) -> Truth:
    """Read what :func:`save_truth` wrote: its ``poses.parquet``, ``markers.parquet`` and ``truth.json``."""

    p, time_s, _ = read_poses(poses)
    labels, m, _ = read_markers(markers)
    if labels != model.marker_labels:
        raise ValueError(f"{markers}: truth markers {labels} do not match the model's {model.marker_labels}")
    doc = json.loads(Path(meta).read_text(encoding="utf-8"))
    return Truth(
        coordinates=model.coordinates(p),
        poses=p,
        markers=m,
        time_s=time_s,
        gait_frequency_hz=float(doc["gait_frequency_hz"]),
    )


def score_trials(
    model: Model, truth: Truth, sim: SimulationSettings, method: str, gom_options: GomOptions = GomOptions()
) -> list[dict[str, list]]:
    """Simulate the trials of ``sim`` and score one method: one record dict per trial.

    Each record has the columns of :func:`bonepose.experiment.tables.trial_records`.
    Methods of the GOM family run with ``gom_options``.
    """

    markers = [t.markers for t in simulate_trials(model, truth, sim)]
    return [
        trial_records(rec.model or model, rec.poses, truth.poses, model)
        for rec in reconstruct_trials(method, model, markers, gom_options)
    ]
