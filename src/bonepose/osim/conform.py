"""bonepose's OpenSim IK against a reference ``.mot`` of the same trial (OpenSim's own IK, say): per coordinate, over
the frames both have (times within a tenth of a frame), the mean and largest |difference|, the signed mean and the
correlation, in degrees for rotational and coupled coordinates and mm for translational ones. A reference written
in radians (``inDegrees=no``) is read as such."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from bonepose.exceptions import InputError
from bonepose.io.mot import read_mot
from bonepose.osim.model import OsimModel

__all__ = ["MOT_CONFORMANCE_COLUMNS", "conformance_of", "read_ik_mot"]

MOT_CONFORMANCE_COLUMNS = ("coordinate", "unit", "frames", "mean_abs", "max_abs", "signed_mean", "r")


def _in_degrees(path: Path) -> bool:
    """The header's ``inDegrees`` (OpenSim's default for IK results: yes)."""
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            s = line.strip().lower().replace(" ", "")
            if s == "endheader":
                break
            if s.startswith("indegrees="):
                return s.split("=", 1)[1].startswith("y")
    return True


def _read(model: OsimModel, path: Path) -> tuple[NDArray[np.float64], NDArray[np.float64], set[str]]:
    """:func:`read_ik_mot`, and the names of the columns the file holds."""
    t, cols = read_mot(path)
    degrees = _in_degrees(path)
    q = np.full((len(t), len(model.coordinates)), np.nan)
    for k, c in enumerate(model.coordinates):
        if c.name in cols:
            q[:, k] = np.radians(cols[c.name]) if degrees and c.motion == "rotational" else cols[c.name]
    return t, q, set(cols)


def read_ik_mot(model: OsimModel, path: Path) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(time (N,), q (N, n_coordinates) in the model's units) of an IK ``.mot`` of ``model`` (``ik.mot``, or
    OpenSim's), its rotational coordinates in degrees unless the header says ``inDegrees=no``; a coordinate the file
    lacks is NaN."""
    t, q, _ = _read(model, path)
    return t, q


def conformance_of(
    model: OsimModel, time_s: NDArray[np.float64], q: NDArray[np.float64], reference: Path
) -> dict[str, list]:
    """The table (see the module) of coordinates ``q`` (N, n) in the model's units at ``time_s`` (N,) against
    ``reference``: one row per coordinate of the model that the reference holds and that is not locked; a reference
    that shares no frame or no coordinate with them is an :class:`InputError`."""
    t_ref, q_ref, held = _read(model, reference)
    step = float(np.median(np.diff(time_s))) if len(time_s) > 1 else 1.0
    tol = 0.1 * step
    j = np.clip(np.searchsorted(time_s, t_ref - tol), 0, len(time_s) - 1)
    both = np.abs(time_s[j] - t_ref) <= tol
    if not both.any():
        raise InputError(reference, "time", "shares no frame with the trial's IK: expected the same trial's times")
    ours_i, ref_i = j[both], np.flatnonzero(both)
    out: dict[str, list] = {c: [] for c in MOT_CONFORMANCE_COLUMNS}
    for k, c in enumerate(model.coordinates):
        if c.name not in held or c.locked:
            continue
        scale, unit = (1e3, "mm") if c.motion == "translational" else (180.0 / np.pi, "deg")
        ours, theirs = scale * q[ours_i, k], scale * q_ref[ref_i, k]
        d = ours - theirs
        ok = np.isfinite(d)
        n = int(ok.sum())
        with np.errstate(invalid="ignore", divide="ignore"):
            corr = float(np.corrcoef(ours[ok], theirs[ok])[0, 1]) if n > 2 else float("nan")
        for key, v in (
            ("coordinate", c.name),
            ("unit", unit),
            ("frames", n),
            ("mean_abs", float(np.abs(d[ok]).mean()) if n else float("nan")),
            ("max_abs", float(np.abs(d[ok]).max()) if n else float("nan")),
            ("signed_mean", float(d[ok].mean()) if n else float("nan")),
            ("r", corr),
        ):
            out[key].append(v)
    if not out["coordinate"]:
        raise InputError(
            reference, "columns", f"holds none of the model's coordinates ({model.coordinate_names[0]} ...)"
        )
    return out
