"""A trial on a lab's own OpenSim model: ``bonepose reconstruct --osim model.osim [--ik-setup setup.xml] --trial t``.

:func:`run_osim` reads the model (:func:`~bonepose.osim.model.read_osim`), the setup's tasks and time range
(:func:`~bonepose.osim.setup.read_ik_setup`; without one, every model marker the trial holds at weight 1 over the
whole trial) and the trial (TRC or C3D, in bonepose's lab axes: Y up, as OpenSim's models are), and solves OpenSim's
inverse kinematics to its optimum (:func:`~bonepose.osim.ik.solve_ik`). :func:`osim_files` writes it into ``--out``:

- ``ik.mot``: the model's coordinates over time, as OpenSim's IK tool writes them (rotational coordinates in
  degrees, translational and coupled ones in the model's units, m or rad), and ``bonepose_flagged`` (1 where a frame
  is to be doubted: not converged, a used marker missing, a clamped coordinate held at its bound, or a coordinate
  that no marker of the frame moves, which is left empty: NaN);
- ``marker_errors.csv``: per frame, the markers used, the marker error's RMS and largest (m), OpenSim's objective,
  and the flags;
- ``summary.json``: the model, the setup, the frames, convergence, the flags' counts, each marker's RMS error (mm),
  the markers the setup weighs that the trial lacks, and the model's other markers it lacks (a static's, say).

Doubt is said, never hidden: a model marker that the objective would use and the trial lacks is named (a warning);
markers that fit the model only lying down (its up axis far from the lab's) or only metres off are a trial in other
axes or units than the model, and are refused in one line.
"""

from __future__ import annotations

import json
import logging
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from bonepose._shared.atomic import atomic_write_text
from bonepose.exceptions import InputError
from bonepose.io.inputs import MAX_TEXT_BYTES, MAX_TRIAL_BYTES, check_input_file, read_trial
from bonepose.io.mot import FLAG_COLUMN, write_mot
from bonepose.io.outset import OutputSet
from bonepose.io.tables import write_csv
from bonepose.io.trial import MarkerTrial
from bonepose.osim.ik import DEFAULT_MARKER_WEIGHT, IKResult, IKTasks, frames_in_range, residual_weights, solve_ik
from bonepose.osim.kinematics import forward, marker_positions
from bonepose.osim.model import OsimModel, read_osim
from bonepose.osim.setup import IKSetup, read_ik_setup

__all__ = [
    "FIT_LIMIT_M",
    "OSIM_OUTPUTS",
    "OSIM_WEIGHTINGS",
    "TILT_LIMIT_DEG",
    "OsimRun",
    "ik_columns",
    "osim_files",
    "run_osim",
    "write_osim",
]

log = logging.getLogger(__name__)

#: The files an OpenSim-model run writes.
OSIM_OUTPUTS = ("ik.mot", "marker_errors.csv", "summary.json")
#: A median marker RMS error above this (m) is not a model of these markers: another unit, or another subject.
FIT_LIMIT_M = 0.10
#: The model's up axis (against gravity) further than this from the lab's, in most frames: the trial's axes differ.
TILT_LIMIT_DEG = 60.0


@dataclass(frozen=True)
class OsimRun:
    """A solved trial: the model, its setup (None without one), the trial, the IK result, the flags (N,), and the
    summary."""

    model: OsimModel
    setup: IKSetup | None
    trial: MarkerTrial
    result: IKResult
    flagged: NDArray[np.bool_]
    summary: dict


def _root_tilt_deg(model: OsimModel, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N,) the angle between the first body's up axis (the model's −gravity in its own frame) and the lab's."""
    up = -model.gravity_m_s2 / max(float(np.linalg.norm(model.gravity_m_s2)), 1e-12)
    root = model.joints[0].child
    R = forward(model, q).R[root]
    body_up = R @ up
    return np.degrees(np.arccos(np.clip(body_up @ up, -1.0, 1.0)))


#: The marker weightings of an OpenSim-model run: the setup's (OpenSim's own answer), or GOM's W_i = I/e_i from each
#: body's rigid-fit residual (:func:`~bonepose.osim.ik.residual_weights`).
OSIM_WEIGHTINGS = ("setup", "trial_mean")


def run_osim(
    *,
    model: Path,
    trial: Path,
    setup: Path | None = None,
    vertical: str | None = None,
    max_iter: int = 200,
    weighting: str = "setup",
) -> OsimRun:
    """Read and solve (see the module), in memory; ``weighting`` one of :data:`OSIM_WEIGHTINGS`."""
    if weighting not in OSIM_WEIGHTINGS:
        raise InputError(None, "--weighting", f"is {weighting}; with --osim expected {' or '.join(OSIM_WEIGHTINGS)}")
    m = read_osim(model)
    su = None if setup is None else read_ik_setup(setup)
    if su is not None:
        su.check_model(m)
    tr = read_trial(trial, vertical=vertical)
    tasks = su.tasks if su is not None else IKTasks()
    wanted = [n for n in m.marker_names if tasks.marker_weights.get(n, DEFAULT_MARKER_WEIGHT) > 0]
    lacking = [n for n in wanted if n not in tr.labels]
    named_lacking = [n for n in lacking if n in tasks.marker_weights]
    if len(lacking) == len(wanted):
        raise InputError(
            trial,
            "markers",
            f"none of the model's markers ({', '.join(wanted[:6])} ...) is in the trial: expected the model's names",
        )
    if named_lacking:
        log.warning(
            "warning: %s: the setup weighs %d markers the trial lacks: %s (left out)",
            trial,
            len(named_lacking),
            ", ".join(named_lacking),
        )
    idx = frames_in_range(tr.time_s, su.time_range) if su is not None and su.time_range else None
    if weighting == "trial_mean":
        sub = tr if idx is None else MarkerTrial(tr.labels, tr.positions[idx], tr.rate_hz, tr.time_s[idx], tr.source)
        tasks = IKTasks(marker_weights=residual_weights(m, sub, tasks), coordinates=tasks.coordinates)
    res = solve_ik(m, tr, tasks, frames=idx, max_iter=max_iter)
    fit = float(np.nanmedian(res.marker_rms_m)) if np.isfinite(res.marker_rms_m).any() else math.inf
    if not fit <= FIT_LIMIT_M:
        raise InputError(
            trial,
            "markers",
            f"fit the model with a median RMS error of {fit * 1e3:.0f} mm (over {len(res.markers)} markers): "
            "expected a few mm; a trial in other units than the model, or of another subject",
        )
    tilt = _root_tilt_deg(m, res.q)
    if np.median(tilt) > TILT_LIMIT_DEG:
        raise InputError(
            trial,
            "axes",
            f"the model fits these markers only lying down (its up axis {np.median(tilt):.0f} deg from the lab's, "
            "median): a trial in other axes than the model (OpenSim's models are Y up; for a Z-up C3D, --vertical Z)",
        )
    missing = res.markers_used < len(res.markers)
    # a coordinate at its bound, or that no marker moves, in every frame is the model's or the marker set's matter:
    # said once (summary.json, a warning), not as a flag on every frame
    always_bound: NDArray[np.bool_] = np.asarray(res.at_bound.all(axis=0) & (len(res.q) > 0))
    never_moved: NDArray[np.bool_] = np.asarray(res.undetermined.all(axis=0) & (len(res.q) > 0))
    bound = res.at_bound[:, ~always_bound].any(axis=1)
    undetermined = res.undetermined[:, ~never_moved].any(axis=1)
    flagged = ~res.converged | missing | bound | undetermined
    per_marker = _marker_rms_mm(m, tr, res, idx)
    summary = {
        "model": str(model),
        "model_name": m.name,
        "setup": None if setup is None else str(setup),
        "trial": str(trial),
        "objective": (
            "OpenSim's IK: 1/2 sum w_i |x_i - x^_i|^2 / sum w_i over the markers each frame sees, plus "
            "1/2 sum W_j (q_j - q^_j)^2 over the coordinate tasks; locked, clamped and coupled coordinates as OpenSim "
            "holds them; solved to its optimum"
        ),
        "frames": int(len(res.q)),
        "time_range_s": [float(res.time_s[0]), float(res.time_s[-1])] if len(res.time_s) else None,
        "rate_hz": tr.rate_hz,
        "coordinates": len(m.coordinates),
        "markers_used": res.markers,
        "markers_lacking_in_trial": named_lacking,
        "model_markers_not_in_trial": [n for n in lacking if n not in named_lacking],
        "coordinate_tasks": {k: [w, v] for k, (w, v) in tasks.coordinates.items()},
        "weighting": weighting,
        "marker_weights": {n: tasks.marker_weights.get(n, DEFAULT_MARKER_WEIGHT) for n in res.markers},
        "frames_converged": int(res.converged.sum()),
        "frames_not_converged": int((~res.converged).sum()),
        "frames_marker_missing": int(missing.sum()),
        "frames_at_bound": int(bound.sum()),
        "coordinates_at_bound_throughout": [n for k, n in enumerate(m.coordinate_names) if always_bound[k]],
        "coordinates_no_marker_moves": [n for k, n in enumerate(m.coordinate_names) if never_moved[k]],
        "frames_undetermined": int(undetermined.sum()),
        "frames_undetermined_per_coordinate": {
            n: int(res.undetermined[:, k].sum())
            for k, n in enumerate(m.coordinate_names)
            if res.undetermined[:, k].any()
        },
        "frames_at_bound_per_coordinate": {
            n: int(res.at_bound[:, k].sum())
            for k, n in enumerate(m.coordinate_names)
            if res.at_bound[:, k].any() and not always_bound[k]
        },
        "frames_flagged": int(flagged.sum()),
        "iterations_max": int(res.iterations.max(initial=0)),
        "marker_rms_mm_mean": _finite_or_none(1e3 * np.nanmean(res.marker_rms_m)),
        "marker_max_mm": _finite_or_none(1e3 * np.nanmax(res.marker_max_m)),
        "marker_rms_mm": per_marker,
        "model_up_from_lab_deg_median": float(np.median(tilt)),
    }
    return OsimRun(model=m, setup=su, trial=tr, result=res, flagged=flagged, summary=summary)


def _finite_or_none(v: float | np.floating) -> float | None:
    return float(v) if math.isfinite(v) else None


def _marker_rms_mm(m: OsimModel, tr: MarkerTrial, res: IKResult, idx: NDArray[np.intp] | None) -> dict:
    x = marker_positions(m, res.q)
    obs = tr.select(res.markers) if idx is None else tr.select(res.markers)[idx]
    d = np.linalg.norm(x[:, [m.marker_names.index(n) for n in res.markers]] - obs, axis=2)
    out = {}
    for k, n in enumerate(res.markers):
        seen = np.isfinite(d[:, k])
        out[n] = float(1e3 * np.sqrt(np.mean(d[seen, k] ** 2))) if seen.any() else None
    return out


def ik_columns(model: OsimModel, q: NDArray[np.float64]) -> dict[str, NDArray[np.float64]]:
    """The coordinates (N, n) as OpenSim's IK tool writes them: rotational ones in degrees, the others (translational,
    coupled) in the model's units."""
    return {
        c.name: np.degrees(q[:, k]) if c.motion == "rotational" else q[:, k] for k, c in enumerate(model.coordinates)
    }


def write_osim(run: OsimRun, stage: Path) -> None:
    """Write :data:`OSIM_OUTPUTS` of ``run`` into ``stage``."""
    m, res = run.model, run.result
    cols = ik_columns(m, res.q)
    cols[FLAG_COLUMN] = run.flagged.astype(np.float64)
    write_mot(stage / "ik.mot", res.time_s, cols, name="Coordinates")
    first = int(np.searchsorted(run.trial.time_s, res.time_s[0])) if len(res.time_s) else 0
    write_csv(
        stage / "marker_errors.csv",
        {
            "frame": np.arange(first, first + len(res.q)),
            "time_s": res.time_s,
            "markers_used": res.markers_used,
            "marker_rms_m": res.marker_rms_m,
            "marker_max_m": res.marker_max_m,
            "objective": res.cost,
            "converged": res.converged,
            "at_bound": np.asarray(res.at_bound.any(axis=1)),
            "flagged": run.flagged,
        },
    )
    atomic_write_text(stage / "summary.json", json.dumps(run.summary, indent=2, allow_nan=False) + "\n")


def osim_files(
    *,
    model: Path,
    trial: Path,
    out: Path | str,
    setup: Path | None = None,
    vertical: str | None = None,
    weighting: str = "setup",
    family: tuple[str, ...] = OSIM_OUTPUTS,
) -> OsimRun:
    """Check the files, solve (:func:`run_osim`), write :data:`OSIM_OUTPUTS` into ``out`` as one set (removing an
    earlier run's files of ``family`` that it does not write), and say what is to be doubted."""
    model = check_input_file(Path(model), "OpenSim model", MAX_TEXT_BYTES * 4)
    trial = check_input_file(Path(trial), "movement trial", MAX_TRIAL_BYTES)
    setup = None if setup is None else check_input_file(Path(setup), "IK setup", MAX_TEXT_BYTES)
    outputs = OutputSet(out, OSIM_OUTPUTS, family=family)
    outputs.check([model, trial, setup])
    run = run_osim(model=model, trial=trial, setup=setup, vertical=vertical, weighting=weighting)
    with outputs as stage:
        write_osim(run, stage)
        outputs.commit()
    s, n = run.summary, run.summary["frames"]
    if s["frames_not_converged"]:
        log.warning("warning: IK did not converge in %d of %d frames (flagged in ik.mot)", s["frames_not_converged"], n)
    if s["frames_at_bound"]:
        log.warning(
            "warning: a clamped coordinate is held at its bound in %d of %d frames (%s; flagged in ik.mot)",
            s["frames_at_bound"],
            n,
            ", ".join(s["frames_at_bound_per_coordinate"]),
        )
    if s["coordinates_no_marker_moves"]:
        log.warning(
            "warning: no marker of the trial moves %s: empty in ik.mot throughout",
            ", ".join(s["coordinates_no_marker_moves"]),
        )
    if s["coordinates_at_bound_throughout"]:
        log.warning(
            "warning: %s held at a bound of its range in every frame (the model's clamped range)",
            ", ".join(s["coordinates_at_bound_throughout"]),
        )
    if s["frames_undetermined"]:
        log.warning(
            "warning: in %d of %d frames no marker moves a coordinate (%s): empty in ik.mot, flagged",
            s["frames_undetermined"],
            n,
            ", ".join(s["frames_undetermined_per_coordinate"]),
        )
    if s["frames_marker_missing"]:
        log.warning(
            "warning: %d of %d frames lack a marker the IK uses (flagged in ik.mot)", s["frames_marker_missing"], n
        )
    log.info(
        "wrote %s into %s: OpenSim IK on %s, %d frames, marker RMS %.1f mm",
        ", ".join(OSIM_OUTPUTS),
        outputs.out,
        run.model.name,
        n,
        s["marker_rms_mm_mean"] or float("nan"),
    )
    return run
