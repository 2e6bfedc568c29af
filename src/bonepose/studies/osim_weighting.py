"""What GOM's weighting does to OpenSim IK's answer under the paper's simulated skin artefact, on a lab's own model.

The truth: OpenSim's IK of a real walk on the subject's model (:func:`bonepose.osim.pipeline.run_osim`, the
setup's tasks and time range), and the model's markers at those coordinates. Each simulated trial adds the paper's
artefact to every marker (:func:`bonepose.experiment.artefacts.sinusoid`: ``A sin(ω t + φ)`` per coordinate, A up to
3 cm on the femurs and 1 cm elsewhere, ω up to three times the gait frequency's, one seeded stream per trial), and
solves OpenSim's IK twice: with the setup's marker weights, and with GOM's (each body's markers by the inverse of
its rigid-fit residual, :func:`bonepose.osim.ik.residual_weights`). One row per coordinate and weighting: the RMS
error against the truth (deg, or mm for translations) over the frames, its mean and SD over the trials, and in how
many trials GOM's weighting gave the smaller error.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from bonepose.experiment.artefacts import sinusoid, trial_generators
from bonepose.io.trial import MarkerTrial
from bonepose.osim.ik import IKTasks, residual_weights, solve_ik
from bonepose.osim.kinematics import marker_positions
from bonepose.osim.pipeline import run_osim

__all__ = ["AMPLITUDE_MAX_M", "GAIT_HZ", "WEIGHTING_COLUMNS", "weighting_rows"]

#: The paper's amplitude limits by body (m): the thighs 3 cm, every other body 1 cm.
AMPLITUDE_MAX_M = {"femur_r": 0.03, "femur_l": 0.03}
DEFAULT_AMPLITUDE_M = 0.01
#: The gait frequency the artefact's ω is drawn against (Hz): ω up to 3 × 2π × this, as the paper's.
GAIT_HZ = 1.0
#: The columns of :func:`weighting_rows`.
WEIGHTING_COLUMNS = (
    "coordinate",
    "unit",
    "weighting",
    "trials",
    "rms_error_mean",
    "rms_error_sd",
    "trials_gom_smaller",
)


def weighting_rows(*, model: Path, trial: Path, setup: Path | None, trials: int = 20, seed: int = 1999) -> list[dict]:
    """The rows (see the module) for the walk ``trial`` on ``model`` with ``setup``."""
    run = run_osim(model=model, trial=trial, setup=setup)
    m, res = run.model, run.result
    tasks = run.setup.tasks if run.setup is not None else IKTasks()
    q_true = res.q
    dependent = {c.dependent for c in m.couplers}  # a coupler's dependent follows its independent coordinate
    keep = np.isfinite(q_true).all(axis=0) & np.array(
        [not c.locked and k not in dependent for k, c in enumerate(m.coordinates)]
    )
    truth_x = marker_positions(m, m.couple(np.nan_to_num(q_true)))
    used = [m.marker_names.index(n) for n in res.markers]
    x_true = truth_x[:, used]
    limits = np.array([AMPLITUDE_MAX_M.get(m.markers[k].body, DEFAULT_AMPLITUDE_M) for k in used])
    t = res.time_s - res.time_s[0]
    errors: dict[str, list[NDArray]] = {"setup": [], "trial_mean": []}
    for rng in trial_generators(seed, trials):
        art = sinusoid(rng, limits, 3.0 * 2.0 * np.pi * GAIT_HZ)
        sim = MarkerTrial(tuple(res.markers), x_true + art.displacement(t), run.trial.rate_hz, res.time_s, "simulated")
        for weighting in errors:
            w = tasks if weighting == "setup" else IKTasks(residual_weights(m, sim, tasks), tasks.coordinates)
            q = solve_ik(m, sim, w).q
            errors[weighting].append(np.sqrt(np.nanmean((q - q_true) ** 2, axis=0)))
    rows = []
    e_setup, e_gom = np.array(errors["setup"]), np.array(errors["trial_mean"])
    for k, c in enumerate(m.coordinates):
        if not keep[k]:
            continue
        scale, unit = (1e3, "mm") if c.motion == "translational" else (180.0 / np.pi, "deg")
        for weighting, e in (("setup", e_setup), ("trial_mean", e_gom)):
            rows.append(
                {
                    "coordinate": c.name,
                    "unit": unit,
                    "weighting": weighting,
                    "trials": trials,
                    "rms_error_mean": float(scale * e[:, k].mean()),
                    "rms_error_sd": float(scale * e[:, k].std(ddof=1)) if trials > 1 else float("nan"),
                    "trials_gom_smaller": int((e_gom[:, k] < e_setup[:, k]).sum()),
                }
            )
    return rows
