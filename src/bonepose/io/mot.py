"""OpenSim's motion format (.mot): a tab-separated table of coordinates over time.

Written with OpenSim's coordinate names and signs, so the result opens in
OpenSim beside its own IK output: ``hip_flexion_r``, ``hip_adduction_r``,
``hip_rotation_r`` and ``knee_angle_r`` (negative in flexion, as OpenSim's
knee), in degrees. bonepose's knee is a ball joint, so its knee ab/adduction
and rotation are added as ``knee_adduction_r`` and ``knee_rotation_r``.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..exceptions import InputError
from ..model import SIDE_SUFFIX, JointInfo
from .atomic import atomic_path

__all__ = ["write_mot", "read_mot", "opensim_columns"]


def opensim_columns(angles_deg: dict[str, NDArray], joints: Mapping[str, JointInfo]) -> dict[str, NDArray]:
    """OpenSim-named columns from ``{"hip_r": (N, 3) deg, "knee_r": ...}`` (clinical signs); ``joints`` is the model's joint map."""
    out: dict[str, NDArray] = {}
    for name, a in angles_deg.items():
        joint, sfx = joints[name].kind, SIDE_SUFFIX[joints[name].side].lstrip("_")
        if joint == "hip":
            out[f"hip_flexion_{sfx}"] = a[:, 0]
            out[f"hip_adduction_{sfx}"] = a[:, 1]
            out[f"hip_rotation_{sfx}"] = a[:, 2]
        elif joint == "knee":
            out[f"knee_angle_{sfx}"] = -a[:, 0]
            out[f"knee_adduction_{sfx}"] = a[:, 1]
            out[f"knee_rotation_{sfx}"] = a[:, 2]
    return out


def write_mot(path: str | Path, time_s: NDArray, columns: dict[str, NDArray], *, name: str = "bonepose") -> None:
    name = "".join(c if c.isprintable() else "?" for c in name)  # a newline in a file name must not end the header line
    names = ["time", *columns]
    data = np.column_stack([np.asarray(time_s, float), *[np.asarray(v, float) for v in columns.values()]])
    lines = [name, "version=1", f"nRows={data.shape[0]}", f"nColumns={data.shape[1]}", "inDegrees=yes", "", "Units are S.I. units (second, meters, Newtons, ...)", "Angles are in degrees.", "", "endheader", "\t".join(names)]
    lines += ["\t".join(f"{v:.8f}" for v in row) for row in data]
    with atomic_path(path) as tmp:
        tmp.write_text("\n".join(lines) + "\n", encoding="utf-8")


def read_mot(path: str | Path) -> tuple[NDArray, dict[str, NDArray]]:
    """Read a .mot/.sto file: (time (N,), {column: (N,)})."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except FileNotFoundError:
        raise InputError(path, None, "file not found") from None
    try:
        end = next(k for k, line in enumerate(lines) if line.strip().lower() == "endheader")
    except StopIteration:
        raise InputError(path, "header", "no 'endheader' line") from None
    names = lines[end + 1].split("\t")
    rows = [line.split("\t") for line in lines[end + 2 :] if line.strip()]
    try:
        data = np.array([[float(x) for x in r] for r in rows])
    except ValueError:
        raise InputError(path, "data", "expected numbers after the column names") from None
    if data.ndim != 2 or data.shape[1] != len(names):
        raise InputError(path, "data", f"expected {len(names)} columns per row")
    cols = {n.strip(): data[:, k] for k, n in enumerate(names)}
    return cols.pop("time"), cols
