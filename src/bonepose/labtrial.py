"""Real trials in, results out: what ``bonepose reconstruct`` and the workflow's real-data stage run."""

from __future__ import annotations

import json
import logging
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from .exceptions import InputError
from .methods.base import Reconstruction
from .model import Model

__all__ = ["read_trial", "reconstruct_files", "TrialRun", "OUTPUTS"]

log = logging.getLogger("bonepose")

OUTPUTS = ("poses.parquet", "angles.csv", "angles.mot", "recording.rrd", "summary.json", "model.json")


@dataclass
class TrialRun:
    """What :func:`reconstruct_files` calibrated, reconstructed and summarised (what it wrote, in memory)."""

    model: Model
    reconstruction: Reconstruction
    time_s: NDArray[np.float64]
    summary: dict


def read_trial(path: str | Path, *, vertical: str | None = None):
    """A TRC or C3D trial by its extension (C3D is taken as Z-up unless told)."""
    p = Path(path)
    ext = p.suffix.lower()
    if ext == ".trc":
        from .io.trc import read_trc

        return read_trc(p)
    if ext == ".c3d":
        from .io.c3d import read_c3d

        return read_c3d(p, vertical=vertical or "Z")
    raise InputError(p, None, f"unknown trial format {ext!r}; expected .trc or .c3d")



def _check_out(out: Path) -> None:
    if out.is_symlink():
        raise InputError(out, "--out", "is a symbolic link; give a real folder")
    if out.exists() and not out.is_dir():
        raise InputError(out, "--out", "exists and is not a folder")
    for name in OUTPUTS:
        if (out / name).is_symlink():
            raise InputError(out / name, "--out", "an output file is a symbolic link; remove it first")


def reconstruct_files(
    *,
    static: Path,
    trial: Path,
    markers: Path,
    out: Path,
    method: str = "gom",
    side: str = "both",
    feet: str | None = None,
    vsk: Path | None = None,
    vertical: str | None = None,
    weighting: str = "trial_mean",
    max_iter: int = 50,
    chunk_frames: int = 5000,
) -> TrialRun:
    """Calibrate on ``static``, reconstruct ``trial``, write :data:`OUTPUTS` into ``out``; return what was written."""
    from .angles import joint_angles
    from .calibration import calibrate
    from .io.atomic import atomic_write_text
    from .io.markermap import load_markermap
    from .io.mot import opensim_columns, write_mot
    from .io.results import write_angles, write_poses
    from .methods import gom, spec
    from .methods import reconstruct as run_method
    from .recording import MethodResult, record_trial

    t0 = time.perf_counter()
    static, trial, markers, out = Path(static), Path(trial), Path(markers), Path(out)
    _check_out(out)
    sides = ("right", "left") if side == "both" else (side,)
    mmap = load_markermap(markers)
    if vsk:
        from .io.vsk import joint_widths

        mmap = mmap.with_widths(joint_widths(vsk))
    st = read_trial(static, vertical=vertical)
    tr = read_trial(trial, vertical=vertical)
    model = calibrate(st, mmap, sides, feet=feet)
    log.info("calibrated %s from %s (%d markers)", ", ".join(model.names), static, len(model.marker_labels))
    mk = tr.select(list(model.marker_labels), what="movement-trial marker")
    from .methods import check_clusters

    check_clusters(model, method, str(markers))
    n = mk.shape[0]
    log.info("reconstructing %d frames of %s with %s", n, trial, method.upper())
    options = gom.GomOptions(weighting=weighting, max_iter=max_iter)
    if method == "gom":
        rec = gom.reconstruct_chunked(model, mk, options, chunk_frames=chunk_frames, progress=lambda done, total: log.info("  %d/%d frames", done, total))
    else:
        rec = run_method(method, model, mk, options if spec(method).options is gom.GomOptions else None)
    out.mkdir(parents=True, exist_ok=True)
    flags = {"valid": rec.valid, "converged": rec.converged, "iterations": rec.iterations, "cost": rec.cost, "markers_used": rec.markers_used}
    write_poses(out / "poses.parquet", rec.poses, tr.time_s, flags)
    ang = joint_angles(model, rec.poses)
    write_angles(out / "angles.csv", ang, model.joint_map(), tr.time_s)
    write_mot(out / "angles.mot", tr.time_s, opensim_columns({k: np.degrees(v) for k, v in ang.items()}, model.joint_map()), name=f"bonepose {method} {trial.name}")
    record_trial(out / "recording.rrd", recording_id=trial.stem, model=model, time_s=tr.time_s, measured_markers=mk, methods={method: MethodResult(rec.poses, flags)})
    model.save(out / "model.json")
    d2 = np.sum((model.markers(rec.poses) - mk) ** 2, axis=-1)
    seg = model.marker_segment
    summary = {
        "method": method,
        "static": str(static),
        "trial": str(trial),
        "marker_map": mmap.name,
        "segments": list(model.names),
        "frames": int(n),
        "rate_hz": tr.rate_hz,
        "frames_valid": int(rec.valid.sum()),
        "frames_converged": int(rec.converged.sum()),
        "frames_flagged": int(np.sum(~rec.valid | ~rec.converged)),
        "mean_iterations": float(rec.iterations.mean()),
        "residual_rms_mm": {s.name: float(1000 * np.sqrt(np.nanmean(d2[:, seg == i]))) for i, s in enumerate(model.segments)},
        "missing_frames_per_marker": {lab: int(np.sum(~np.all(np.isfinite(mk[:, k]), axis=-1))) for k, lab in enumerate(model.marker_labels)},
        "seconds": round(time.perf_counter() - t0, 3),
    }
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    log.info("wrote %s in %.2f s: %d/%d frames converged", ", ".join(OUTPUTS), summary["seconds"], summary["frames_converged"], n)
    if summary["frames_flagged"]:
        log.warning("warning: %d frames flagged (no pose, or not converged in %d iterations); see poses.parquet's flags", summary["frames_flagged"], max_iter)
    return TrialRun(model=model, reconstruction=rec, time_s=tr.time_s, summary=summary)
