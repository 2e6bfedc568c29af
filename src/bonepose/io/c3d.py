"""C3D marker trials, read with ezc3d (the field's standard reader).

- **Units** from ``POINT:UNITS`` (mm, cm or m), converted to m.
- **Axes:** most C3D labs are Z-up. ``vertical="Z"`` (the default) maps a
  lab point (x, y, z) to bonepose's Y-up lab as (x, z, −y), a proper
  rotation; ``vertical="Y"`` keeps the axes. The mapping is recorded in
  ``MarkerTrial.meta``.
- **Gaps:** a point with a negative residual (C3D's "invalid"), or stored
  as exactly (0, 0, 0) — how Vicon writes a gap — becomes NaN.

Non-marker points (Plug-in Gait writes its angles, forces and segment
origins as points) are kept too; :func:`read_c3d_points` returns any of
them unconverted, e.g. ``RHipAngles`` in degrees.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..exceptions import InputError
from .trc import UNIT_SCALE
from .trial import MarkerTrial

__all__ = ["read_c3d", "read_c3d_points", "write_c3d", "Z_UP_TO_Y_UP"]

#: Rotation from a Z-up lab (X forward, Y left) to bonepose's Y-up lab (X forward, Z right).
Z_UP_TO_Y_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


def _open(path: Path):
    import ezc3d

    if not path.is_file():
        raise InputError(path, None, "file not found")
    try:
        return ezc3d.c3d(str(path), extract_forceplat_data=False)
    except Exception as e:  # noqa: BLE001 - ezc3d raises RuntimeError/IndexError on truncation
        raise InputError(path, None, f"not a readable C3D file ({type(e).__name__}: {str(e)[:120]})") from None


def _labels(c, path: Path) -> list[str]:
    point = c["parameters"].get("POINT", {})
    if "LABELS" not in point:
        raise InputError(path, "POINT:LABELS", "no point data in the file")
    labels = [str(s).strip() for s in point["LABELS"]["value"]]
    k = 2
    while f"LABELS{k}" in point:  # more than 255 points spill into LABELS2, ...
        labels += [str(s).strip() for s in point[f"LABELS{k}"]["value"]]
        k += 1
    return labels


def read_c3d(path: str | Path, *, vertical: str = "Z", labels: list[str] | None = None) -> MarkerTrial:
    """Read the marker points of a C3D file into a :class:`MarkerTrial` (m, Y-up)."""
    path = Path(path)
    c = _open(path)
    all_labels = _labels(c, path)
    pts = c["data"]["points"]  # (4, n_points, n_frames)
    if pts.shape[1] == 0 or pts.shape[2] == 0:
        raise InputError(path, "POINT", "no point data in the file")
    units = str(c["parameters"]["POINT"].get("UNITS", {}).get("value", ["mm"])[0]).strip()
    if units not in UNIT_SCALE:
        raise InputError(path, "POINT:UNITS", f"expected one of {', '.join(UNIT_SCALE)}, found {units!r}")
    rate = float(c["parameters"]["POINT"]["RATE"]["value"][0])
    if not rate > 0:
        raise InputError(path, "POINT:RATE", f"expected a positive rate, found {rate}")
    if vertical not in ("Z", "Y"):
        raise InputError(path, "vertical", f"expected 'Z' or 'Y', found {vertical!r}")
    dup = sorted({lab for lab in all_labels if all_labels.count(lab) > 1})
    keep = list(range(len(all_labels))) if labels is None else [all_labels.index(lab) for lab in labels if lab in all_labels]
    keep = [k for k in keep if all_labels[k] not in dup] if labels is None else keep
    xyz = np.transpose(pts[:3, keep, :], (2, 1, 0)).astype(float) * UNIT_SCALE[units]
    resid = np.transpose(c["data"]["meta_points"]["residuals"][0, keep, :], (1, 0)) if "meta_points" in c["data"] else np.zeros(xyz.shape[:2])
    gap = (resid < 0) | np.all(xyz == 0.0, axis=-1) | ~np.all(np.isfinite(xyz), axis=-1)
    xyz[gap] = np.nan
    if vertical == "Z":
        xyz = xyz @ Z_UP_TO_Y_UP.T
    first = int(c["header"]["points"]["first_frame"])
    n = xyz.shape[0]
    return MarkerTrial(
        labels=tuple(all_labels[k] for k in keep),
        positions=xyz,
        rate_hz=rate,
        time_s=(first + np.arange(n)) / rate - first / rate,
        source=str(path),
        meta={"format": "c3d", "units": units, "vertical_axis": vertical, "lab_to_bonepose": (Z_UP_TO_Y_UP if vertical == "Z" else np.eye(3)).tolist(), "gaps": int(gap.sum())},
    )


def read_c3d_points(path: str | Path, names: list[str]) -> dict[str, NDArray]:
    """Raw (N, 3) values of named points (e.g. Plug-in Gait's ``RHipAngles``), no unit or axis change."""
    path = Path(path)
    c = _open(path)
    labels = _labels(c, path)
    out = {}
    for name in names:
        if name not in labels:
            raise InputError(path, f"point {name}", f"not in the file; it has {len(labels)} points")
        out[name] = c["data"]["points"][:3, labels.index(name), :].T.astype(float)
    return out


def write_c3d(path: str | Path, trial: MarkerTrial, *, vertical: str = "Z") -> None:
    """Write a trial as C3D in mm (NaN becomes a gap: residual −1); for tests and export."""
    import ezc3d

    from .atomic import atomic_path

    c = ezc3d.c3d()
    xyz = trial.positions @ Z_UP_TO_Y_UP if vertical == "Z" else trial.positions  # inverse of the read mapping
    gap = ~np.all(np.isfinite(xyz), axis=-1)
    data = np.zeros((4, len(trial.labels), trial.n_frames))
    data[:3] = np.transpose(np.where(gap[..., None], 0.0, xyz * 1000.0), (2, 1, 0))
    data[3] = 1.0
    c["parameters"]["POINT"]["RATE"]["value"] = [trial.rate_hz]
    c["parameters"]["POINT"]["LABELS"]["value"] = list(trial.labels)
    c["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    c["data"]["points"] = data
    resid = np.where(gap.T, -1.0, 0.0)[None, :, :]
    c["data"]["meta_points"] = {"residuals": resid, "camera_masks": np.zeros((7, len(trial.labels), trial.n_frames), dtype=bool)}
    with atomic_path(path) as tmp:
        c.write(str(tmp.with_suffix(".c3d")))
        tmp.with_suffix(".c3d").replace(tmp)
