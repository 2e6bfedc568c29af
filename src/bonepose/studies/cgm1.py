"""Does GOM on CGM1 beat Plug-in Gait's own frame-by-frame solution? A simulation on the Vicon sample's CGM1 model.

- **The model** is the Vicon sample's CGM1 calibration as a bonepose model
  (:func:`bonepose.cgm1.gom.cgm1_model`): the pelvis, and per side a thigh
  with THI and KNE and a shank with TIB and ANK, on ball joints at Davis's
  HJC and the chord-function KJC.
- **The truth** is GOM on that model over the sample's movement trial, one
  right cycle (heel strike to heel strike) low-passed and resampled as the
  paper's truth is (:func:`bonepose.experiment.truth.smoothed_cycle`).
- **The artefact** is the paper's sinusoid, or ``joint_driven``, with the
  paper's limits per segment (1 cm pelvis and shank, 3 cm thigh), drawn per
  trial as in the paper's experiment (:func:`bonepose.experiment.simulation.simulate_trial`).
- **The methods**: ``pig``, CGM1 frame by frame as Plug-in Gait computes it
  (:func:`bonepose.cgm1.model.cgm1_segments`), and ``gom``, GOM on the same model
  started from it (:func:`bonepose.cgm1.gom.reconstruct_cgm1_gom`).
- **The measures**, per trial: the RMS error over frames of each Plug-in
  Gait output's three components (pelvis, hip and knee; the feet are not in
  the model), and the mean distance of each joint centre from the truth's
  (cm). Neither method dislocates a joint: Plug-in Gait builds each segment
  from the centre above, and GOM's joints are in its model.

:func:`summary_table` gives the means over trials with 95% bootstrap
intervals; :func:`tests_table` the Wilcoxon signed-rank test of GOM against
Plug-in Gait per measure, Holm-corrected over each artefact model's tests.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from bonepose.cgm1.gom import cgm1_model, reconstruct_cgm1_gom, segments_from_poses
from bonepose.cgm1.model import (
    SIDES,
    CGM1Calibration,
    CGM1Segments,
    Subject,
    calibrate_cgm1,
    cgm1_angles,
    cgm1_segments,
    progression_frame,
)
from bonepose.exceptions import InputError
from bonepose.experiment.settings import SimulationSettings, TruthSettings
from bonepose.experiment.simulation import simulate_trials
from bonepose.experiment.stats import paired_tests, summary_cell
from bonepose.experiment.truth import Truth, smoothed_cycle
from bonepose.io.inputs import read_trial
from bonepose.io.markermap import load_markermap
from bonepose.io.trial import MarkerTrial
from bonepose.methods.gom import GomOptions
from bonepose.model import SIDE_SUFFIX, Model

Array = NDArray[np.float64]

__all__ = [
    "STUDY_METHODS",
    "STUDY_LABELS",
    "OUTPUTS",
    "RECORD_COLUMNS",
    "StudySubject",
    "study_subject",
    "study_records",
    "summary_table",
    "tests_table",
]

#: The methods, in table order: Plug-in Gait's per-segment CGM1, and GOM on CGM1.
STUDY_METHODS = ("pig", "gom")
STUDY_LABELS = {"pig": "CGM1 per segment (Plug-in Gait)", "gom": "GOM on CGM1"}
#: The Plug-in Gait outputs scored (the model has no feet).
OUTPUTS = ("PelvisAngles", "HipAngles", "KneeAngles")
COMPONENTS = ("sagittal", "frontal", "transverse")
RECORD_COLUMNS = ("artefact", "method", "trial", "measure", "output", "side", "component", "value")


@dataclass(frozen=True)
class StudySubject:
    """The study's subject: the CGM1 calibration, its model, and the true motion."""

    cal: CGM1Calibration
    model: Model
    truth: Truth


def study_subject(
    *, static: Path, trial: Path, markers: Path, vsk: Path, cycle: TruthSettings, gom_options: GomOptions = GomOptions()
) -> StudySubject:
    """Calibrate CGM1 on ``static`` with ``vsk``, and take the truth from GOM on ``trial`` over ``cycle`` (low-passed and resampled)."""

    st = read_trial(static)
    cal = calibrate_cgm1(st, load_markermap(markers), Subject.from_vsk(vsk))
    model = cgm1_model(st, cal)
    walk = read_trial(trial)
    rec, _ = reconstruct_cgm1_gom(model, walk, cal, gom_options, feet=False)
    if not rec.converged.all():
        raise InputError(
            walk.source,
            "markers",
            f"GOM on CGM1 did not converge in {int((~rec.converged).sum())} frames of the walking trial",
        )
    return StudySubject(cal=cal, model=model, truth=smoothed_cycle(model, model.coordinates(rec.poses), walk, cycle))


def _angles(segs: CGM1Segments, progression: Array) -> dict[str, Array]:
    a = cgm1_angles(segs, progression)
    return {p + o: a[p + o] for p in "RL" for o in OUTPUTS}


def _scores(
    est: CGM1Segments, ang: dict[str, Array], truth_segs: CGM1Segments, truth_ang: dict[str, Array]
) -> list[tuple[str, str, str, str, float]]:
    """(measure, output, side, component, value) of one reconstruction against the truth."""
    rows = []
    for k, a in ang.items():
        side = "right" if k[0] == "R" else "left"
        rms = np.sqrt(np.mean((a - truth_ang[k]) ** 2, axis=0))
        rows += [("angle_rms_deg", k[1:], side, c, float(v)) for c, v in zip(COMPONENTS, rms, strict=True)]
    for side in SIDES:
        sfx = SIDE_SUFFIX[side]
        for c in ("HJC", "KJC", "AJC"):
            d = np.linalg.norm(est.centres[c + sfx] - truth_segs.centres[c + sfx], axis=1)
            rows.append(("joint_centre_error_cm", c, side, "distance", float(100.0 * d.mean())))
    return rows


def study_records(
    model: Model, cal: CGM1Calibration, truth: Truth, sim: SimulationSettings, gom_options: GomOptions = GomOptions()
) -> dict[str, list]:
    """Both methods on every trial of ``sim``: the long records (:data:`RECORD_COLUMNS`)."""
    truth_segs = segments_from_poses(model, truth.poses, cal)
    progression = progression_frame(truth_segs)
    truth_ang = _angles(truth_segs, progression)
    rate = 1.0 / float(truth.time_s[1] - truth.time_s[0])
    out: dict[str, list] = {c: [] for c in RECORD_COLUMNS}
    for t in simulate_trials(model, truth, sim):
        trial = MarkerTrial(
            tuple(model.marker_labels), t.markers, rate, truth.time_s, f"simulated trial {t.index + 1}", {}
        )
        pig = cgm1_segments(trial, cal, feet=False)
        _, g = reconstruct_cgm1_gom(model, trial, cal, gom_options, feet=False)
        for method, segs in (("pig", pig), ("gom", g)):
            for measure, output, side, comp, value in _scores(segs, _angles(segs, progression), truth_segs, truth_ang):
                for c, v in zip(
                    RECORD_COLUMNS,
                    (sim.artefact.model, method, t.index, measure, output, side, comp, value),
                    strict=True,
                ):
                    out[c].append(v)
    return out


def _groups(records: dict[str, list]) -> dict[str, dict[str, dict[tuple, list[float]]]]:
    by: dict[str, dict[str, dict[tuple, list[float]]]] = defaultdict(lambda: defaultdict(lambda: defaultdict(list)))
    for art, method, _k, measure, output, side, comp, value in zip(*(records[c] for c in RECORD_COLUMNS), strict=True):
        by[art][method][(measure, output, side, comp)].append(float(value))
    return by


def summary_table(records: dict[str, list], ci_seed: int) -> dict[str, list]:
    """Per artefact model, method and measure: the mean over trials, its 95% percentile-bootstrap interval and the SD."""

    rng = np.random.default_rng(ci_seed)
    cols: dict[str, list] = {
        c: []
        for c in (
            "artefact",
            "method",
            "measure",
            "output",
            "side",
            "component",
            "mean",
            "ci95_low",
            "ci95_high",
            "sd",
            "n_trials",
        )
    }
    idx: dict[int, NDArray] = {}
    for art, methods in _groups(records).items():
        for method in STUDY_METHODS:
            for key, vals in methods[method].items():
                row = (art, method, *key, *summary_cell(vals, rng, idx))
                for c, x in zip(cols, row, strict=True):
                    cols[c].append(x)
    return cols


def tests_table(records: dict[str, list]) -> dict[str, list]:
    """Per artefact model, GOM against Plug-in Gait trial by trial (Wilcoxon signed-rank), Holm-corrected over the model's tests.

    ``method_better_trials`` counts the trials where GOM's error is the smaller.
    """

    cols: dict[str, list] = defaultdict(list)
    for art, methods in _groups(records).items():
        t = paired_tests({m: {k: np.asarray(v) for k, v in methods[m].items()} for m in STUDY_METHODS}, reference="pig")
        cols["artefact"] += [art] * len(t["method"])
        for c, v in t.items():
            cols[c] += v
    return {("output" if k == "joint" else k): v for k, v in cols.items()}
