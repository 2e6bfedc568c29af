"""The hip-centre rules on real trials: each rule's reconstruction against a reference's kinematics.

For a trial with a reference (OpenSim IK on subject01, Plug-in Gait on the
Vicon sample), GOM runs with each regression (Bell, Harrington, Hara), with
SCoRE's functional centres (Harrington's where the trial does not determine
them), with the reference's own centres (taken from its pelvis, then again
from each run's own, until they move by less than 0.1 mm), and self-calibrated
from Harrington's (``gom_sc``); on subject01 also with SARA's knee axes. Each
run is one row per side of :data:`~bonepose.studies.realdata.HIP_RULE_COLUMNS`
(:func:`~bonepose.studies.realdata.hip_rule_rows`). The runs are in memory
(:func:`bonepose.lab.run.run_trial`): nothing is written.
"""

from __future__ import annotations

import logging
import tempfile
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from bonepose.calibration.hip_centre import HipCentre
from bonepose.io.mot import write_mot
from bonepose.io.tables import write_csv
from bonepose.lab.options import CalibrationOptions, TrialInputs, TrialOptions
from bonepose.lab.run import TrialRun, run_trial
from bonepose.osim.kinematics import forward
from bonepose.osim.model import OsimModel
from bonepose.osim.pipeline import OsimRun, ik_columns, run_osim
from bonepose.studies.realdata import (
    hip_rule_rows,
    opensim_comparison,
    opensim_hip_centres,
    pig_comparison,
    pig_hip_centres,
)

__all__ = [
    "opensim_hip_rules",
    "osim_hip_rules",
    "osim_reference_files",
    "knee_flexion_sign",
    "pig_hip_rules",
    "given_until_still",
    "REGRESSION_RULES",
]

log = logging.getLogger(__name__)

#: The rules every trial is run with, before the reference's own centres and gom_sc.
REGRESSION_RULES = ("bell", "harrington", "hara", "functional")
#: How far (m) the reference's centres may still move between two runs when they are taken as settled.
SETTLED_M = 1e-4
#: The most runs taken to settle them.
MAX_ROUNDS = 10

Centres = dict[str, tuple[float, float, float]]


def given_until_still(
    first: TrialRun, centres_of: Callable[[TrialRun], Centres], run_given: Callable[[Centres], TrialRun]
) -> tuple[TrialRun, int]:
    """A reference's own hip centres in the pelvis frame of the run that uses them: taken from ``first``'s pelvis,
    then again from each run's own, until they move by less than :data:`SETTLED_M`; the last run and the runs."""
    r, moved, rounds, previous = first, float("inf"), 0, None
    while moved > SETTLED_M and rounds < MAX_ROUNDS:
        centres = centres_of(r)
        if previous is not None:
            moved = max(float(np.max(np.abs(np.subtract(centres[s], previous[s])))) for s in centres)
        previous, rounds = centres, rounds + 1
        r = run_given(centres)
    return r, rounds


def _shifts(summary: dict) -> str:
    """gom_sc's estimated moves of the hip centres (mm, pelvis frame), for the table's note."""
    shift = summary["joint_centres"]["self_calibration"]["shift_mm"]
    return "gom_sc moved the centres by " + ", ".join(f"{k} {v:+.1f}" for k, v in shift.items()) + " mm"


def _functional_note(r: TrialRun) -> str:
    return "; ".join(r.summary["joint_centres"]["warnings"]) or "SCoRE from the movement trial"


def _rules(
    reference: str,
    inputs: TrialInputs,
    options: TrialOptions,
    compare: Callable[[TrialRun], dict[str, list]],
    own_centres: Callable[[TrialRun], Centres],
    own: tuple[str, str],
    knees: tuple[str, ...],
) -> list[dict]:
    """Every rule's rows against ``reference`` (``own``: the source of its own centres and the note's words)."""
    inputs = inputs.checked()
    rows: list[dict] = []

    def gom(hip: HipCentre, knee: str = "epicondyles", method: str = "gom") -> TrialRun:
        fallback = "harrington" if hip.method == "functional" else None
        calibration = CalibrationOptions(hip=hip, knee=knee, functional_fallback=fallback)
        return run_trial(inputs, replace(options, method=method, side="both", calibration=calibration))

    def add(rule: str, r: TrialRun, note: str) -> None:
        rows.extend(hip_rule_rows(reference, rule, r.model, compare(r), note))
        log.info("%s with %s hip centres", Path(inputs.trial).name, rule)

    for knee in knees:
        tag, sara = ("", "") if knee == "epicondyles" else ("+sara", "SARA knee axes from the walk")
        harrington = None
        for rule in REGRESSION_RULES if not tag else ("harrington",):
            r = gom(HipCentre(rule), knee)
            add(rule + tag, r, _functional_note(r) if rule == "functional" else sara)
            harrington = r if rule == "harrington" else harrington
        assert harrington is not None

        def given(centres: Centres, knee: str = knee) -> TrialRun:
            return gom(HipCentre("given", centres, source=own[0]), knee)

        r, rounds = given_until_still(harrington, own_centres, given)
        add("given" + tag, r, f"{own[1]}, self-consistent after {rounds} runs" + (f"; {sara}" if tag else ""))
    # the self-calibrated GOM, started from Harrington's centres with their prior
    r = gom(HipCentre("harrington"), method="gom_sc")
    add("harrington+gom_sc", r, _shifts(r.summary))
    return rows


def opensim_hip_rules(
    *,
    static: Path | str,
    trial: Path | str,
    markers: Path | str,
    ik: Path | str,
    body: Path | str,
    options: TrialOptions = TrialOptions(),
) -> list[dict]:
    """subject01's rows: each rule against OpenSim IK (``ik``, its ``.mot``) and its scaled model's hip centres
    (``body``, the body kinematics' positions), with the anatomical and SARA's knee axes."""

    def compare(r: TrialRun) -> dict[str, list]:
        return opensim_comparison(r.model, r.reconstruction.poses, r.time_s, ik, body)[0]

    return _rules(
        "opensim_ik",
        TrialInputs(static=Path(static), trial=Path(trial), markers=markers),
        options,
        compare,
        lambda r: opensim_hip_centres(r.model, r.reconstruction.poses, r.time_s, body),
        ("OpenSim 4.6 scaled model", "OpenSim's scaled-model hip centres"),
        ("epicondyles", "sara"),
    )


def pig_hip_rules(
    *,
    static: Path | str,
    trial: Path | str,
    markers: Path | str,
    vsk: Path | str,
    options: TrialOptions = TrialOptions(),
) -> list[dict]:
    """The Vicon sample's rows: each rule against the Plug-in Gait output stored in ``trial`` and its own hip
    centres (RFEP, LFEP)."""

    def compare(r: TrialRun) -> dict[str, list]:
        return pig_comparison(r.model, r.reconstruction.poses, r.time_s, trial)[0]

    return _rules(
        "plugin_gait",
        TrialInputs(static=Path(static), trial=Path(trial), markers=markers, vsk=Path(vsk)),
        options,
        compare,
        lambda r: pig_hip_centres(r.reconstruction.poses, trial),
        ("Plug-in Gait (RFEP, LFEP)", "Plug-in Gait's own hip centres (RFEP, LFEP)"),
        ("epicondyles",),
    )


def knee_flexion_sign(model: OsimModel) -> float:
    """The sign of knee flexion in an OpenSim model's ``knee_angle_r``: its range lies mostly on flexion's side (up to
    120° on Rajagopal's walker knee; down to -120° on Gait2354/2392's)."""
    c = model.coordinates[model.coordinate_names.index("knee_angle_r")]
    return 1.0 if abs(c.range[1]) >= abs(c.range[0]) else -1.0


def osim_reference_files(run: OsimRun, folder: Path) -> tuple[Path, Path]:
    """An OpenSim-model run's IK as the files the comparisons read: ``ik.mot`` (degrees for rotations) and the body
    poses' CSV (``time``, ``femur_r_px`` ... the femurs' and tibias' origins in ground, m)."""
    mot = folder / "ik.mot"
    write_mot(mot, run.result.time_s, ik_columns(run.model, run.result.q), name="Coordinates")
    poses = forward(run.model, np.nan_to_num(run.result.q))
    cols: dict[str, NDArray] = {"time": run.result.time_s}
    for body in ("femur_r", "femur_l", "tibia_r", "tibia_l"):
        for k, axis in enumerate("xyz"):
            cols[f"{body}_p{axis}"] = poses.p[body][:, k]
    csv = folder / "body_poses.csv"
    write_csv(csv, cols)
    return mot, csv


def osim_hip_rules(
    *,
    static: Path | str,
    trial: Path | str,
    markers: Path | str,
    osim: Path | str,
    setup: Path | str | None = None,
    options: TrialOptions = TrialOptions(),
) -> list[dict]:
    """A subject's rows on its own OpenSim model: each hip-centre rule of bonepose's model against OpenSim's IK on the
    scaled model (solved by :mod:`bonepose.osim`, with ``setup``'s tasks and time range) and the model's hip
    centres, with the anatomical knee axes and SARA's."""
    run = run_osim(model=Path(osim), trial=Path(trial), setup=None if setup is None else Path(setup))
    sign = knee_flexion_sign(run.model)
    with tempfile.TemporaryDirectory() as tmp:
        mot, csv = osim_reference_files(run, Path(tmp))

        def compare(r: TrialRun) -> dict[str, list]:
            return opensim_comparison(r.model, r.reconstruction.poses, r.time_s, mot, csv, sign)[0]

        return _rules(
            f"osim_ik:{run.model.name}",
            TrialInputs(static=Path(static), trial=Path(trial), markers=markers),
            options,
            compare,
            lambda r: opensim_hip_centres(r.model, r.reconstruction.poses, r.time_s, csv),
            ("the subject's scaled OpenSim model", "the scaled model's hip centres"),
            ("epicondyles", "sara"),
        )
