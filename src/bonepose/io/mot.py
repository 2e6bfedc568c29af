"""OpenSim's motion format (.mot): a tab-separated table of coordinates over time.

Written with an OpenSim model's coordinate names and signs, so the result
opens in OpenSim beside its own IK output. A **mot map** says which column
holds which clinical angle (:mod:`bonepose.gait.kinematics`) and with which
sign; the default, :data:`GAIT2354`, targets OpenSim's Gait2354 and Gait2392:
``pelvis_tilt`` (its sign flipped: OpenSim's is about the pelvis's +Z),
``pelvis_list``, ``pelvis_rotation``, ``hip_flexion_r``, ``hip_adduction_r``,
``hip_rotation_r``, ``knee_angle_r`` (negative in flexion, as OpenSim's
knee), ``ankle_angle_r`` (dorsiflexion +), and the left's, in degrees.
bonepose's knee is a ball joint, so its knee ab/adduction and rotation are
added as ``knee_adduction_r`` and ``knee_rotation_r``. The pelvis's are
bonepose's rotation–obliquity–tilt angles; OpenSim's pelvis coordinates are
a tilt–list–rotation sequence, equal to them to first order.

A map for another model is a YAML file (``--mot-map``; see
``src/bonepose/data/motmaps/gait2354.yaml``, which is :data:`GAIT2354`)::

    name: OpenSim Gait2354
    columns:
      hip_flexion_r: {angle: hip.right.sagittal}
      knee_angle_r: {angle: knee.right.sagittal, sign: -1}

``angle`` is ``joint.side.component`` (joints: pelvis, hip, knee, ankle,
foot_progression; components: sagittal, frontal, transverse); ``sign`` is
+1 (the default) or −1. A column whose angle the trial has not (the ankle
without feet) is left out. A lab trial's ``angles.mot`` ends with the column
:data:`FLAG_COLUMN`: 1 in a frame that ``summary.json`` counts as flagged,
else 0 (no model has a coordinate of that name, so OpenSim leaves it be).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from numpy.typing import NDArray

from bonepose._shared.atomic import atomic_path
from bonepose.exceptions import InputError
from bonepose.io.shipped import resolve_map

__all__ = ["FLAG_COLUMN", "write_mot", "read_mot", "MotMap", "GAIT2354", "load_mot_map", "mapped_columns"]

#: The last column of a lab trial's ``angles.mot``: 1 where the frame is flagged (summary.json's ``frames_flagged``), else 0.
FLAG_COLUMN = "bonepose_flagged"


@dataclass(frozen=True)
class MotMap:
    """Which column of a ``.mot`` holds which clinical angle: ``columns[name] = (joint, side, component, sign)``."""

    name: str
    columns: dict[str, tuple[str, str, str, float]]


def _gait2354() -> MotMap:
    cols: dict[str, tuple[str, str, str, float]] = {
        "pelvis_tilt": ("pelvis", "right", "sagittal", -1.0),
        "pelvis_list": ("pelvis", "right", "frontal", -1.0),
        "pelvis_rotation": ("pelvis", "right", "transverse", 1.0),
    }
    for side, sfx in (("right", "r"), ("left", "l")):
        cols |= {
            f"hip_flexion_{sfx}": ("hip", side, "sagittal", 1.0),
            f"hip_adduction_{sfx}": ("hip", side, "frontal", 1.0),
            f"hip_rotation_{sfx}": ("hip", side, "transverse", 1.0),
            f"knee_angle_{sfx}": ("knee", side, "sagittal", -1.0),
            f"knee_adduction_{sfx}": ("knee", side, "frontal", 1.0),
            f"knee_rotation_{sfx}": ("knee", side, "transverse", 1.0),
            f"ankle_angle_{sfx}": ("ankle", side, "sagittal", 1.0),
        }
    return MotMap(name="OpenSim Gait2354 / Gait2392", columns=cols)


#: The default mot map: OpenSim's Gait2354 and Gait2392 coordinates.
GAIT2354 = _gait2354()
_JOINTS = ("pelvis", "hip", "knee", "ankle", "foot_progression")
_COMPONENTS = ("sagittal", "frontal", "transverse")


def load_mot_map(path: str | Path) -> MotMap:
    """A mot map from YAML (see the module), or the name of one bonepose ships (``gait2354``); a bad entry is an InputError naming it."""

    path = resolve_map(path, "mot map")
    try:
        raw = yaml.safe_load(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(path, None, "file not found") from None
    except (yaml.YAMLError, UnicodeDecodeError) as e:
        raise InputError(path, None, f"not YAML ({type(e).__name__})") from None
    if not isinstance(raw, dict) or not isinstance(raw.get("columns"), dict) or not raw["columns"]:
        raise InputError(
            path, "columns", "expected a mapping of column names to {angle: joint.side.component, sign: ±1}"
        )
    cols = {}
    for name, entry in raw["columns"].items():
        where = f"columns.{name}"
        if not isinstance(name, str) or not name.strip() or any(c in name for c in "\t\n"):
            raise InputError(path, where, "a column name must be a non-empty word without tabs")
        if not isinstance(entry, dict) or set(entry) - {"angle", "sign"} or "angle" not in entry:
            raise InputError(path, where, "expected {angle: joint.side.component} and an optional sign")
        parts = str(entry["angle"]).split(".")
        if (
            len(parts) != 3
            or parts[0] not in _JOINTS
            or parts[1] not in ("right", "left")
            or parts[2] not in _COMPONENTS
        ):
            raise InputError(
                path,
                f"{where}.angle",
                f"is {entry['angle']!r}; expected joint.side.component with joint one of {', '.join(_JOINTS)}, side right or left, component one of {', '.join(_COMPONENTS)}",
            )
        sign = entry.get("sign", 1)
        if sign not in (1, -1):
            raise InputError(path, f"{where}.sign", f"is {sign!r}; expected 1 or -1")
        cols[name] = (parts[0], parts[1], parts[2], float(sign))
    return MotMap(name=str(raw.get("name", path.stem)), columns=cols)


def mapped_columns(angles: dict[tuple[str, str], NDArray], mot_map: MotMap = GAIT2354) -> dict[str, NDArray]:
    """The ``.mot`` columns (deg) of clinical angles {(joint, side): (N, 3) rad}, by ``mot_map``; angles the trial has not are left out."""
    out = {}
    for name, (joint, side, comp, sign) in mot_map.columns.items():
        if (joint, side) in angles:
            out[name] = sign * np.degrees(angles[(joint, side)][:, _COMPONENTS.index(comp)])
    return out


def write_mot(path: str | Path, time_s: NDArray, columns: dict[str, NDArray], *, name: str = "bonepose") -> None:
    name = "".join(c if c.isprintable() else "?" for c in name)  # a newline in a file name must not end the header line
    names = ["time", *columns]
    data = np.column_stack([np.asarray(time_s, float), *[np.asarray(v, float) for v in columns.values()]])
    lines = [
        name,
        "version=1",
        f"nRows={data.shape[0]}",
        f"nColumns={data.shape[1]}",
        "inDegrees=yes",
        "",
        "Units are S.I. units (second, meters, Newtons, ...)",
        "Angles are in degrees.",
        "",
        "endheader",
        "\t".join(names),
    ]
    fmt = "\t".join(
        ["%.8f"] * data.shape[1]
    )  # one format per row, on Python floats: a tenth of formatting numpy's one by one
    lines += [fmt % tuple(row) for row in data.tolist()]
    with atomic_path(path) as tmp:
        tmp.write_text("\n".join(lines) + "\n", encoding="utf-8")


def read_mot(path: str | Path) -> tuple[NDArray, dict[str, NDArray]]:
    """Read a .mot/.sto file as OpenSim does: (time (N,) s, {column: (N,)}).

    The header ends at a line ``endheader``; then the column names, tab-separated (trailing tabs ignored), and one
    row of numbers per line, separated by tabs or spaces. The time column is the one named ``time`` in any case
    (``Time``), and must increase. Text other than the numbers may be UTF-8 or Latin-1. Anything else is an
    :class:`~bonepose.exceptions.InputError` naming the file and the row.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise InputError(path, None, "file not found") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")  # a header written by a tool of another locale: the numbers are ASCII either way
    lines = text.splitlines()
    try:
        end = next(k for k, line in enumerate(lines) if line.strip().lower() == "endheader")
    except StopIteration:
        raise InputError(path, "header", "no 'endheader' line") from None
    if end + 1 >= len(lines) or not lines[end + 1].strip():
        raise InputError(path, "header", "no column names after 'endheader'")
    head = lines[end + 1]
    names = [n.strip() for n in (head.split("\t") if "\t" in head else head.split())]
    while names and not names[-1]:
        names.pop()  # trailing tabs
    rows = []
    for k, line in enumerate(lines[end + 2 :], start=end + 3):
        if not line.strip():
            continue
        fields = line.split()
        if len(fields) != len(names):
            raise InputError(path, f"line {k}", f"{len(fields)} values; expected {len(names)}, one per column name")
        try:
            rows.append([float(x) for x in fields])
        except ValueError:
            raise InputError(path, f"line {k}", "expected numbers after the column names") from None
    if not rows:
        raise InputError(path, "data", "no rows of numbers after the column names")
    data = np.array(rows, dtype=float)
    cols = dict(zip(names, data.T, strict=True))
    time_name = next((n for n in names if n.lower() == "time"), None)
    if time_name is None:
        raise InputError(path, "columns", f"no time column (the first is {names[0]!r})")
    t = cols.pop(time_name)
    if not np.all(np.isfinite(t)):
        raise InputError(path, time_name, "holds values that are not numbers")
    if t.size > 1 and not np.all(np.diff(t) > 0):
        k = int(np.flatnonzero(np.diff(t) <= 0)[0])
        raise InputError(
            path, time_name, f"does not increase: {t[k]:g} s then {t[k + 1]:g} s (rows {k + 1} and {k + 2})"
        )
    return t, cols
