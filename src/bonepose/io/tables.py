"""The documented CSV tables: one writer (the csv module's bytes, in blocks), the readers, and the angle tables."""

from __future__ import annotations

import csv
import io
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from bonepose._shared.atomic import atomic_path
from bonepose.model import JointInfo

__all__ = [
    "CSV_BLOCK_ROWS",
    "write_csv",
    "read_csv",
    "write_angles",
    "write_clinical_angles",
    "read_table",
    "read_angle_table",
]


def _cell(v: object) -> str:
    if isinstance(v, (float, np.floating)):
        f = float(v)
        return "" if np.isnan(f) else repr(f)
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    return str(v)


def _column_cells(values: Sequence[Any] | NDArray) -> tuple[list[str], bool]:
    """A column's cells as :func:`_cell` writes them, and whether they are plain (no character CSV would quote).

    Numbers, and columns of one built-in type, in one pass each: a long trial's tables have millions of cells.
    """
    if isinstance(values, np.ndarray) and values.dtype.kind == "f":
        return _float_cells(values.astype(float).tolist()), True
    if isinstance(values, np.ndarray) and values.dtype.kind in "iu":
        return list(map(str, values.tolist())), True
    kinds = set(map(type, values))
    if kinds == {float}:
        return _float_cells(list(values)), True
    if kinds == {int}:
        return list(map(str, values)), True
    cells = list(values) if kinds == {str} else [_cell(v) for v in values]
    return cells, _QUOTED.search("".join(set(cells))) is None  # one scan of the distinct cells, not one per cell


def _float_cells(xs: list[float]) -> list[str]:
    return ["" if v != v else repr(v) for v in xs]


#: A cell CSV quotes (RFC 4180): one holding the delimiter, a quote or a line break.
_QUOTED = re.compile(r'[,"\r\n]')


#: write_csv formats and writes this many rows at a time, so a long trial's tables never hold all their cells as text.
CSV_BLOCK_ROWS = 1 << 16


def write_csv(path: str | Path, columns: Mapping[str, Sequence[Any] | NDArray]) -> None:
    """Write columns as CSV (RFC 4180 quoting), floats as their shortest round-trip repr, NaN empty.

    Written a block of :data:`CSV_BLOCK_ROWS` rows at a time. Where no cell of a block needs quoting (and there
    are two columns or more: a lone empty cell is written ``""``), its lines are joined directly: the csv
    module's bytes (a test holds it) in a third of its time.
    """
    names = list(columns)
    lengths = {len(v) for v in columns.values()}
    if len(lengths) > 1:
        raise ValueError(f"columns of different lengths: {sorted(lengths)}")
    n = lengths.pop() if lengths else 0
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8") as f:
        f.write(_csv_lines([[c] for c in names], plain=not any(_QUOTED.search(c) for c in names)) if names else "\n")
        for a in range(0, n, CSV_BLOCK_ROWS):
            block = [_column_cells(columns[c][a : a + CSV_BLOCK_ROWS]) for c in names]
            f.write(_csv_lines([cells for cells, _ in block], plain=all(p for _, p in block)))


def _csv_lines(cells: list[list[str]], *, plain: bool) -> str:
    """The CSV lines of columns of cells: joined directly where ``plain`` and two columns or more, else by the csv module."""
    if plain and len(cells) > 1:
        return "".join([",".join(row) + "\n" for row in zip(*cells, strict=True)])
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(zip(*cells, strict=True))
    return buf.getvalue()


def read_csv(path: str | Path) -> dict[str, list[str]]:
    """Read a CSV written by :func:`write_csv` as columns of strings."""
    with open(path, encoding="utf-8", newline="") as f:
        rows = list(csv.reader(f))
    names = rows[0]
    return {c: [r[k] for r in rows[1:]] for k, c in enumerate(names)}


def write_angles(
    path: str | Path, angles: dict[str, NDArray], joints: Mapping[str, JointInfo], time_s: NDArray
) -> None:
    """Write joint angles ({joint name: (N, 3) rad}) in the documented CSV, in degrees; ``joints`` is the model's :meth:`~bonepose.model.Model.joint_map`."""
    names = list(angles)
    n = [angles[j].shape[0] for j in names]
    deg = np.concatenate([np.degrees(angles[j]) for j in names], axis=0) if names else np.zeros((0, 3))
    t = np.asarray(time_s, dtype=float)
    write_csv(
        path,
        {
            "frame": np.concatenate([np.arange(k) for k in n]).tolist() if names else [],
            "time_s": np.concatenate([t[:k] for k in n]) if names else t[:0],
            "joint": [joints[j].kind for j, k in zip(names, n, strict=True) for _ in range(k)],
            "side": [joints[j].side for j, k in zip(names, n, strict=True) for _ in range(k)],
            "flexion_deg": deg[:, 0],
            "adduction_deg": deg[:, 1],
            "rotation_deg": deg[:, 2],
        },
    )


def write_clinical_angles(
    path: str | Path, angles: dict[tuple[str, str], NDArray], time_s: NDArray, flagged: NDArray | None = None
) -> None:
    """Write a lab trial's clinical angles ({(joint, side): (N, 3) rad}, :mod:`bonepose.gait.kinematics`) as ``angles.csv``, in degrees.

    Columns: frame, time_s, joint (pelvis, hip, knee, ankle,
    foot_progression), side, and sagittal_deg, frontal_deg, transverse_deg
    (what each is per joint, and its sign: the module's table; empty where
    not defined or not computed), then with ``flagged`` (N,) bool, ``flagged``:
    ``true`` in a frame ``summary.json`` counts in ``frames_flagged`` (not
    posed, not converged, or with an outlying marker left out).
    """
    keys = list(angles)
    t = np.asarray(time_s, dtype=float)
    n = t.shape[0]
    deg = np.concatenate([np.degrees(angles[k]) for k in keys], axis=0) if keys else np.zeros((0, 3))
    write_csv(
        path,
        {
            # each frame's number and time formatted once, not once per angle (a long trial's time cells were a quarter of its reprs)
            "frame": list(map(str, range(n))) * len(keys),
            "time_s": _float_cells(t.tolist()) * len(keys),
            "joint": [k[0] for k in keys for _ in range(n)],
            "side": [k[1] for k in keys for _ in range(n)],
            "sagittal_deg": deg[:, 0],
            "frontal_deg": deg[:, 1],
            "transverse_deg": deg[:, 2],
            **(
                {"flagged": ["true" if f else "false" for f in np.asarray(flagged, dtype=bool)] * len(keys)}
                if flagged is not None
                else {}
            ),
        },
    )


def read_table(path: str | Path) -> dict[str, list]:
    """Read a CSV of :func:`write_csv`; columns whose cells all parse become floats."""
    cols: dict[str, list] = dict(read_csv(path))
    for c, vals in cols.items():
        try:
            cols[c] = [float(v) if v != "" else float("nan") for v in vals]
        except ValueError:
            pass
    return cols


def read_angle_table(path: str | Path, *, side: str) -> dict[str, NDArray]:
    """Angles CSV -> {``hip``/``knee``: (N, 3) degrees} for one side."""
    t = read_csv(path)
    out: dict[str, list] = {}
    for j, s, f, a, r in zip(
        t["joint"], t["side"], t["flexion_deg"], t["adduction_deg"], t["rotation_deg"], strict=True
    ):
        if s == side:
            out.setdefault(j, []).append((float(f), float(a), float(r)))
    return {j: np.asarray(v) for j, v in out.items()}
