"""One lab trial, in memory: read, preprocess, calibrate, reconstruct, the gait outputs and the summary.

:func:`run_trial` is what ``bonepose reconstruct``, the library
(:func:`bonepose.lab.pipeline.reconstruct_files`), the cohort's jobs and the
workflow's real-data stages run; it writes nothing. The writers are
:mod:`bonepose.lab.write`.

Frames whose segments the present markers do not determine are NaN and
flagged; the method's policy on outlying marker samples
(:attr:`bonepose.methods.registry.MethodSpec.outliers`: GOM drops them and
solves again) is the one it has when run by name; every count is in the
summary.
"""

from __future__ import annotations

import logging
import math
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from bonepose.calibration.hip_centre import HipCentre
from bonepose.calibration.static import calibrate
from bonepose.exceptions import InputError
from bonepose.gait.trial import GaitResult, gait_markers, gait_outputs
from bonepose.io.c3d import read_c3d_metadata
from bonepose.io.inputs import read_trial
from bonepose.io.markermap import MarkerMap, load_markermap
from bonepose.io.trial import MarkerTrial
from bonepose.io.vsk import joint_widths, widths_of
from bonepose.lab.calibrate import calibrate_functional
from bonepose.lab.options import CalibrationOptions, TrialInputs, TrialOptions
from bonepose.methods.base import Reconstruction
from bonepose.methods.checks import check_clusters, check_determined, undetermined_segments
from bonepose.methods.gom import reconstruct_chunked
from bonepose.methods.quality import deformed, drop_outliers, implausible, residuals
from bonepose.methods.registry import spec
from bonepose.methods.run import reconstruct_trials
from bonepose.methods.selfcal import CentrePrior, self_calibrate
from bonepose.model import Model, sides_of
from bonepose.signal import FILTER_ORDER, check_filter, fill_gaps, lowpass_markers, min_run_frames
from bonepose.so3 import finite_points

__all__ = [
    "TrialRun",
    "run_trial",
    "solve",
    "quality",
    "calibrate_static",
    "marker_map",
    "load_model",
    "model_sides",
    "joint_centres",
    "json_safe",
]

log = logging.getLogger(__name__)


@dataclass
class TrialRun:
    """What :func:`run_trial` calibrated, reconstructed and summarised.

    ``markers`` (N, M, 3) m are the model's markers as reconstructed from (after any gap-filling and low-pass),
    ``outliers`` and ``filled`` (N, M) their samples dropped as outliers and filled; ``flags`` the per-frame
    flags of ``poses.parquet``; ``gait`` the gait outputs (:func:`bonepose.gait.trial.gait_outputs`).
    """

    model: Model
    reconstruction: Reconstruction
    time_s: NDArray[np.float64]
    summary: dict
    #: the gait events of every source (:class:`bonepose.gait.events.GaitEvent`), as written to events.csv
    events: list = field(default_factory=list)
    inputs: TrialInputs | None = None
    options: TrialOptions = field(default_factory=TrialOptions)
    markers: NDArray[np.float64] = field(default_factory=lambda: np.empty((0, 0, 3)))
    outliers: NDArray[np.bool_] = field(default_factory=lambda: np.empty((0, 0), dtype=bool))
    filled: NDArray[np.bool_] = field(default_factory=lambda: np.empty((0, 0), dtype=bool))
    flags: dict[str, NDArray] = field(default_factory=dict)
    gait: GaitResult | None = None

    @property
    def flagged(self) -> NDArray[np.bool_]:
        """(N,) the frames summary.json counts in ``frames_flagged``: not posed, not converged, or with an outlier left out."""
        rec = self.reconstruction
        out = ~rec.valid | ~rec.converged
        return out | self.outliers.any(axis=1) if self.outliers.size else out


def json_safe(x: Any) -> Any:
    """``x`` with every non-finite float replaced by None (RFC 8259 has no NaN or Infinity)."""
    if isinstance(x, dict):
        return {k: json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_safe(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def load_model(path: Path) -> Model:
    """A model that :func:`bonepose.lab.pipeline.calibrate_files` wrote, or an InputError saying why not."""
    try:
        return Model.load(path)
    except (ValueError, KeyError, TypeError, IndexError, AttributeError) as e:
        raise InputError(
            path,
            "model",
            f"not a bonepose model.json ({type(e).__name__}: {str(e)[:120]}); write one with bonepose.lab.pipeline.calibrate_files",
        ) from None


def model_sides(model: Model) -> str:
    """``right``, ``left`` or ``both``: the legs ``model`` has."""
    sides = {s.side for s in model.segments if s.side in ("right", "left")}
    return "both" if sides == {"right", "left"} else sides.pop()


def joint_centres(model: Model, warnings: list[str]) -> dict:
    """The summary's ``joint_centres`` block: the rules and centres the model was calibrated with, and their warnings."""
    return {
        "hip_rule": model.meta["hip_joint_centre"],
        "hip_centres_pelvis_m": model.meta["hip_joint_centres_m"],
        "knee_axis": model.meta["knee_axis"],
        "ankle_axis": model.meta["ankle_axis"],
        **({"functional": model.meta["functional"]} if "functional" in model.meta else {}),
        **({"self_calibration": model.meta["self_calibration"]} if "self_calibration" in model.meta else {}),
        "warnings": warnings,
    }


def marker_map(markers: Path | str, vsk: Path | None, static: Path | str | None = None) -> MarkerMap:
    """The marker map ``markers`` (a checked file), with the ``.vsk``'s joint widths where one is given; without one,
    where the map gives widths instead of medial markers and the static is a C3D whose ``PROCESSING`` group holds the
    subject's knee and ankle widths (as Nexus writes them), those (the map's own are one subject's); its name then
    says so."""
    mmap = load_markermap(markers)
    if vsk:
        return mmap.with_widths(joint_widths(vsk))
    if static is None or Path(static).suffix.lower() != ".c3d" or not _uses_widths(mmap):
        return mmap
    params = read_c3d_metadata(static).groups.get("PROCESSING", {})
    names = [p + n for p in "RL" for n in ("KneeWidth", "AnkleWidth")]
    if not all(params.get(n) for n in names):
        return mmap
    widened = mmap.with_widths(widths_of(params, static))
    return replace(widened, name=f"{mmap.name}, the knee and ankle widths from the static's PROCESSING group")


def _uses_widths(mmap: MarkerMap) -> bool:
    """Whether a side's thigh or shank has a width in place of its medial marker."""
    return any(
        seg.width_m is not None and not ({"epicondyle_med", "malleolus_med"} & set(seg.landmarks))
        for side in mmap.sides.values()
        for kind, seg in side.items()
        if kind in ("thigh", "shank")
    )


def calibrate_static(
    st: MarkerTrial,
    mmap: MarkerMap,
    sides: tuple[str, ...],
    moving: MarkerTrial | None,
    options: CalibrationOptions,
) -> tuple[Model, list[str]]:
    """The model of static trial ``st``, its joint centres from ``moving`` where functional ones are wanted; and
    the centres' warnings."""

    if options.functional_wanted:
        fallback = HipCentre(options.functional_fallback) if options.functional_fallback else None
        assert moving is not None  # the functional trial, or the movement trial itself
        model, _, warnings = calibrate_functional(
            st,
            mmap,
            sides,
            moving,
            hip=options.hip,
            knee=options.knee,
            fallback=fallback,
            feet=options.feet,
            ankle=options.ankle,
        )
        return model, warnings
    model = calibrate(st, mmap, sides, feet=options.feet, hip=options.hip)
    check_determined(model, st.source)
    return model, []


def _read_movement(inputs: TrialInputs, options: TrialOptions) -> tuple[MarkerTrial, NDArray[np.bool_], int]:
    """The movement trial, gap-filled and low-passed as asked; its filled samples (N, M_trial) and how many present
    samples were in runs too short to filter."""
    tr = read_trial(inputs.trial, vertical=options.vertical)
    filled = np.zeros(tr.positions.shape[:2], dtype=bool)
    unfiltered = 0
    if options.filter_hz is not None:
        check_filter(options.filter_hz, tr.rate_hz, inputs.trial, duration_s=tr.n_frames / tr.rate_hz)
    if options.fill_gaps is not None:
        blank = int((~finite_points(tr.positions).any(axis=1)).sum())
        tr.positions, filled = fill_gaps(tr.positions, options.fill_gaps)
        log.info("filled %d marker samples in gaps of at most %d frames", int(filled.sum()), options.fill_gaps)
        if blank:
            log.warning(
                "warning: --fill-gaps: %d frames have no marker at all and are left empty (a fill would invent the pose)",
                blank,
            )
    if options.filter_hz is not None:
        tr.positions, unfiltered = lowpass_markers(tr.positions, tr.rate_hz, options.filter_hz)
        log.info(
            "low-passed the markers at %g Hz (Butterworth, order %d, forward and backward)",
            options.filter_hz,
            FILTER_ORDER,
        )
        if unfiltered:
            present = int(finite_points(tr.positions).sum())
            log.warning(
                "warning: --filter-hz: %d of %d marker samples lie in runs shorter than the filter needs (%d frames, "
                "%.3g s) and are not filtered (counted in summary.json)",
                unfiltered,
                present,
                min_run_frames(FILTER_ORDER),
                min_run_frames(FILTER_ORDER) / tr.rate_hz,
            )
    return tr, filled, unfiltered


def _model(
    inputs: TrialInputs, options: TrialOptions, mmap: MarkerMap, tr: MarkerTrial
) -> tuple[Model, tuple[str, ...], list[str]]:
    """The model the trial is reconstructed with (calibrated now, or given), its sides, and its centres' warnings."""
    if inputs.calibrated is not None:
        model = load_model(inputs.calibrated)
        modelled = model_sides(model)
        if options.side is not None and options.side != modelled:
            raise InputError(inputs.calibrated, "--side", f"the model is of {modelled} legs, not {options.side}")
        log.info(
            "the model of %s (%d markers; hip centres: %s; knee axes: %s)",
            inputs.calibrated,
            len(model.marker_labels),
            model.meta["hip_joint_centre"],
            model.meta["knee_axis"],
        )
        return model, sides_of(modelled), []
    assert inputs.static is not None  # given, when no calibrated model is (TrialInputs checks it)
    sides = sides_of(options.side or "both")
    cal = options.calibration
    functional = read_trial(inputs.functional, vertical=options.vertical) if inputs.functional else tr
    moving = functional if cal.functional_wanted else None
    model, centre_warnings = calibrate_static(
        read_trial(inputs.static, vertical=options.vertical), mmap, sides, moving, cal
    )
    log.info(
        "calibrated %s from %s (%d markers; hip centres: %s; knee axes: %s)",
        ", ".join(model.names),
        inputs.static,
        len(model.marker_labels),
        model.meta["hip_joint_centre"],
        model.meta["knee_axis"],
    )
    return model, sides, centre_warnings


def _check_markers(model: Model, mk: NDArray[np.float64], trial: Path) -> None:
    present = finite_points(mk)
    if not present.any():
        raise InputError(
            trial, "markers", f"none of the model's {len(model.marker_labels)} markers has a position in any frame"
        )
    if not present[:, model.marker_segment == 0].any():
        raise InputError(
            trial,
            "pelvis markers",
            f"{', '.join(model.segments[0].markers)} have no position in any frame; the pelvis carries every other segment",
        )


def solve(model: Model, mk: NDArray[np.float64], options: TrialOptions) -> tuple[Reconstruction, NDArray[np.bool_]]:
    """``options.method`` on markers ``mk`` (N, M, 3) m, with the method's policy on outliers; the result and the
    (N, M) samples it dropped as outliers. GOM solves ``options.chunk_frames`` frames at a time, with progress."""
    method = options.method

    def run(trials: list[NDArray[np.float64]]) -> list[Reconstruction]:
        if method == "gom":
            return [
                reconstruct_chunked(
                    model,
                    m,
                    options.gom,
                    chunk_frames=options.chunk_frames,
                    progress=lambda done, total: log.info("  %d/%d frames", done, total),
                )
                for m in trials
            ]
        if method == "gom_sc":
            prior = CentrePrior(joints=options.gom_sc_centres or CentrePrior().joints)
            return [self_calibrate(model, m, options.gom, prior)[0] for m in trials]

        return reconstruct_trials(method, model, trials, options.gom, outliers="keep")

    (rec,) = run([mk])
    if spec(method).outliers == "keep":
        return rec, np.zeros(mk.shape[:2], dtype=bool)
    (rec,), (outliers,) = drop_outliers(model, [mk], [rec], run)
    if outliers.any():
        log.info(
            "  %d marker samples were outliers (residual above the rule's limit): dropped, solved again",
            int(outliers.sum()),
        )
    return rec, outliers


def _determined(model: Model, rec: Reconstruction, mk: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Set to NaN every segment pose the present markers do not determine; return that (N, S) mask."""
    und = undetermined_segments(model, finite_points(mk))
    if und.any():
        rec.poses.R[und] = np.nan
        rec.poses.p[und] = np.nan
        rec.valid &= ~und.any(axis=1)
    return und


def quality(model: Model, rec: Reconstruction, mk: NDArray[np.float64]) -> tuple[dict, NDArray[np.bool_]]:
    """Per-marker and per-segment quality of a result: the summary's blocks, and the frames to flag (N,)."""
    r = residuals(model, rec.poses, mk)
    warped = deformed(model, mk)
    bad_fit = implausible(r) | warped
    seg = model.marker_segment
    present = finite_points(mk)
    undetermined = ~finite_points(rec.poses.p)  # (N, S)
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter(
            "ignore", RuntimeWarning
        )  # a marker never seen: its NaN is reported, numpy's warning is noise
        rms = {s.name: float(1000 * np.sqrt(np.nanmean(r[:, seg == i] ** 2))) for i, s in enumerate(model.segments)}
        per_marker = {
            lab: {
                "residual_rms_mm": float(1000 * np.sqrt(np.nanmean(r[:, k] ** 2))),
                "residual_max_mm": float(1000 * np.nanmax(r[:, k])) if np.isfinite(r[:, k]).any() else math.nan,
                "frames_missing": int(np.sum(~present[:, k])),
            }
            for k, lab in enumerate(model.marker_labels)
        }
    blocks = {
        "residual_rms_mm": rms,
        "frames_implausible_fit": int(bad_fit.sum()),
        "frames_cluster_deformed": int(warped.sum()),
        "frames_undetermined_per_segment": {
            s.name: int(undetermined[:, i].sum()) for i, s in enumerate(model.segments)
        },
        "markers": per_marker,
        "missing_frames_per_marker": {lab: v["frames_missing"] for lab, v in per_marker.items()},
    }
    return blocks, bad_fit


def run_trial(inputs: TrialInputs, options: TrialOptions = TrialOptions()) -> TrialRun:
    """Calibrate (or load the model), reconstruct ``inputs.trial`` and summarise it, in memory (see the module).

    ``inputs`` should be :meth:`~bonepose.lab.options.TrialInputs.checked`; bad input is an
    :class:`~bonepose.exceptions.InputError`.
    """
    inputs.check_against(options)
    mmap = marker_map(inputs.markers, inputs.vsk, inputs.static)
    tr, filled_all, unfiltered = _read_movement(inputs, options)
    model, sides, centre_warnings = _model(inputs, options, mmap, tr)
    mk = np.ascontiguousarray(tr.select(list(model.marker_labels), what="movement-trial marker"))
    filled = filled_all[:, [tr.labels.index(lab) for lab in model.marker_labels]]
    gm = gait_markers(tr, mmap, sides)
    tr.positions = np.empty((0, *tr.positions.shape[1:]))  # the markers the model does not use: freed
    check_clusters(model, options.method, str(inputs.markers))
    _check_markers(model, mk, inputs.trial)
    log.info("reconstructing %d frames of %s with %s", mk.shape[0], inputs.trial, spec(options.method).label)
    rec, outliers = solve(model, mk, options)
    if rec.model is not None:  # gom_sc calibrated its own centres: the outputs are of its model
        model = rec.model
    und = _determined(model, rec, mk) if not spec(options.method).per_segment else ~finite_points(rec.poses.p)
    blocks, bad_fit = quality(model, rec, np.where(outliers[..., None], np.nan, mk))
    rec.converged &= ~bad_fit & np.isfinite(rec.cost)
    flags = {**rec.flags(), "markers_filled": filled.sum(axis=1)}
    flagged = ~rec.valid | ~rec.converged | outliers.any(axis=1)  # as summary.json's frames_flagged counts them
    posed = np.all(np.isfinite(rec.poses.p), axis=(1, 2)) & rec.converged
    gait = gait_outputs(
        model,
        rec.poses,
        tr.time_s,
        tr.rate_hz,
        gm,
        posed=posed,
        trial_path=inputs.trial,
        trial_meta=tr.meta,
        progression=options.progression,
        grf=inputs.grf,
        events=options.events,
        flagged=flagged,
    )
    counts = _counts(model, rec, und, outliers, filled, unfiltered, options)
    summary = {
        **_header(inputs, options, mmap, model, tr),
        **counts,
        **blocks,
        "joint_centres": joint_centres(model, centre_warnings),
        "static_check": model.meta.get("static_check", {}),
        **gait.summary,
        "normative_band": str(inputs.normative) if inputs.normative else None,
        "gait_warnings": gait.warnings,
        "nulls": "a null is a value that could not be computed (no frame to average over); JSON has no NaN",
    }
    return TrialRun(
        model=model,
        reconstruction=rec,
        time_s=tr.time_s,
        summary=summary,
        events=gait.events,
        inputs=inputs,
        options=options,
        markers=mk,
        outliers=outliers,
        filled=filled,
        flags=flags,
        gait=gait,
    )


def _header(inputs: TrialInputs, options: TrialOptions, mmap: MarkerMap, model: Model, tr: MarkerTrial) -> dict:
    return {
        "method": options.method,
        "static": str(inputs.static) if inputs.static is not None else None,
        "calibrated": str(inputs.calibrated) if inputs.calibrated is not None else None,
        "trial": str(inputs.trial),
        "marker_map": mmap.name,
        "segments": list(model.names),
        "frames": int(tr.time_s.shape[0]),
        "rate_hz": tr.rate_hz,
    }


def _counts(
    model: Model,
    rec: Reconstruction,
    und: NDArray[np.bool_],
    outliers: NDArray[np.bool_],
    filled: NDArray[np.bool_],
    unfiltered: int,
    options: TrialOptions,
) -> dict:
    """The summary's frame counts, outliers and preprocessing."""
    flagged = ~rec.valid | ~rec.converged | outliers.any(axis=1)  # the frames the outputs' flagged columns mark
    n = rec.n_frames
    return {
        "frames_valid": int(rec.valid.sum()),
        "frames_converged": int(rec.converged.sum()),
        "frames_flagged": int(flagged.sum()),
        "frames_undetermined": int(und.any(axis=1).sum()),
        "frames_with_outliers": int(outliers.any(axis=1).sum()),
        "outliers_per_marker": {lab: int(outliers[:, k].sum()) for k, lab in enumerate(model.marker_labels)},
        "mean_iterations": float(rec.iterations.mean()) if n else 0.0,
        "preprocessing": {
            "fill_gaps_frames": options.fill_gaps,
            "samples_filled": int(filled.sum()),
            "filter_hz": options.filter_hz,
            "samples_too_short_to_filter": int(unfiltered) if options.filter_hz is not None else None,
        },
    }
