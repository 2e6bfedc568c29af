"""Real trials in, results out: what ``bonepose reconstruct`` and the workflow's real-data stage run.

:func:`reconstruct_files` checks the inputs and the output folder, starts the
report's and the recording's side jobs, runs the trial in memory
(:func:`bonepose.lab.run.run_trial`), writes its outputs
(:mod:`bonepose.lab.write`) and commits them as one set.
:func:`calibrate_files` calibrates a subject once, for later trials.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import TYPE_CHECKING

from bonepose._shared.extras import require_extra
from bonepose.exceptions import InputError
from bonepose.io.inputs import MAX_TEXT_BYTES, MAX_TRIAL_BYTES, check_input_file, read_trial
from bonepose.io.outset import OutputSet
from bonepose.io.shipped import resolve_map
from bonepose.lab.limits import MAX_CHUNK_FRAMES, MAX_FILL_FRAMES, MAX_ITER_LIMIT
from bonepose.lab.options import (
    CalibrationOptions,
    OutputOptions,
    TrialInputs,
    TrialOptions,
)
from bonepose.lab.sidejob import SideJob
from bonepose.model import Model, sides_of

__all__ = [
    "reconstruct_files",
    "calibrate_files",
    "output_names",
    "CALIBRATION_OUTPUTS",
    "OUTPUTS",
    "ALL_OUTPUTS",
    "GAIT_OUTPUTS",
    "MAX_FILL_FRAMES",
    "MAX_ITER_LIMIT",
    "MAX_CHUNK_FRAMES",
]

if TYPE_CHECKING:  # imported by the run itself after the side jobs fork (reconstruct_files)
    from bonepose.cgm1.pipeline import Cgm1Run
    from bonepose.lab.run import TrialRun

log = logging.getLogger(__name__)

#: The gait outputs (:mod:`bonepose.gait.trial`), among :data:`OUTPUTS`.
GAIT_OUTPUTS = ("events.csv", "cycles.csv", "cycles_mean.csv", "spatiotemporal.csv", "kinematics.png", "kinematics.svg")
OUTPUTS = (
    "poses.parquet",
    "angles.csv",
    "angles.mot",
    "recording.rrd",
    "summary.json",
    "model.json",
    "markers_quality.csv",
    *GAIT_OUTPUTS,
)
#: What :func:`calibrate_files` writes.
CALIBRATION_OUTPUTS = ("model.json", "calibration.json")
#: Every file a bonepose run writes into its output folder (a trial's, with either model, or a calibration): a run
#: removes an earlier run's that it does not write itself, so that a folder never mixes two runs.
ALL_OUTPUTS = (*OUTPUTS, "markers.parquet", *CALIBRATION_OUTPUTS, "angles.c3d")


def output_names(outputs: OutputOptions) -> tuple[str, ...]:
    """The files :func:`reconstruct_files` writes with ``outputs``: :data:`OUTPUTS`, less the report's without
    ``report`` and the recording without ``record``, plus ``markers.parquet`` with ``keep_markers``."""
    names = tuple(
        f
        for f in OUTPUTS
        if (outputs.report or not f.startswith("kinematics.")) and (outputs.record or f != "recording.rrd")
    )
    return names + (("markers.parquet",) if outputs.keep_markers else ())


def calibrate_files(
    *,
    static: Path | str,
    markers: Path | str,
    out: Path | str,
    side: str = "both",
    vsk: Path | None = None,
    vertical: str | None = None,
    functional: Path | None = None,
    calibration: CalibrationOptions = CalibrationOptions(),
) -> Model:
    """Calibrate a subject once, for :func:`reconstruct_files`' ``calibrated``: write :data:`CALIBRATION_OUTPUTS`
    into ``out`` as one set.

    ``model.json`` is the model (:meth:`bonepose.model.Model.save`);
    ``calibration.json`` says what it was made from (the static, the map, the
    functional trial) and its joint centres, static-trial check and warnings.
    A functional hip centre, knee or ankle axis needs ``functional`` here,
    there being no movement trial to take it from. Bad input is an
    InputError and leaves ``out`` as it was.
    """
    # the run's modules load with the first call, as reconstruct_files' do after its fork
    from bonepose._shared.atomic import atomic_write_text
    from bonepose.lab.run import calibrate_static, joint_centres, json_safe, marker_map

    TrialOptions(side=side, vertical=vertical, calibration=calibration)  # checks side and vertical
    if calibration.functional_wanted and functional is None:
        raise InputError(
            None,
            "--functional",
            "a functional hip centre, knee or ankle axis is fitted to a functional trial; give one",
        )
    if functional is not None and not calibration.functional_wanted:
        raise InputError(
            None,
            "--functional",
            "a functional trial is used only with --hip-centre functional, --knee-axis sara or --ankle-axis sara",
        )
    static = check_input_file(static, "static trial", MAX_TRIAL_BYTES)
    markers = check_input_file(resolve_map(markers, "marker map"), "marker map", MAX_TEXT_BYTES)
    vsk = check_input_file(vsk, ".vsk", MAX_TEXT_BYTES) if vsk else None
    functional = check_input_file(functional, "functional trial", MAX_TRIAL_BYTES) if functional else None
    outputs = OutputSet(out, CALIBRATION_OUTPUTS, family=ALL_OUTPUTS)
    outputs.check([static, markers, vsk, functional])
    mmap = marker_map(markers, vsk, static)
    moving = read_trial(functional, vertical=vertical) if functional else None
    model, warnings = calibrate_static(read_trial(static, vertical=vertical), mmap, sides_of(side), moving, calibration)
    info = {
        "static": str(static),
        "marker_map": mmap.name,
        "functional": str(functional) if functional else None,
        "segments": list(model.names),
        "markers": len(model.marker_labels),
        "joint_centres": joint_centres(model, warnings),
        "static_check": model.meta.get("static_check", {}),
    }
    with outputs as stage:
        model.save(stage / "model.json")
        atomic_write_text(stage / "calibration.json", json.dumps(json_safe(info), indent=2, allow_nan=False) + "\n")
        outputs.commit()
    log.info("calibrated %s from %s into %s", ", ".join(model.names), static, outputs.out)
    for msg in warnings:
        log.warning("warning: %s", msg)
    for sd, msg in info["static_check"].get("warnings", {}).items():
        log.warning("warning: static trial, %s: %s", sd, msg)
    return model


def reconstruct_files(
    inputs: TrialInputs,
    options: TrialOptions = TrialOptions(),
    *,
    out: Path | str,
    outputs: OutputOptions = OutputOptions(),
) -> TrialRun | Cgm1Run:
    """Calibrate on ``inputs.static`` (or take ``inputs.calibrated``), reconstruct ``inputs.trial``, write
    :func:`output_names` into ``out`` as one set; return the run (:class:`~bonepose.lab.run.TrialRun`).

    With ``options.model == "cgm1"`` the trial goes through CGM1 (:func:`bonepose.cgm1.pipeline.cgm1_files`:
    its outputs, and a :class:`~bonepose.cgm1.pipeline.Cgm1Run`).

    A ``calibrated`` model (as :func:`calibrate_files` wrote it) holds its
    calibration: the calibration options, ``vsk`` and ``functional`` may not be
    given with it, and ``options.side`` is the model's sides when None.

    Every input is checked before any work, and ``out`` before anything is
    written (:class:`bonepose.io.outset.OutputSet`): a bad input is an
    :class:`~bonepose.exceptions.InputError` and leaves ``out`` as it was.
    The run is :func:`bonepose.lab.run.run_trial` (frames the markers do not
    determine NaN and flagged, the method's policy on outlying markers, the
    gait outputs); the hip centres follow ``options.calibration.hip``
    (Harrington's by default, :mod:`bonepose.calibration.hip_centre`), and a
    functional centre or axis is fitted to ``inputs.functional`` (the movement
    trial when None). ``inputs.mot_map`` names the ``.mot``'s columns
    (:mod:`bonepose.io.mot`; OpenSim's Gait2354 by default).

    Without ``outputs.report`` the kinematics figure is not drawn
    (``kinematics.png`` and ``.svg`` are not written), without
    ``outputs.record`` ``recording.rrd`` is not written
    (:func:`bonepose.lab.write.record_files` can write it later from
    ``markers.parquet``, which ``outputs.keep_markers`` writes). With
    ``outputs.side_jobs`` (as the command line runs it) the figure and the
    recording are written by child processes forked at the start
    (:mod:`bonepose.lab.sidejob`): the same bytes, in less time on more than
    one core. Leave it off in a process that runs threads of its own.

    Examples
    --------
    ``tmp`` below is a scratch folder:

    >>> s01 = "resources/opensim_subject01/"
    >>> inputs = TrialInputs(trial=s01 + "subject01_walk1.trc", markers="opensim_gait2354", static=s01 + "subject01_static.trc")
    >>> run = reconstruct_files(inputs, out=tmp + "out", outputs=OutputOptions(report=False, record=False))
    >>> run.summary["frames"], run.summary["frames_converged"]
    (151, 151)
    >>> sorted(p.name for p in Path(tmp, "out").iterdir())[:4]
    ['angles.csv', 'angles.mot', 'cycles.csv', 'cycles_mean.csv']
    """
    inputs.check_against(options, outputs)
    if options.model == "cgm1":
        return _cgm1(inputs, options, out)
    # forked before the solver's imports: each child imports its writer's libraries while this process solves
    if outputs.report:
        require_extra("matplotlib", "the kinematics report (kinematics.png/.svg; --no-report leaves it out)")
    if outputs.record:
        require_extra("rerun", "the recording (recording.rrd; --no-recording leaves it out)")
    fork = outputs.side_jobs
    figure = SideJob("kinematics figure", ("bonepose.viz.kinematics",), fork=fork) if outputs.report else None
    recording = SideJob("recording", ("bonepose.viz.recording", "rerun"), fork=fork) if outputs.record else None
    try:
        return _reconstruct(inputs, options, out, outputs, figure, recording)
    finally:
        for job in (figure, recording):
            if job is not None:
                job.cancel()


def _cgm1(inputs: TrialInputs, options: TrialOptions, out: Path | str) -> Cgm1Run:
    from bonepose.cgm1.pipeline import cgm1_files  # CGM1's modules (and ezc3d's writer), for its runs only

    assert inputs.static is not None  # TrialInputs: a static, or a calibrated model, which CGM1 refuses
    return cgm1_files(
        static=inputs.static,
        trial=inputs.trial,
        markers=inputs.markers,
        vsk=inputs.vsk,
        out=out,
        method=options.method,
        vertical=options.vertical,
        max_iter=options.max_iter,
        foot_flat=options.foot_flat,
        family=ALL_OUTPUTS,
    )


def _reconstruct(
    inputs: TrialInputs,
    options: TrialOptions,
    out: Path | str,
    outputs: OutputOptions,
    figure: SideJob | None,
    recording: SideJob | None,
) -> TrialRun:
    # the writers' modules (pyarrow's among them) are imported after the side jobs fork, so that they start at once
    from bonepose.gait.trial import read_normative
    from bonepose.io.mot import GAIT2354, load_mot_map
    from bonepose.lab.run import run_trial
    from bonepose.lab.write import submit_side_jobs, warn, write_trial

    inputs = inputs.checked()
    files = OutputSet(out, output_names(outputs), family=ALL_OUTPUTS)
    files.check(inputs.paths())
    columns = load_mot_map(inputs.mot_map) if inputs.mot_map else GAIT2354
    band = read_normative(inputs.normative) if inputs.normative else None
    run = run_trial(inputs, options)
    with files as stage:
        try:
            submit_side_jobs(run, stage, figure, recording, band)
            write_trial(run, stage, columns, keep_markers=outputs.keep_markers)
            for job in (figure, recording):
                if job is not None:
                    job.wait()
            files.commit()
        except BaseException:  # a signal or an error: the side jobs stop writing before the staging folder goes
            for job in (figure, recording):
                if job is not None:
                    job.cancel()
            raise
    log.info(
        "wrote %s into %s: %d/%d frames converged",
        ", ".join(files.names),
        files.out,
        run.summary["frames_converged"],
        run.summary["frames"],
    )
    warn(run.summary, options.max_iter)
    return run
